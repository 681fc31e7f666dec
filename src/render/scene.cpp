// Samples a synthetic scene (issue 3): objects of a category on the floor of a
// room, one directional light + ambient (Lambert per face, baked into the
// textures) and the objects' soft shadows baked into the floor texture.
#include "centerpose_track/render/scene.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "centerpose_track/render/texture_generator.h"

namespace centerpose_track {
namespace render {

// The six faces of a box, in the order of kCuboidFaces (front, back, right,
// left, top, bottom), u right and v down as seen from outside.
std::vector<TexturedQuad> boxFaceGeometry(const Eigen::Vector3d& dims) {
  const double w = dims.x(), h = dims.y(), d = dims.z();
  const double hx = w / 2, hy = h / 2, hz = d / 2;
  auto quad = [](Eigen::Vector3d o, Eigen::Vector3d u, Eigen::Vector3d v) {
    TexturedQuad q;
    q.origin = o;
    q.u_axis = u;
    q.v_axis = v;
    return q;
  };
  return {quad({-hx, hy, hz}, {w, 0, 0}, {0, -h, 0}),  quad({hx, hy, -hz}, {-w, 0, 0}, {0, -h, 0}),
          quad({hx, hy, hz}, {0, 0, -d}, {0, -h, 0}),  quad({-hx, hy, -hz}, {0, 0, d}, {0, -h, 0}),
          quad({-hx, hy, -hz}, {w, 0, 0}, {0, 0, d}),  quad({-hx, -hy, hz}, {w, 0, 0}, {0, 0, -d})};
}

// Splits a world-frame rectangle into nu x nv tiles of one texture (each tile
// picks its own mip level).
void addTiled(const Eigen::Vector3d& origin, const Eigen::Vector3d& u, const Eigen::Vector3d& v, double tile_m,
              const std::shared_ptr<TexturePyramid>& tex, cv::Vec3b flat, std::vector<TexturedQuad>* out) {
  const int nu = std::max(1, int(std::ceil(u.norm() / tile_m))), nv = std::max(1, int(std::ceil(v.norm() / tile_m)));
  const double cols = tex ? tex->levels[0].cols : 1, rows = tex ? tex->levels[0].rows : 1;
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      TexturedQuad q;
      q.origin = origin + u * (double(i) / nu) + v * (double(j) / nv);
      q.u_axis = u / nu;
      q.v_axis = v / nv;
      q.texture = tex;
      q.texel_rect = cv::Rect2d(cols * i / nu, rows * j / nv, cols / nu, rows / nv);
      q.flat_bgr = flat;
      q.label = 0;
      out->push_back(q);
    }
}

namespace {

constexpr double kPi = 3.14159265358979323846;

// Footprint radius on the floor: half the diagonal of width x depth.
double footprintRadius(const Eigen::Vector3d& dims) { return 0.5 * std::hypot(dims.x(), dims.z()); }

// Object standing on the floor: object y along world z, yaw about world z.
Eigen::Isometry3d standingPose(double x, double y, double yaw, double height_m) {
  Eigen::Matrix3d R;
  const Eigen::Vector3d x_axis(std::cos(yaw), std::sin(yaw), 0.0), y_axis(0, 0, 1);
  R.col(0) = x_axis;
  R.col(1) = y_axis;
  R.col(2) = x_axis.cross(y_axis);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(x, y, 0.5 * height_m);
  return T;
}

cv::Mat shade(const cv::Mat& tex, double factor, const cv::Scalar& tint) {
  cv::Mat out;
  cv::multiply(tex, cv::Scalar(factor * tint[0], factor * tint[1], factor * tint[2]), out);
  return out;
}

void buildBoxFaces(const SceneOptions& options, const Light& light, int index, Rng& rng, SceneObject* object) {
  object->faces = boxFaceGeometry(object->dimensions_m);
  const PackageDesign design = samplePackageDesign(rng);
  const BoxFaceRole roles[6] = {BoxFaceRole::kFront, BoxFaceRole::kBack, BoxFaceRole::kSide,
                                BoxFaceRole::kSide,  BoxFaceRole::kTopBottom, BoxFaceRole::kTopBottom};
  for (int f = 0; f < 6; ++f) {
    TexturedQuad& q = object->faces[f];
    q.label = static_cast<uint16_t>(1 + index * kLabelsPerObject + f);
    q.flat_bgr = debugFaceColour(index, f);
    if (options.flat) continue;
    const cv::Size size(std::clamp(int(std::lround(q.u_axis.norm() * options.object_texels_per_m * options.texel_scale)), 16, 640),
                        std::clamp(int(std::lround(q.v_axis.norm() * options.object_texels_per_m * options.texel_scale)), 16, 640));
    Rng texels = rng.child();  // size follows the resolution (Rng::child)
    const cv::Mat tex = makeBoxFaceTexture(size, roles[f], design, texels);
    // Lambert per face: ambient + diffuse * max(0, n . l), n in the world.
    const Eigen::Vector3d n_world = object->T_world_object.linear() * q.v_axis.cross(q.u_axis).normalized();
    const double factor = light.ambient + light.diffuse * std::max(0.0, n_world.dot(light.direction_world));
    q.texture = std::make_shared<TexturePyramid>(shade(tex, factor, light.tint));
    q.texel_rect = cv::Rect2d(0, 0, size.width, size.height);
  }
}

// Darkens the floor texture where the objects cast shadows (projected along the
// light) and around their footprints (contact shadow).
void bakeShadows(const Scene& scene, double x_min, double y_max, double ppm, cv::Mat* floor_tex) {
  const Light& L = scene.light;
  const double lit = L.ambient + L.diffuse * std::max(0.05, L.direction_world.z());
  const double shadow_depth = 1.0 - L.ambient / lit;
  auto toTexel = [&](const Eigen::Vector3d& p) { return cv::Point2f(float((p.x() - x_min) * ppm), float((y_max - p.y()) * ppm)); };
  for (const SceneObject& o : scene.objects) {
    std::vector<cv::Point2f> cast, foot;
    const Eigen::Vector3d half = 0.5 * o.dimensions_m;
    for (int sx = -1; sx <= 1; sx += 2)
      for (int sy = -1; sy <= 1; sy += 2)
        for (int sz = -1; sz <= 1; sz += 2) {
          const Eigen::Vector3d p = o.T_world_object * Eigen::Vector3d(sx * half.x(), sy * half.y(), sz * half.z());
          const Eigen::Vector3d onto = p - (p.z() / std::max(0.05, L.direction_world.z())) * L.direction_world;
          cast.push_back(toTexel(onto));
          if (sy < 0) foot.push_back(toTexel(p));
        }
    std::vector<cv::Point2f> hull;
    cv::convexHull(cast, hull);
    const float blur_px = float(0.02 * ppm + 1.0);
    cv::Rect roi = cv::boundingRect(hull);
    const int margin = int(4 * blur_px + 0.1 * ppm);
    roi = cv::Rect(roi.x - margin, roi.y - margin, roi.width + 2 * margin, roi.height + 2 * margin) &
          cv::Rect(0, 0, floor_tex->cols, floor_tex->rows);
    if (roi.area() <= 0) continue;
    cv::Mat mask_shadow = cv::Mat::zeros(roi.size(), CV_32F), mask_contact = cv::Mat::zeros(roi.size(), CV_32F);
    auto shifted = [&](const std::vector<cv::Point2f>& pts, double grow) {
      cv::Point2f c(0, 0);
      for (auto& p : pts) c += p;
      c *= 1.0f / pts.size();
      std::vector<cv::Point> out;
      for (auto& p : pts) out.emplace_back(cv::Point2f(c + (p - c) * float(grow)) - cv::Point2f(float(roi.x), float(roi.y)));
      return out;
    };
    cv::fillConvexPoly(mask_shadow, shifted(hull, 1.0), cv::Scalar(shadow_depth), cv::LINE_AA);
    std::vector<cv::Point2f> foot_hull;
    cv::convexHull(foot, foot_hull);
    cv::fillConvexPoly(mask_contact, shifted(foot_hull, 1.12), cv::Scalar(0.45), cv::LINE_AA);
    cv::GaussianBlur(mask_shadow, mask_shadow, cv::Size(0, 0), blur_px);
    cv::GaussianBlur(mask_contact, mask_contact, cv::Size(0, 0), 2.5 * blur_px);
    cv::Mat keep = 1.0 - cv::max(mask_shadow, mask_contact);
    cv::Mat part;
    (*floor_tex)(roi).convertTo(part, CV_32FC3);
    cv::Mat keep3;
    cv::merge(std::vector<cv::Mat>{keep, keep, keep}, keep3);
    cv::multiply(part, keep3, part);
    part.convertTo((*floor_tex)(roi), CV_8UC3);
  }
}

}  // namespace

std::vector<std::string> knownCategories() { return {"box"}; }

bool isKnownCategory(const std::string& category) {
  const auto known = knownCategories();
  return std::find(known.begin(), known.end(), category) != known.end();
}

Eigen::Vector3d sampleDimensions(const std::string& category, Rng& rng) {
  // "box": cereal or tea boxes, width 0.15-0.35, height 0.15-0.40, depth 0.05-0.15 m.
  const double h = rng.uniform(0.15, 0.40);
  const double w = std::clamp(h * rng.uniform(0.45, 1.4), 0.15, 0.35);
  const double d = std::clamp(w * rng.uniform(0.2, 0.6), 0.05, 0.15);
  return Eigen::Vector3d(w, h, d);
}

cv::Vec3b debugFaceColour(int object_index, int face) {
  // Saturated hues 30 apart per face, a different value per object: all distinct
  // from the grey room of the debug mode.
  static const cv::Vec3b kFaceColours[6] = {{0, 0, 255}, {0, 255, 0}, {255, 0, 0},
                                            {0, 255, 255}, {255, 0, 255}, {255, 255, 0}};
  const cv::Vec3b c = kFaceColours[face % 6];
  const int scale = 255 - 40 * (object_index % 4);
  return cv::Vec3b(uchar(c[0] * scale / 255), uchar(c[1] * scale / 255), uchar(c[2] * scale / 255));
}

Scene sampleObjects(const SceneOptions& options, Rng& rng) {
  Scene scene;
  std::vector<Eigen::Vector2d> positions;
  std::vector<double> radii;
  for (int i = 0; i < options.num_objects; ++i) {
    SceneObject o;
    o.id = i;
    o.category = options.category;
    o.dimensions_m = sampleDimensions(options.category, rng);
    const double r = footprintRadius(o.dimensions_m);
    Eigen::Vector2d p(0, 0);
    for (int attempt = 0; attempt < 200 && i > 0; ++attempt) {
      // Next to a random earlier object, a gap of 2-25 cm between the footprints' circles.
      const int j = rng.uniformInt(0, i - 1);
      const double angle = rng.uniform(0, 2 * kPi);
      const double dist = radii[j] + r + rng.uniform(0.02, 0.25);
      p = positions[j] + dist * Eigen::Vector2d(std::cos(angle), std::sin(angle));
      bool clear = true;
      for (int k = 0; k < i; ++k) clear &= (p - positions[k]).norm() > radii[k] + r + 0.01;
      if (clear) break;
    }
    positions.push_back(p);
    radii.push_back(r);
    o.T_world_object = standingPose(p.x(), p.y(), rng.uniform(0, 2 * kPi), o.dimensions_m.y());
    scene.objects.push_back(o);
  }
  double max_h = 0.0;
  for (const SceneObject& o : scene.objects) max_h = std::max(max_h, o.dimensions_m.y());
  setBoundingSphere(max_h, 0.05, &scene);
  return scene;
}

void setBoundingSphere(double height_m, double min_radius_m, Scene* scene) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const SceneObject& o : scene->objects) centre += o.T_world_object.translation();
  if (!scene->objects.empty()) centre /= double(scene->objects.size());
  centre.z() = 0.5 * height_m;
  double radius = min_radius_m;
  for (const SceneObject& o : scene->objects)
    radius = std::max(radius, (o.T_world_object.translation() - centre).norm() + 0.5 * o.dimensions_m.norm());
  scene->centre_world = centre;
  scene->radius_m = radius;
}

