// A hand-held phone video around the objects (issue 3): a smooth orbit with
// varying speed, distance and height, a wandering aim point, a slight roll and
// hand jitter. A closed-form function of time, so any instant (e.g. the start and
// end of an exposure, for motion blur) can be evaluated.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "centerpose_track/render/rng.h"

namespace centerpose_track {
namespace render {

struct TrajectoryOptions {
  double vertical_fov_rad = 0.8;
  // The objects' bounding sphere covers this fraction of the vertical field of
  // view at the mean distance.
  double min_fill = 0.8, max_fill = 1.3;
  double min_distance_m = 0.35;
  double jitter_scale = 1.0;   // 0: a perfectly steady camera
  bool static_camera = false;  // debug: no motion at all
};

class CameraTrajectory {
 public:
  CameraTrajectory() = default;
  CameraTrajectory(const Eigen::Vector3d& target_world, double target_radius_m, const TrajectoryOptions& options,
                   Rng& rng);

  // REP-103 camera optical frame in the world (x right, y down, z forward).
  Eigen::Isometry3d T_world_camera(double t_s) const;
  // Largest horizontal distance of the camera from the target over any time.
  double maxHorizontalDistance() const;

 private:
  struct Wave {
    double amplitude = 0, frequency_hz = 0, phase = 0;
    double at(double t) const;
  };
  Eigen::Vector3d target_{0, 0, 0};
  double target_radius_ = 0.3;
  double distance_m_ = 1.0, azimuth0_ = 0.0, angular_speed_ = 0.2, elevation0_ = 0.5;
  Wave speed_wave_, distance_wave_, elevation_wave_, roll_wave_;
  Wave aim_wave_[3], jitter_rot_[3][2], jitter_pos_[3];
  double roll0_ = 0.0;
  bool static_ = false;
};

}  // namespace render
}  // namespace centerpose_track
