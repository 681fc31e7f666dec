// Pinhole camera intrinsics with optional OpenCV distortion, and projection of
// points given in the REP-103 camera optical frame (x right, y down, z forward).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "centerpose_track/core/cuboid.h"

namespace centerpose_track {

struct CameraIntrinsics {
  int width = 0;   // image size in pixels
  int height = 0;
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;  // pixels
  // OpenCV order (k1, k2, p1, p2[, k3[, k4, k5, k6]]): plumb_bob (4 or 5) or
  // rational_polynomial (8); more (thin prism, tilt) is not projected. Empty =
  // no distortion.
  std::vector<double> distortion;

  // An ideal pinhole camera (square pixels, no distortion) with the principal
  // point at (cx, cy).
  static CameraIntrinsics pinhole(int width, int height, double focal_px, double cx, double cy);

  // Fails on zero or non-finite focal lengths and empty image sizes.
  bool isValid() const;
  cv::Matx33d K() const;
  cv::Mat distortionCoeffs() const;  // 1xN CV_64F, or empty
  bool hasDistortion() const;

  // Projects a point in the camera optical frame to pixels (with distortion).
  // Returns false for points at or behind the camera (z <= 0).
  bool project(const Eigen::Vector3d& p_camera, Eigen::Vector2d* pixel) const;
};

// Why a distortion model and its coefficients cannot be projected by
// CameraIntrinsics ("" if they can): the core projects OpenCV's
// radial-tangential model, which is plumb_bob (4 or 5 coefficients) and
// rational_polynomial (8); all-zero D is no distortion under any of those names
// or none. rectify_hint ends the message for a model that needs rectifying.
std::string distortionProblem(const std::string& model, const std::vector<double>& D,
                              const std::string& rectify_hint);

// Projects the 9 keypoints of a cuboid with pose T_camera_object.
// Returns false if any keypoint lies at or behind the camera.
bool projectCuboid(const CameraIntrinsics& camera, const Eigen::Isometry3d& T_camera_object,
                   const Eigen::Vector3d& dimensions, Keypoints2d* keypoints_px);

}  // namespace centerpose_track
