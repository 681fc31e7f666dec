// Distractor objects of the domain-randomised scenes: cylinders (cans, mugs,
// bottles), spheres (balls, fruit), flat slabs (paper, books, keyboards) and
// irregular lumps, standing near the boxes so that they hide parts of them from
// some viewpoints. They carry kDistractorLabel and are not annotated.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "centerpose_track/render/lighting.h"
#include "centerpose_track/render/photo_library.h"
#include "centerpose_track/render/rng.h"
#include "centerpose_track/render/scene.h"

namespace centerpose_track {
namespace render {

// count distractors on the plane z = 0 around the objects (not overlapping them),
// lit by rig (whose casters are the boxes) and shadowing one another; now and then one stands between the objects and viewpoint_world
// (the camera's first position), in the foreground. photos may be null.
std::vector<Distractor> makeDistractors(int count, const Scene& scene, const Eigen::Vector3d& viewpoint_world,
                                        const LightRig& rig, const PhotoLibrary* photos, Rng& rng);

// Caster ids of distractors (shadows): this plus the distractor's index; boxes
// use their object index.
constexpr int kFirstDistractorCasterId = 1000;
std::shared_ptr<ShadowCaster> shadowCasterOf(const Distractor& distractor, int id);

// True if the segment from the camera centre to p_camera (before p) crosses the
// face (world frame; a triangle if face.triangle).
bool segmentHitsFace(const Eigen::Vector3d& p_camera, const TexturedQuad& face_world,
                     const Eigen::Isometry3d& T_camera_world);

}  // namespace render
}  // namespace centerpose_track
