// Distractors of the domain-randomised scenes: meshes of parallelograms and
// triangles (the rasteriser's primitives) with baked lighting, placed on the
// support plane around the boxes, and the exact segment test that lets the
// ground truth hide keypoints behind them.
#include "centerpose_track/render/distractors.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>

#include <opencv2/imgproc.hpp>

#include "centerpose_track/render/packaging.h"
#include "centerpose_track/render/texture_generator.h"

namespace centerpose_track {
namespace render {
namespace {
constexpr double kPi = 3.14159265358979323846;

cv::Vec3b randomColourVec(Rng& rng, double lo = 20, double hi = 240) {
  return cv::Vec3b(uchar(rng.uniform(lo, hi)), uchar(rng.uniform(lo, hi)), uchar(rng.uniform(lo, hi)));
}

// A flat-coloured triangle a, b, c (counter-clockwise seen from outside),
// unlit: shadeDistractor lights it once every distractor exists.
TexturedQuad triangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c, cv::Vec3b colour) {
  TexturedQuad q;
  q.origin = a;
  q.u_axis = c - a;  // v x u = (b - a) x (c - a): the outward normal
  q.v_axis = b - a;
  q.triangle = true;
  q.label = kDistractorLabel;
  q.flat_bgr = colour;
  return q;
}

// A textured parallelogram (normal v x u outward), unlit like triangle().
TexturedQuad panel(const Eigen::Vector3d& o, const Eigen::Vector3d& u, const Eigen::Vector3d& v, const cv::Mat& tex) {
  TexturedQuad q;
  q.origin = o;
  q.u_axis = u;
  q.v_axis = v;
  q.label = kDistractorLabel;
  q.texture = std::make_shared<TexturePyramid>(tex, 1);
  q.texel_rect = cv::Rect2d(0, 0, tex.cols, tex.rows);
  return q;
}

cv::Mat flatTexture(cv::Size size, cv::Vec3b colour) { return cv::Mat(size, CV_8UC3, cv::Scalar(colour[0], colour[1], colour[2])); }

// Can, mug, bottle: an n-sided prism, its wrap a photo or a label with bands.
Distractor makeCylinder(const Eigen::Vector2d& at, double radius, double height, const PhotoLibrary* photos,
                        Rng& rng) {
  Distractor d;
  d.kind = "cylinder";
  const int n = 18;
  const double ppm = std::min(400.0, 480.0 / (2 * kPi * radius));
  const cv::Size wrap_size(std::max(n, int(2 * kPi * radius * ppm)), std::max(4, int(height * ppm)));
  cv::Mat wrap;
  if (photos && photos->count(PhotoKind::kScene) > 0 && rng.chance(0.6)) wrap = photos->sample(PhotoKind::kScene, wrap_size, rng);
  if (wrap.empty()) {
    wrap = flatTexture(wrap_size, randomColourVec(rng));
    for (int b = rng.uniformInt(0, 3); b > 0; --b) {
      const int y = rng.uniformInt(0, wrap_size.height - 1);
      cv::rectangle(wrap, cv::Rect(0, y, wrap_size.width, std::max(1, wrap_size.height / rng.uniformInt(5, 15))),
                    cv::Scalar(rng.uniform(0, 255), rng.uniform(0, 255), rng.uniform(0, 255)), -1);
    }
    drawPrintedText(wrap, randomWord(rng, rng.uniformInt(3, 7)), cv::Point(wrap_size.width / 8, wrap_size.height / 2),
                    std::max(3, wrap_size.height / 6), cv::Scalar(250, 250, 250), photos, size_t(rng.uniformInt(0, 999)));
  }
  d.gloss = rng.uniform(0.0, 0.8);
  const cv::Vec3b cap = randomColourVec(rng);
  const Eigen::Vector3d centre_top(at.x(), at.y(), height), centre_bottom(at.x(), at.y(), 0);
  for (int i = 0; i < n; ++i) {
    const double a0 = 2 * kPi * i / n, a1 = 2 * kPi * (i + 1) / n;
    const Eigen::Vector3d p0(at.x() + radius * std::cos(a0), at.y() + radius * std::sin(a0), height);
    const Eigen::Vector3d p1(at.x() + radius * std::cos(a1), at.y() + radius * std::sin(a1), height);
    const int c0 = wrap.cols * i / n, c1 = wrap.cols * (i + 1) / n;
    d.faces.push_back(panel(p0, p1 - p0, Eigen::Vector3d(0, 0, -height), wrap(cv::Rect(c0, 0, std::max(1, c1 - c0), wrap.rows)).clone()));
    d.faces.push_back(triangle(centre_top, p0, p1, cap));
    d.faces.push_back(triangle(centre_bottom, Eigen::Vector3d(p1.x(), p1.y(), 0), Eigen::Vector3d(p0.x(), p0.y(), 0), cap));
    d.points_world.push_back(p0);
    d.points_world.emplace_back(p0.x(), p0.y(), 0.0);
  }
  return d;
}

// Ball, fruit or (with radial noise) an irregular lump: a subdivided icosahedron.
Distractor makeBlob(const Eigen::Vector3d& centre, const Eigen::Vector3d& radii, double roughness, int subdivisions,
                    Rng& rng) {
  Distractor d;
  d.kind = roughness > 0 ? "irregular" : "sphere";
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                                    {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                       {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                                       {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::make_pair(std::min(a, b), std::max(a, b));
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = int(v.size()) - 1;
    };
    std::vector<std::array<int, 3>> next;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      next.push_back({tri[0], a, c});
      next.push_back({tri[1], b, a});
      next.push_back({tri[2], c, b});
      next.push_back({a, b, c});
    }
    f = next;
  }
  double min_z = 1e9;
  std::vector<Eigen::Vector3d> world(v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    const double r = roughness > 0 ? rng.uniform(1.0 - roughness, 1.0 + roughness) : 1.0;
    world[i] = v[i].cwiseProduct(radii) * r;
    min_z = std::min(min_z, world[i].z());
  }
  const Eigen::Vector3d lift(centre.x(), centre.y(), centre.z() - min_z);  // resting on the plane
  const cv::Vec3b colour = randomColourVec(rng), colour2 = randomColourVec(rng);
  d.gloss = rng.uniform(0.1, 1.0);
  const bool two_tone = rng.chance(0.4);
  for (auto& p : world) p += lift;
  for (const auto& tri : f) {
    const bool second = two_tone && (v[tri[0]].z() + v[tri[1]].z() + v[tri[2]].z()) > 0;
    d.faces.push_back(triangle(world[tri[0]], world[tri[1]], world[tri[2]], second ? colour2 : colour));
  }
  d.points_world = world;
  return d;
}

// Sheet of paper, magazine, book, keyboard, tablet: a flat box lying on the plane.
Distractor makeSlab(const Eigen::Vector2d& at, double yaw, Rng& rng, const PhotoLibrary* photos) {
  Distractor d;
  d.kind = "slab";
  const int kind = rng.uniformInt(0, 3);  // paper, book, keyboard, tablet
  Eigen::Vector3d size;                   // x, y along the plane, z up
  if (kind == 0) size = {0.21, 0.297, 0.001};
  else if (kind == 1) size = {rng.uniform(0.12, 0.25), rng.uniform(0.18, 0.3), rng.uniform(0.01, 0.06)};
  else if (kind == 2) size = {rng.uniform(0.3, 0.46), rng.uniform(0.1, 0.16), rng.uniform(0.015, 0.03)};
  else size = {rng.uniform(0.15, 0.3), rng.uniform(0.1, 0.2), rng.uniform(0.006, 0.012)};
  const double ppm = std::min(1200.0, 512.0 / size.head<2>().maxCoeff());
  const cv::Size top_size(std::max(8, int(size.x() * ppm)), std::max(8, int(size.y() * ppm)));
  cv::Mat top;
  if (kind == 2) {  // keys
    top = flatTexture(top_size, randomColourVec(rng, 10, 80));
    const double key = top_size.width / 18.0;
    const cv::Scalar key_colour = rng.chance(0.5) ? cv::Scalar(235, 235, 235) : cv::Scalar(40, 40, 40);
    for (double y = key * 0.3; y + key < top_size.height; y += key * 1.1)
      for (double x = key * 0.3; x + key < top_size.width; x += key * 1.1)
        cv::rectangle(top, cv::Rect(int(x), int(y), int(key * 0.9), int(key * 0.9)), key_colour, -1);
  } else if (kind == 3) {  // a screen showing a photo
    top = flatTexture(top_size, cv::Vec3b(20, 20, 20));
    if (photos && photos->count(PhotoKind::kScene) > 0) {
      const cv::Rect screen(top_size.width / 12, top_size.height / 10, top_size.width * 5 / 6, top_size.height * 4 / 5);
      cv::Mat p = photos->sample(PhotoKind::kScene, screen.size(), rng);
      if (!p.empty()) p.copyTo(top(screen));
    }
  } else {  // paper or a cover: a photo, or print lines on white
    top = flatTexture(top_size, cv::Vec3b(238, 238, 238));
    if (photos && photos->count(PhotoKind::kScene) > 0 && rng.chance(kind == 1 ? 0.8 : 0.4)) {
      cv::Mat p = photos->sample(PhotoKind::kScene, top_size, rng);
      if (!p.empty()) top = p;
    }
    for (int l = 0; l < 12; ++l)
      drawPrintedText(top, randomWord(rng, rng.uniformInt(3, 9)) + " " + randomWord(rng, 4),
                      cv::Point(top_size.width / 10, top_size.height / 14 * (l + 1)), std::max(3, top_size.height / 30),
                      cv::Scalar(30, 30, 30), photos, size_t(l));
  }
  const Eigen::Vector3d ex(std::cos(yaw), std::sin(yaw), 0), ey(-std::sin(yaw), std::cos(yaw), 0), ez(0, 0, 1);
  const Eigen::Vector3d c(at.x(), at.y(), 0);
  const Eigen::Vector3d X = ex * size.x(), Y = ey * size.y(), Z = ez * size.z();
  const Eigen::Vector3d o = c - 0.5 * X - 0.5 * Y;  // bottom corner
  d.gloss = rng.uniform(0.0, 0.6);
  const cv::Vec3b side_colour = kind == 0 ? cv::Vec3b(230, 230, 230) : randomColourVec(rng);
  const cv::Mat side = flatTexture(cv::Size(8, 8), side_colour);
  // Top seen from above: u along X, v along -Y; sides outward.
  d.faces.push_back(panel(o + Y + Z, X, -Y, top));
  d.faces.push_back(panel(o + Z, X, -Z, side));          // -Y side
  d.faces.push_back(panel(o + X + Y + Z, -X, -Z, side));  // +Y side
  d.faces.push_back(panel(o + X + Z, Y, -Z, side));      // +X side
  d.faces.push_back(panel(o + Y + Z, -Y, -Z, side));     // -X side
  for (int i = 0; i < 8; ++i) d.points_world.push_back(o + (i & 1 ? X : Eigen::Vector3d::Zero()) + (i & 2 ? Y : Eigen::Vector3d::Zero()) + (i & 4 ? Z : Eigen::Vector3d::Zero()));
  return d;
}

}  // namespace

std::shared_ptr<ShadowCaster> shadowCasterOf(const Distractor& d, int id) {
  auto c = std::make_shared<ShadowCaster>();
  c->id = id;
  c->faces = d.faces;
  c->centre_world = d.centre_world;
  c->radius_m = d.radius_m;
  return c;
}

bool segmentHitsFace(const Eigen::Vector3d& p_camera, const TexturedQuad& f, const Eigen::Isometry3d& T_camera_world) {
  // Solve t p = O + a U + b V for (t, a, b) (Cramer's rule).
  const Eigen::Vector3d O = T_camera_world * f.origin, U = T_camera_world.linear() * f.u_axis,
                        V = T_camera_world.linear() * f.v_axis;
  Eigen::Matrix3d M;
  M << p_camera, -U, -V;
  const double det = M.determinant();
  if (std::abs(det) < 1e-15) return false;
  const Eigen::Vector3d x = M.inverse() * O;
  const double t = x[0], a = x[1], b = x[2];
  if (!(t > 1e-9 && t < 1.0 - 1e-9) || a < 0 || b < 0) return false;
  return f.triangle ? a + b <= 1.0 : (a <= 1.0 && b <= 1.0);
}

std::vector<Distractor> makeDistractors(int count, const Scene& scene, const Eigen::Vector3d& viewpoint,
                                        const LightRig& rig, const PhotoLibrary* photos, Rng& rng) {
  const PhotoLibrary* lib = photos && !photos->empty() ? photos : nullptr;
  // Footprints taken so far: the boxes, then each distractor.
  std::vector<std::pair<Eigen::Vector2d, double>> taken;
  for (const SceneObject& o : scene.objects)
    taken.emplace_back(o.T_world_object.translation().head<2>(), 0.5 * o.dimensions_m.norm());
  std::vector<Distractor> out;
  for (int i = 0; i < count; ++i) {
    const int kind = rng.uniformInt(0, 3);  // cylinder, sphere, slab, irregular
    const double r = kind == 2 ? 0.2 : rng.uniform(0.025, 0.12);
    Eigen::Vector2d at = scene.centre_world.head<2>();
    bool placed = false;
    // The first one, a third of the time, in the foreground: 30-70 % of the way
    // from the group towards the camera.
    const Eigen::Vector2d towards = viewpoint.head<2>() - scene.centre_world.head<2>();
    const bool foreground = i == 0 && rng.chance(0.35) && towards.norm() > 0.5;  // not in close-ups
    for (int attempt = 0; attempt < 40 && !placed; ++attempt) {
      // Close to the group: 0.3 to 1.6 group radii from its centre.
      const double ang = rng.uniform(0, 2 * kPi), dist = scene.radius_m * rng.uniform(0.3, 1.6) + r;
      at = scene.centre_world.head<2>() + dist * Eigen::Vector2d(std::cos(ang), std::sin(ang));
      if (foreground && attempt < 20)
        at = scene.centre_world.head<2>() + rng.uniform(0.3, 0.7) * towards +
             scene.radius_m * Eigen::Vector2d(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5));
      placed = true;
      for (const auto& t : taken) placed &= (at - t.first).norm() > t.second + r + 0.01;
    }
    if (!placed) continue;
    taken.emplace_back(at, r);
    if (kind == 0) {
      out.push_back(makeCylinder(at, r * rng.uniform(0.4, 0.8), rng.uniform(0.05, 0.35), lib, rng));
    } else if (kind == 1) {
      // 80 facets look round enough below about 6 cm; bigger balls get 320.
      out.push_back(makeBlob(Eigen::Vector3d(at.x(), at.y(), 0), Eigen::Vector3d::Constant(r * 0.8), 0.0, r > 0.075 ? 2 : 1, rng));
    } else if (kind == 2) {
      out.push_back(makeSlab(at, rng.uniform(0, 2 * kPi), rng, lib));
    } else {
      const Eigen::Vector3d radii(r * rng.uniform(0.5, 1.0), r * rng.uniform(0.5, 1.0), r * rng.uniform(0.3, 1.2));
      out.push_back(makeBlob(Eigen::Vector3d(at.x(), at.y(), 0), radii, rng.uniform(0.15, 0.35), 1, rng));
    }
    Distractor& d = out.back();
    for (const Eigen::Vector3d& p : d.points_world) d.centre_world += p / double(d.points_world.size());
    for (const Eigen::Vector3d& p : d.points_world) d.radius_m = std::max(d.radius_m, (p - d.centre_world).norm() + 1e-6);
  }
  // Light them now that all exist: the boxes (in rig) and the other distractors cast shadows.
  LightRig lit = rig;
  for (size_t j = 0; j < out.size(); ++j) lit.casters.push_back(shadowCasterOf(out[j], kFirstDistractorCasterId + int(j)));
  for (size_t j = 0; j < out.size(); ++j) {
    lit.receiver_id = kFirstDistractorCasterId + int(j);
    for (TexturedQuad& q : out[j].faces) {
      const Eigen::Vector3d n = q.v_axis.cross(q.u_axis);
      if (q.texture) {
        q.texture = std::make_shared<TexturePyramid>(shadeSurface(q.texture->levels[0], q.origin, q.u_axis, q.v_axis, lit, out[j].gloss));
      } else {
        const Eigen::Vector3d centre = q.origin + (q.triangle ? 1.0 / 3.0 : 0.5) * (q.u_axis + q.v_axis);
        q.flat_bgr = shadeColour(q.flat_bgr, centre, n, lit, out[j].gloss);
      }
    }
  }
  return out;
}

}  // namespace render
}  // namespace centerpose_track
