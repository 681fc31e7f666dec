// Domain-randomised scenes: box shapes and resting faces, the camera's framing,
// and the lit, photo-textured scene (packaging, distractors, table, floor,
// walls, shadows). Every choice comes from the scene's Rng, so a seed and a
// photo set give the same scene anywhere.
#include "centerpose_track/render/domain_randomisation.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "centerpose_track/render/distractors.h"
#include "centerpose_track/render/lighting.h"
#include "centerpose_track/render/packaging.h"
#include "centerpose_track/render/texture_generator.h"

namespace centerpose_track {
namespace render {
namespace {
constexpr double kPi = 3.14159265358979323846;

// Horizontal extent (the two sides that are not up) of a resting box.
Eigen::Vector2d footprint(const Eigen::Vector3d& dims, int up_axis) {
  const int a = up_axis / 2;
  return Eigen::Vector2d(dims[(a + 1) % 3], dims[(a + 2) % 3]);
}

// A surface photo repeated at tile_m metres per copy, px_per_m texels per metre.
cv::Mat tiledPhoto(const PhotoLibrary& photos, cv::Size size, double px_per_m, double tile_m, Rng& rng) {
  const int tile_px = std::max(8, int(tile_m * px_per_m));
  cv::Mat tile = photos.sample(PhotoKind::kSurface, cv::Size(tile_px, tile_px), rng);
  if (tile.empty()) return cv::Mat();
  // Mirror every other copy, so the seams continue.
  cv::Mat flipped_x, flipped_y, flipped_xy;
  cv::flip(tile, flipped_x, 1);
  cv::flip(tile, flipped_y, 0);
  cv::flip(tile, flipped_xy, -1);
  cv::Mat row0, row1, block;
  cv::hconcat(tile, flipped_x, row0);
  cv::hconcat(flipped_y, flipped_xy, row1);
  cv::vconcat(row0, row1, block);
  cv::Mat big;
  cv::repeat(block, size.height / block.rows + 1, size.width / block.cols + 1, big);
  return big(cv::Rect(0, 0, size.width, size.height)).clone();
}

std::shared_ptr<TexturePyramid> pyramid(const cv::Mat& m, int levels = 8) { return std::make_shared<TexturePyramid>(m, levels); }

// A box (cuboid) of the room or the table, label 0: centre, half sizes, one texture for all faces.
void addBlock(const Eigen::Vector3d& c, const Eigen::Vector3d& half, const cv::Mat& tex, const LightRig& rig,
              std::vector<TexturedQuad>* out) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = c;
  for (TexturedQuad q : boxFaceGeometry(2 * half)) {
    q.origin = T * q.origin;
    q.texture = pyramid(shadeSurface(tex, q.origin, q.u_axis, q.v_axis, rig, 0.1));
    q.texel_rect = cv::Rect2d(0, 0, tex.cols, tex.rows);
    q.label = 0;
    out->push_back(q);
  }
}
}  // namespace

Eigen::Vector3d sampleRandomisedDimensions(Rng& rng) {
  const double longest = std::exp(rng.uniform(std::log(0.03), std::log(0.6)));
  Eigen::Vector3d d;
  for (int a = 0; a < 3; ++a) d[a] = std::max(0.03, longest / std::exp(rng.uniform(0.0, std::log(6.0))));
  d[rng.uniformInt(0, 2)] = longest;
  return d;
}

Eigen::Matrix3d restingRotation(int up_axis, double yaw) {
  // R0 takes the chosen object axis to world z; then yaw about world z.
  static const Eigen::Vector3d kAxes[3] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()};
  Eigen::Matrix3d R0;
  switch (up_axis) {
    case 0: R0 = Eigen::AngleAxisd(-kPi / 2, kAxes[1]).toRotationMatrix(); break;  // +x up
    case 1: R0 = Eigen::AngleAxisd(kPi / 2, kAxes[1]).toRotationMatrix(); break;   // -x up
    case 2: R0 = Eigen::AngleAxisd(kPi / 2, kAxes[0]).toRotationMatrix(); break;   // +y up (upright)
    case 3: R0 = Eigen::AngleAxisd(-kPi / 2, kAxes[0]).toRotationMatrix(); break;  // -y up (upside down)
    case 4: R0 = Eigen::Matrix3d::Identity(); break;                                // +z up (on its back)
    default: R0 = Eigen::AngleAxisd(kPi, kAxes[0]).toRotationMatrix(); break;      // -z up (on its front)
  }
  return Eigen::AngleAxisd(yaw, kAxes[2]).toRotationMatrix() * R0;
}

