// What the tracker reports per object and frame: the public state of a track.
// The filters behind it live inside the Tracker.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "centerpose_track/core/cuboid.h"
#include "centerpose_track/core/params.h"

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

// The 2D box's diagonal, px (at least 1).
inline double boxDiagonalPx(const Eigen::Vector4d& box_px) {
  return std::max(Eigen::Vector2d(box_px[2] - box_px[0], box_px[3] - box_px[1]).norm(), 1.0);
}

// What the confidence model reads of a box (ConfidenceWeights; the per-frame
// CSV's columns detection_score, dimension_sigma_rel, reprojection_error_rel, hits).
struct ConfidenceInputs {
  double score = 0.0;            // detection score
  double shape_sigma_rel = 0.0;  // shapeSigmaRel
  double fit_error_rel = 0.0;    // PnP RMS reprojection error / boxDiagonalPx (NaN without a pose)
  int hits = 1;                  // matched frames (a single detection: 1)
};

inline ConfidenceInputs confidenceInputs(double score, const Eigen::Vector3d& dimensions_rel,
                                         const Eigen::Vector3d& dimensions_sigma, const CuboidPose& pose,
                                         const Eigen::Vector4d& box_px, int hits) {
  ConfidenceInputs in;
  in.score = score;
  in.shape_sigma_rel = shapeSigmaRel(dimensions_rel, dimensions_sigma);
  in.fit_error_rel = pose.valid ? pose.reprojection_error_px / boxDiagonalPx(box_px)
                                : std::numeric_limits<double>::quiet_NaN();
  in.hits = hits;
  return in;
}

// The confidence of a 3D box in (0, 1) (ConfidenceWeights); the std and the
// error are floored at 1e-4 (a log of 0), hits at 1. 0 when an input is not
// finite (a box without a pose has no fit error).
inline double boxConfidence(const ConfidenceInputs& in, const ConfidenceWeights& w) {
  constexpr double kFloor = 1e-4;
  if (!std::isfinite(in.score) || !std::isfinite(in.shape_sigma_rel) || !std::isfinite(in.fit_error_rel)) return 0.0;
  const double s = std::min(std::max(in.score, 1e-6), 1.0 - 1e-6);
  const double z = w.score * std::log(s / (1.0 - s)) + w.shape * std::log(std::max(in.shape_sigma_rel, kFloor)) +
                   w.fit * std::log(std::max(in.fit_error_rel, kFloor)) + w.hits * std::log(std::max(in.hits, 1)) +
                   w.bias;
  return 1.0 / (1.0 + std::exp(-z));
}

enum class TrackState { kTentative = 0, kConfirmed = 1, kCoasting = 2 };

struct Track {
  int id = -1;
  int class_id = 0;
  double score = 0.0;       // score of the last matched detection (drawn into the prior)
  double confidence = 0.0;  // boxConfidence (score, shape std, PnP fit, hits): ranks the outputs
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
