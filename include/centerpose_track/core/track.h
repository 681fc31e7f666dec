// What the tracker reports per object and frame: the public state of a track.
// The filters behind it live inside the Tracker.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "centerpose_track/core/cuboid.h"

namespace centerpose_track {

// A 6-DoF pose of a cuboid of relative dimensions (height = 1), so the
// translation is in units of the object's height.
struct CuboidPose {
  bool valid = false;
  // REP-103 camera optical frame (x right, y down, z forward) <- object frame.
  Eigen::Isometry3d T_camera_object = Eigen::Isometry3d::Identity();
  // Covariance of (x, y, z, rot_x, rot_y, rot_z), ROS PoseWithCovariance order:
  // translation in units of height, rotation in rad about the camera axes.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Identity();
  double reprojection_error_px = 0.0;  // RMS over the corners used
  int num_corners_used = 0;
};

// Relative std of a shape: the largest std / value of width and depth (the
// height is 1 by definition).
inline double shapeSigmaRel(const Eigen::Vector3d& dimensions_rel, const Eigen::Vector3d& dimensions_sigma) {
  return std::max(dimensions_sigma.x() / std::max(std::abs(dimensions_rel.x()), 1e-6),
                  dimensions_sigma.z() / std::max(std::abs(dimensions_rel.z()), 1e-6));
}

// Confidence of a 3D box: the detection score discounted by its shape's
// relative std, score x exp(-weight x shapeSigmaRel); 0 if either is not finite.
inline double boxConfidence(double score, const Eigen::Vector3d& dimensions_rel,
                            const Eigen::Vector3d& dimensions_sigma, double weight) {
  const double rel = shapeSigmaRel(dimensions_rel, dimensions_sigma);
  if (!std::isfinite(score) || !std::isfinite(rel)) return 0.0;
  return score * std::exp(-weight * rel);
}

enum class TrackState { kTentative = 0, kConfirmed = 1, kCoasting = 2 };

struct Track {
  int id = -1;
  int class_id = 0;
  double score = 0.0;       // score of the last matched detection (drawn into the prior)
  double confidence = 0.0;  // boxConfidence of score and the dimensions: ranks the outputs
  TrackState state = TrackState::kTentative;
  int age = 0;                 // frames since birth
  int hits = 0;                // frames with a matched detection
  int consecutive_misses = 0;  // frames since the last matched detection

  Eigen::Vector2d center_px{0, 0};
  Eigen::Vector4d box_px{0, 0, 0, 0};  // x_min, y_min, x_max, y_max

  // Kalman-filtered corners, their std, and the confidence k of SPEC 4.7.
  std::array<Eigen::Vector2d, kNumCorners> corner_px{};
  std::array<Eigen::Vector2d, kNumCorners> corner_sigma_px{};
  std::array<double, kNumCorners> corner_confidence{};

  // Filtered relative dimensions (h = 1) and their std.
  Eigen::Vector3d dimensions_rel{1, 1, 1};
  Eigen::Vector3d dimensions_sigma{1, 1, 1};

  CuboidPose pose;                // PnP on the filtered corners
  Keypoints2d reprojected_px{};   // the 9 keypoints projected from pose
  bool output = false;            // passes the output gate (mean k > threshold)
};

}  // namespace centerpose_track
