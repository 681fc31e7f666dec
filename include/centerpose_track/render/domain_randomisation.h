// Domain-randomised scenes (the issue "a model that works on real camera
// images", part 2): real photos on floors, tables, walls and box prints, box
// faces that look like packaging, distractors that occlude, several coloured
// lights with highlights and shadows, grey (mono) frames, close-ups, objects at
// the image border, box shapes from cubes to trays and long boxes lying on any
// face. Off by default: without it the renderer draws exactly what it did before.
#pragma once

#include <memory>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "centerpose_track/render/camera_trajectory.h"
#include "centerpose_track/render/photo_library.h"
#include "centerpose_track/render/rng.h"
#include "centerpose_track/render/scene.h"

namespace centerpose_track {
namespace render {

struct DomainRandomisation {
  bool enabled = false;
  // May be null or empty: procedural textures stand in for the photos.
  std::shared_ptr<const PhotoLibrary> photos;
  double grey_probability = 0.15;      // per sequence: a mono camera (B = G = R)
  double close_up_probability = 0.2;   // the camera frames one object, which fills most of the frame
  double border_probability = 0.2;     // the aim is off the objects: they cross the image border
  double lying_probability = 0.5;      // per object: resting on a random face, not upright
  double table_probability = 0.5;      // the objects stand on a table, not the floor
  int min_distractors = 2, max_distractors = 7;
  int max_lights = 3;
};

// Box dimensions (width x, height y, depth z) in metres: the longest side
// 3-60 cm, the others 1 to 6 times shorter, none under 3 cm; cubes, trays, long
// boxes and plates all occur.
Eigen::Vector3d sampleRandomisedDimensions(Rng& rng);

// Rotation of an object resting on the floor with object axis up_axis (0..5:
// +x, -x, +y, -y, +z, -z) along world z, turned by yaw about world z.
Eigen::Matrix3d restingRotation(int up_axis, double yaw_rad);

// Step 1 (instead of sampleObjects): the objects, apart, each upright or lying.
Scene sampleObjectsRandomised(const SceneOptions& options, const DomainRandomisation& dr, Rng& rng);

// The camera's framing: a close-up on one object, an aim off the objects (they
// cross the border), or the group. Returns the target and its radius.
void sampleFraming(const Scene& scene, const DomainRandomisation& dr, Rng& rng, Eigen::Vector3d* target_world,
                   double* radius_m, TrajectoryOptions* path);

// Step 2 (instead of finishScene): lights, packaging, distractors, room and
// table from photos, shadows. viewpoint_world: where the baked highlights are
// seen from (the camera at the start).
void finishSceneRandomised(const SceneOptions& options, const DomainRandomisation& dr, double min_half_extent_m,
                           const Eigen::Vector3d& viewpoint_world, Rng& rng, Scene* scene);

}  // namespace render
}  // namespace centerpose_track
