// Lights of the domain-randomised scenes: ambient plus a few distant lights of
// random colour, Lambert diffuse and Blinn-Phong highlights, baked per texel
// into the (static) textures, and the soft shadows they cast onto a plane.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "centerpose_track/render/rasterizer.h"
#include "centerpose_track/render/rng.h"

namespace centerpose_track {
namespace render {

// Something that blocks the lights, so that boxes and distractors shade one
// another: a box exactly (its cuboid), any other shape by its faces (world
// frame) once the ray meets its bounding sphere.
struct ShadowCaster {
  int id = -1;  // a surface does not shadow itself: the rig's receiver_id is skipped
  bool is_box = false;
  Eigen::Isometry3d T_world_box = Eigen::Isometry3d::Identity();
  Eigen::Vector3d box_dimensions_m = Eigen::Vector3d::Zero();
  std::vector<TexturedQuad> faces;
  Eigen::Vector3d centre_world = Eigen::Vector3d::Zero();
  double radius_m = 0.0;
};

struct LightRig {
  struct Source {
    Eigen::Vector3d direction_world{0, 0, 1};  // unit, from the surface towards the light
    cv::Scalar colour_bgr{1, 1, 1};            // intensity per channel
  };
  cv::Scalar ambient_bgr{0.5, 0.5, 0.5};
  std::vector<Source> sources;
  Eigen::Vector3d viewpoint_world{0, 0, 1};    // where highlights are seen from
  std::vector<std::shared_ptr<const ShadowCaster>> casters;  // none: no cast shadows
  int receiver_id = -1;                                      // the caster being shaded
};

LightRig sampleLightRig(int max_lights, const Eigen::Vector3d& viewpoint_world, Rng& rng);

// Shades a texture that covers the parallelogram origin + a u + b v (world,
// normal v x u): texture * (ambient + diffuse) + gloss * highlight, evaluated on
// a coarse grid (light varies slowly) and interpolated.
cv::Mat shadeSurface(const cv::Mat& texture_bgr, const Eigen::Vector3d& origin_world, const Eigen::Vector3d& u_world,
                     const Eigen::Vector3d& v_world, const LightRig& rig, double gloss);
// One flat colour at a point with a normal (facets of round distractors).
cv::Vec3b shadeColour(const cv::Vec3b& colour_bgr, const Eigen::Vector3d& point_world,
                      const Eigen::Vector3d& normal_world, const LightRig& rig, double gloss);

// Darkens a texture of the horizontal plane z = plane_z (texel (c, r) at world
// (x_min + c / px_per_m, y_max - r / px_per_m)) where each caster (its vertices)
// blocks a light, by that light's share, plus a contact shadow at its footprint.
void bakePlaneShadows(const std::vector<std::vector<Eigen::Vector3d>>& casters, const LightRig& rig, double plane_z,
                      double x_min, double y_max, double px_per_m, cv::Mat* texture_bgr);

}  // namespace render
}  // namespace centerpose_track
