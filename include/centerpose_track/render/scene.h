// A synthetic scene (issue 3): textured objects of one category standing on a
// textured floor (world z up, z = 0) inside a room, lit by one directional light
// plus ambient. Static for a sequence, so shading and floor shadows are baked
// into the textures once.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "centerpose_track/render/rasterizer.h"
#include "centerpose_track/render/rng.h"

namespace centerpose_track {
namespace render {

// Label buffer code: 0 = room, 1 + object_index * kLabelsPerObject + face,
// kDistractorLabel = a distractor (it hides objects but is none).
constexpr int kLabelsPerObject = 8;
constexpr uint16_t kDistractorLabel = 0xFFFF;
inline int labelObjectIndex(uint16_t label) {
  return label == 0 || label == kDistractorLabel ? -1 : (label - 1) / kLabelsPerObject;
}
inline int labelFace(uint16_t label) {
  return label == 0 || label == kDistractorLabel ? -1 : (label - 1) % kLabelsPerObject;
}

struct SceneObject {
  int id = 0;
  std::string category;
  Eigen::Vector3d dimensions_m{0.2, 0.3, 0.07};  // width x, height y, depth z
  Eigen::Isometry3d T_world_object = Eigen::Isometry3d::Identity();
  std::vector<TexturedQuad> faces;  // in the object frame
};

// Something that is not an annotated object but hides and confuses (domain
// randomisation): a can, a ball, a book, a sheet of paper, a lump. Its faces are
// in the world frame and carry kDistractorLabel.
struct Distractor {
  std::string kind;
  std::vector<TexturedQuad> faces;
  std::vector<Eigen::Vector3d> points_world;  // its vertices (shadows, bounds)
  // Bounding sphere (radius 0: none, every face is tested).
  Eigen::Vector3d centre_world = Eigen::Vector3d::Zero();
  double radius_m = 0.0;
  double gloss = 0.0;  // strength of its (baked) highlights
};

struct Light {
  Eigen::Vector3d direction_world{0, 0, 1};  // unit, from the surface towards the light
  double ambient = 0.55;
  double diffuse = 0.5;
  cv::Scalar tint{1, 1, 1};  // white balance of the light, per channel
};

struct SceneOptions {
  std::string category = "box";
  int num_objects = 2;
  double object_texels_per_m = 1200.0;
  // Scales every texture's resolution (floor, walls, objects): small images need
  // fewer texels, and a smaller scene is faster to build.
  double texel_scale = 1.0;
  bool flat = false;  // debug: flat colours, no shading (the renderer's debug mode)
};

struct Scene {
  std::vector<SceneObject> objects;
  std::vector<TexturedQuad> room;  // floor tiles, walls, ceiling, in the world frame
  std::vector<Distractor> distractors;  // none unless domain-randomised
  Light light;
  Eigen::Vector3d centre_world = Eigen::Vector3d::Zero();  // of the objects' bounding sphere
  double radius_m = 0.3;
  cv::Scalar clear_bgr{200, 200, 200};
};

// Categories the renderer can draw ("box" for now). A new shape adds its
// dimension prior and face builder in scene.cpp.
std::vector<std::string> knownCategories();
bool isKnownCategory(const std::string& category);
// Metric dimensions (width, height, depth) from the category's prior.
Eigen::Vector3d sampleDimensions(const std::string& category, Rng& rng);

// Step 1: the objects, standing on the floor without touching each other, close
// enough to occlude one another from some viewpoints.
Scene sampleObjects(const SceneOptions& options, Rng& rng);
// Step 2: the light, the object textures (shaded), then the room around the
// objects with half-size at least min_half_extent_m (so the camera stays inside)
// and the objects' shadows baked into the floor.
// The group's bounding sphere (Scene::centre_world, radius_m): centred over
// the objects' mean position at half the tallest height_m, at least
// min_radius_m, enclosing every object's circumscribed sphere.
void setBoundingSphere(double height_m, double min_radius_m, Scene* scene);

void finishScene(const SceneOptions& options, double min_half_extent_m, Rng& rng, Scene* scene);

// The six faces of a box of dimensions (object frame), in the order of
// kCuboidFaces (front, back, right, left, top, bottom), u right and v down as
// seen from outside; no texture or label yet.
std::vector<TexturedQuad> boxFaceGeometry(const Eigen::Vector3d& dimensions_m);
// Splits a world-frame rectangle into tiles of about tile_m that share one
// texture (each tile picks its own mip level); appends them to out (label 0).
void addTiled(const Eigen::Vector3d& origin, const Eigen::Vector3d& u, const Eigen::Vector3d& v, double tile_m,
              const std::shared_ptr<TexturePyramid>& texture, cv::Vec3b flat_bgr, std::vector<TexturedQuad>* out);

// The flat colour of face f of object i in the debug mode (distinct per face).
cv::Vec3b debugFaceColour(int object_index, int face);

}  // namespace render
}  // namespace centerpose_track