Scene sampleObjectsRandomised(const SceneOptions& options, const DomainRandomisation& dr, Rng& rng) {
  Scene scene;
  std::vector<Eigen::Vector2d> positions;
  std::vector<double> radii;
  double max_h = 0.0;
  for (int i = 0; i < options.num_objects; ++i) {
    SceneObject o;
    o.id = i;
    o.category = options.category;
    o.dimensions_m = sampleRandomisedDimensions(rng);
    const int up = rng.chance(dr.lying_probability) ? rng.uniformInt(0, 5) : 2;
    const double yaw = rng.uniform(0, 2 * kPi);
    const double r = 0.5 * footprint(o.dimensions_m, up).norm();
    Eigen::Vector2d p(0, 0);
    for (int attempt = 0; attempt < 200 && i > 0; ++attempt) {
      const int j = rng.uniformInt(0, i - 1);
      const double angle = rng.uniform(0, 2 * kPi);
      p = positions[j] + (radii[j] + r + rng.uniform(0.01, 0.2)) * Eigen::Vector2d(std::cos(angle), std::sin(angle));
      bool clear = true;
      for (int k = 0; k < i; ++k) clear &= (p - positions[k]).norm() > radii[k] + r + 0.005;
      if (clear) break;
    }
    positions.push_back(p);
    radii.push_back(r);
    const double height = o.dimensions_m[up / 2];
    o.T_world_object.linear() = restingRotation(up, yaw);
    o.T_world_object.translation() = Eigen::Vector3d(p.x(), p.y(), 0.5 * height);
    max_h = std::max(max_h, height);
    scene.objects.push_back(o);
  }
  setBoundingSphere(max_h, 0.03, &scene);
  return scene;
}

void sampleFraming(const Scene& scene, const DomainRandomisation& dr, Rng& rng, Eigen::Vector3d* target,
                   double* radius, TrajectoryOptions* path) {
  *target = scene.centre_world;
  *radius = scene.radius_m;
  path->min_distance_m = 0.08;  // a 3 cm box seen from close up
  const double u = rng.uniform();
  if (u < dr.close_up_probability && !scene.objects.empty()) {
    // One box fills most of the frame (its bounding sphere overfills the view).
    const SceneObject& o = scene.objects[size_t(rng.uniformInt(0, int(scene.objects.size()) - 1))];
    *target = o.T_world_object.translation();
    *radius = 0.5 * o.dimensions_m.norm();
    path->min_fill = 1.3;
    path->max_fill = 2.0;
  } else if (u < dr.close_up_probability + dr.border_probability) {
    // Aim beside the group: its objects cross the image border.
    const double ang = rng.uniform(0, 2 * kPi), off = scene.radius_m * rng.uniform(0.7, 1.3);
    *target += off * Eigen::Vector3d(std::cos(ang), std::sin(ang), 0.0);
  }
}