void finishScene(const SceneOptions& options, double min_half_extent_m, Rng& rng, Scene* scene) {
  // 1. Light: from above at 35-80 degrees elevation, warm or cool white.
  Light& L = scene->light;
  const double az = rng.uniform(0, 2 * kPi), el = rng.uniform(35, 80) * kPi / 180.0;
  L.direction_world = Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  L.ambient = rng.uniform(0.45, 0.7);
  L.diffuse = rng.uniform(0.35, 0.65);
  const double warm = rng.uniform(-0.08, 0.08);
  L.tint = cv::Scalar(1.0 - warm, 1.0, 1.0 + warm);
  if (options.flat) {
    L.ambient = 1.0;
    L.diffuse = 0.0;
    L.tint = cv::Scalar(1, 1, 1);
  }
  // 2. Objects' textures.
  for (size_t i = 0; i < scene->objects.size(); ++i) buildBoxFaces(options, L, int(i), rng, &scene->objects[i]);

  // 3. Room: the camera circle fits inside with a margin; the objects are off-centre.
  const Eigen::Vector3d& c = scene->centre_world;
  const double m = min_half_extent_m + 0.3;
  const double x_min = c.x() - m - rng.uniform(0.0, 2.5), x_max = c.x() + m + rng.uniform(0.0, 2.5);
  const double y_min = c.y() - m - rng.uniform(0.0, 2.5), y_max = c.y() + m + rng.uniform(0.0, 2.5);
  const double height = rng.uniform(2.4, 3.2);
  const double ex = x_max - x_min, ey = y_max - y_min;
  const double floor_ppm = options.texel_scale * std::min(400.0, 3600.0 / std::max(ex, ey));
  std::shared_ptr<TexturePyramid> floor_tex, wall_tex[4], ceiling_tex;
  const double wall_ppm = options.texel_scale * std::min(150.0, 2400.0 / std::max(ex, ey));
  const double lit_floor = L.ambient + L.diffuse * L.direction_world.z();
  if (!options.flat) {
    // Each texture from its own sub-stream: its size follows the resolution (Rng::child).
    Rng floor_texels = rng.child();
    cv::Mat floor = makeFloorTexture(cv::Size(int(ex * floor_ppm), int(ey * floor_ppm)), floor_ppm, floor_texels);
    bakeShadows(*scene, x_min, y_max, floor_ppm, &floor);
    floor_tex = std::make_shared<TexturePyramid>(shade(floor, lit_floor, L.tint), 10);
    for (int w = 0; w < 4; ++w) {
      const double len = (w < 2 ? ex : ey);
      Rng wall_texels = rng.child();
      cv::Mat wall = makeWallTexture(cv::Size(int(len * wall_ppm), int(height * wall_ppm)), wall_ppm, wall_texels);
      wall_tex[w] = std::make_shared<TexturePyramid>(shade(wall, L.ambient + L.diffuse * rng.uniform(0.1, 0.6), L.tint));
    }
    Rng ceiling_texels = rng.child();
    cv::Mat ceiling = makeCeilingTexture(cv::Size(int(ex * 40), int(ey * 40)), ceiling_texels);
    ceiling_tex = std::make_shared<TexturePyramid>(shade(ceiling, L.ambient, L.tint));
    const cv::Mat& cl = ceiling_tex->levels.back();
    const cv::Scalar mean = cv::mean(cl);
    scene->clear_bgr = mean;
  } else {
    scene->clear_bgr = cv::Scalar(220, 220, 220);
  }
  // Each surface faces into the room: u right, v down as seen from inside.
  auto& room = scene->room;
  room.clear();
  addTiled({x_min, y_max, 0}, {ex, 0, 0}, {0, -ey, 0}, 0.5, floor_tex, cv::Vec3b(90, 90, 90), &room);
  addTiled({x_min, y_max, height}, {ex, 0, 0}, {0, 0, -height}, 1.0, wall_tex[0], cv::Vec3b(160, 160, 160), &room);
  addTiled({x_max, y_min, height}, {-ex, 0, 0}, {0, 0, -height}, 1.0, wall_tex[1], cv::Vec3b(150, 150, 150), &room);
  addTiled({x_max, y_max, height}, {0, -ey, 0}, {0, 0, -height}, 1.0, wall_tex[2], cv::Vec3b(170, 170, 170), &room);
  addTiled({x_min, y_min, height}, {0, ey, 0}, {0, 0, -height}, 1.0, wall_tex[3], cv::Vec3b(140, 140, 140), &room);
  addTiled({x_min, y_min, height}, {ex, 0, 0}, {0, ey, 0}, 2.0, ceiling_tex, cv::Vec3b(220, 220, 220), &room);
}

}  // namespace render
}  // namespace centerpose_track