void finishSceneRandomised(const SceneOptions& options, const DomainRandomisation& dr, double min_half_extent_m,
                           const Eigen::Vector3d& viewpoint, Rng& rng, Scene* scene) {
  const PhotoLibrary* photos = dr.photos && !dr.photos->empty() ? dr.photos.get() : nullptr;
  const bool surfaces = photos && photos->count(PhotoKind::kSurface) > 0;
  // 1. Lights; the boxes block them (cast shadows onto each other and the distractors).
  const LightRig rig = sampleLightRig(dr.max_lights, viewpoint, rng);
  scene->light.ambient = rig.ambient_bgr[1];
  scene->light.direction_world = rig.sources.front().direction_world;
  LightRig shadowed = rig;
  for (size_t i = 0; i < scene->objects.size(); ++i) {
    auto c = std::make_shared<ShadowCaster>();
    c->id = int(i);
    c->is_box = true;
    c->T_world_box = scene->objects[i].T_world_object;
    c->box_dimensions_m = scene->objects[i].dimensions_m;
    c->centre_world = c->T_world_box.translation();
    c->radius_m = 0.5 * c->box_dimensions_m.norm();
    shadowed.casters.push_back(c);
  }
  // 2. Distractors around the boxes; then they block the light too.
  scene->distractors = makeDistractors(rng.uniformInt(dr.min_distractors, std::max(dr.min_distractors, dr.max_distractors)),
                                       *scene, viewpoint, shadowed, photos, rng);
  for (size_t j = 0; j < scene->distractors.size(); ++j)
    shadowed.casters.push_back(shadowCasterOf(scene->distractors[j], kFirstDistractorCasterId + int(j)));
  // 3. Packaging on the boxes, lit per texel (highlights on glossy print, shadows of the others).
  for (size_t i = 0; i < scene->objects.size(); ++i) {
    SceneObject& o = scene->objects[i];
    o.faces = boxFaceGeometry(o.dimensions_m);
    Rng texels = rng.child();  // texture sizes follow the resolution (Rng::child)
    const std::vector<cv::Mat> tex =
        makePackagingTextures(o.dimensions_m, options.object_texels_per_m * options.texel_scale, photos, texels);
    const double gloss = rng.chance(0.5) ? rng.uniform(0.1, 0.7) : 0.0;
    shadowed.receiver_id = int(i);
    for (int f = 0; f < 6; ++f) {
      TexturedQuad& q = o.faces[f];
      q.label = static_cast<uint16_t>(1 + int(i) * kLabelsPerObject + f);
      q.flat_bgr = debugFaceColour(int(i), f);
      const Eigen::Vector3d origin_w = o.T_world_object * q.origin;
      q.texture = pyramid(shadeSurface(tex[f], origin_w, o.T_world_object.linear() * q.u_axis,
                                       o.T_world_object.linear() * q.v_axis, shadowed, gloss));
      q.texel_rect = cv::Rect2d(0, 0, tex[f].cols, tex[f].rows);
    }
  }
  std::vector<std::vector<Eigen::Vector3d>> casters;
  for (const SceneObject& o : scene->objects) {
    casters.emplace_back();
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d s((k & 1) ? 0.5 : -0.5, (k & 2) ? 0.5 : -0.5, (k & 4) ? 0.5 : -0.5);
      casters.back().push_back(o.T_world_object * s.cwiseProduct(o.dimensions_m));
    }
  }
  for (const Distractor& d : scene->distractors) casters.push_back(d.points_world);

  // 4. Room: the camera circle fits inside; on a table (top at z = 0) or the floor.
  const Eigen::Vector3d& c = scene->centre_world;
  const double m = min_half_extent_m + 0.3;
  const double x_min = c.x() - m - rng.uniform(0.0, 2.0), x_max = c.x() + m + rng.uniform(0.0, 2.0);
  const double y_min = c.y() - m - rng.uniform(0.0, 2.0), y_max = c.y() + m + rng.uniform(0.0, 2.0);
  const bool table = rng.chance(dr.table_probability);
  const double floor_z = table ? -rng.uniform(0.68, 0.8) : 0.0;
  const double height = rng.uniform(2.4, 3.0);
  const double ex = x_max - x_min, ey = y_max - y_min;
  const double floor_ppm = options.texel_scale * std::min(400.0, 3600.0 / std::max(ex, ey));
  const double wall_ppm = options.texel_scale * std::min(150.0, 2400.0 / std::max(ex, ey));
  // Each texture from its own sub-stream: its size follows the resolution (Rng::child).
  cv::Mat floor;
  Rng floor_texels = rng.child();
  const double floor_tile_m = rng.uniform(0.25, 0.8);
  if (surfaces) floor = tiledPhoto(*photos, cv::Size(int(ex * floor_ppm), int(ey * floor_ppm)), floor_ppm, floor_tile_m, floor_texels);
  if (floor.empty()) floor = makeFloorTexture(cv::Size(int(ex * floor_ppm), int(ey * floor_ppm)), floor_ppm, floor_texels);
  if (!table) bakePlaneShadows(casters, rig, 0.0, x_min, y_max, floor_ppm, &floor);
  auto& room = scene->room;
  room.clear();
  const Eigen::Vector3d fo(x_min, y_max, floor_z), fu(ex, 0, 0), fv(0, -ey, 0);
  addTiled(fo, fu, fv, 0.5, pyramid(shadeSurface(floor, fo, fu, fv, rig, 0.15), 10), cv::Vec3b(90, 90, 90), &room);
  if (table) {
    // Table top around everything on it, a frame and four legs.
    double hx = 0.1, hy = 0.1;
    for (const auto& pts : casters)
      for (const Eigen::Vector3d& p : pts) hx = std::max(hx, std::abs(p.x() - c.x())), hy = std::max(hy, std::abs(p.y() - c.y()));
    hx += rng.uniform(0.05, 0.6);
    hy += rng.uniform(0.05, 0.6);
    const double ppm = options.texel_scale * std::min(500.0, 1600.0 / std::max(hx, hy));
    const cv::Size size(std::max(8, int(2 * hx * ppm)), std::max(8, int(2 * hy * ppm)));
    cv::Mat top;
    Rng top_texels = rng.child();
    const double top_tile_m = rng.uniform(0.3, 1.0);
    if (surfaces) top = tiledPhoto(*photos, size, ppm, top_tile_m, top_texels);
    if (top.empty()) top = makeFloorTexture(size, ppm, top_texels);
    bakePlaneShadows(casters, rig, 0.0, c.x() - hx, c.y() + hy, ppm, &top);
    const Eigen::Vector3d to(c.x() - hx, c.y() + hy, 0.0), tu(2 * hx, 0, 0), tv(0, -2 * hy, 0);
    room.push_back(TexturedQuad());
    TexturedQuad& q = room.back();
    q.origin = to;
    q.u_axis = tu;
    q.v_axis = tv;
    q.texture = pyramid(shadeSurface(top, to, tu, tv, rig, rng.uniform(0.0, 0.4)), 10);
    q.texel_rect = cv::Rect2d(0, 0, top.cols, top.rows);
    q.flat_bgr = cv::Vec3b(120, 120, 120);
    const cv::Mat edge = top(cv::Rect(0, 0, top.cols, std::max(2, top.rows / 20))).clone();
    const double t = 0.03;
    // The frame under the top (its top face is hidden by the table top).
    addBlock(Eigen::Vector3d(c.x(), c.y(), -t / 2 - 0.0005), Eigen::Vector3d(hx, hy, t / 2), edge, rig, &room);
    for (int k = 0; k < 4; ++k) {
      const double lx = c.x() + ((k & 1) ? 1 : -1) * (hx - 0.06), ly = c.y() + ((k & 2) ? 1 : -1) * (hy - 0.06);
      addBlock(Eigen::Vector3d(lx, ly, 0.5 * (floor_z - t)), Eigen::Vector3d(0.025, 0.025, 0.5 * (-t - floor_z)), edge, rig, &room);
    }
  }
  // Walls: a surface photo with photos hung on it (posters, windows), or procedural.
  const double top_z = floor_z + height;
  for (int w = 0; w < 4; ++w) {
    const double len = w < 2 ? ex : ey;
    const cv::Size size(std::max(8, int(len * wall_ppm)), std::max(8, int(height * wall_ppm)));
    cv::Mat wall;
    Rng wall_texels = rng.child();
    if (surfaces && rng.chance(0.7)) wall = tiledPhoto(*photos, size, wall_ppm, rng.uniform(0.5, 2.0), wall_texels);
    if (wall.empty()) wall = makeWallTexture(size, wall_ppm, wall_texels);
    for (int p = photos ? rng.uniformInt(0, 3) : 0; p > 0; --p) {
      const cv::Size ps(std::max(4, int(rng.uniform(0.4, 1.6) * wall_ppm)), std::max(4, int(rng.uniform(0.3, 1.2) * wall_ppm)));
      const cv::Rect r = cv::Rect(rng.uniformInt(0, std::max(0, size.width - ps.width)),
                                  rng.uniformInt(0, std::max(0, size.height / 2 - ps.height / 2)), ps.width, ps.height) &
                         cv::Rect(0, 0, size.width, size.height);
      cv::Mat pic = photos->sample(PhotoKind::kScene, r.size(), wall_texels);
      if (!pic.empty() && r.area() > 0) pic.copyTo(wall(r));
    }
    static const Eigen::Vector3d kOrigin[4] = {{0, 1, 0}, {1, 0, 0}, {1, 1, 0}, {0, 0, 0}};
    const Eigen::Vector3d o(kOrigin[w].x() ? x_max : x_min, kOrigin[w].y() ? y_max : y_min, top_z);
    const Eigen::Vector3d u = w == 0 ? Eigen::Vector3d(ex, 0, 0) : w == 1 ? Eigen::Vector3d(-ex, 0, 0)
                            : w == 2 ? Eigen::Vector3d(0, -ey, 0) : Eigen::Vector3d(0, ey, 0);
    const Eigen::Vector3d v(0, 0, -height);
    addTiled(o, u, v, 1.0, pyramid(shadeSurface(wall, o, u, v, rig, 0.0)), cv::Vec3b(150, 150, 150), &room);
  }
  Rng ceiling_texels = rng.child();
  cv::Mat ceiling = makeCeilingTexture(cv::Size(int(ex * 40), int(ey * 40)), ceiling_texels);
  const Eigen::Vector3d co(x_min, y_min, top_z), cu(ex, 0, 0), cv_(0, ey, 0);
  auto ceiling_tex = pyramid(shadeSurface(ceiling, co, cu, cv_, rig, 0.0));
  scene->clear_bgr = cv::mean(ceiling_tex->levels.back());
  addTiled(co, cu, cv_, 2.0, ceiling_tex, cv::Vec3b(220, 220, 220), &room);
}

}  // namespace render
}  // namespace centerpose_track
