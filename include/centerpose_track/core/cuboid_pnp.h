// PnP on the projected cuboid corners (SPEC 3, SPEC 4.8, paper III-D): the
// 6-DoF pose of a cuboid of relative dimensions (height = 1) in the REP-103
// camera optical frame, its RMS reprojection error and a 6x6 covariance.
#pragma once

#include <array>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "centerpose_track/core/camera.h"
#include "centerpose_track/core/cuboid.h"
#include "centerpose_track/core/params.h"
#include "centerpose_track/core/track.h"

namespace centerpose_track {

using CornerArray = std::array<Eigen::Vector2d, kNumCorners>;
using CornerMask = std::array<bool, kNumCorners>;

// Pixel of p_object under T_camera_object and its Jacobian with respect to the
// perturbation (dt, dtheta): p_camera' = exp([dtheta]x) R p_object + t + dt, i.e.
// a translation and a small rotation about axes parallel to the camera axes
// through the object origin (the order of CuboidPose::covariance). The pinhole
// part is analytic; with distortion the pixel-over-point part is taken by
// central differences of CameraIntrinsics::project. False if z <= 0.
bool reprojectionJacobian(const CameraIntrinsics& camera, const Eigen::Isometry3d& T_camera_object,
                          const Eigen::Vector3d& p_object, Eigen::Vector2d* pixel,
                          Eigen::Matrix<double, 2, 6>* jacobian);

// Covariance of (x, y, z, rot_x, rot_y, rot_z) of the pose that minimises the
// unweighted reprojection error of the used corners (cv::solvePnP's cost), given
// independent corner noise of std sigma_px per axis: the sandwich
// (J^T J)^-1 J^T R J (J^T J)^-1, which is (J^T W J)^-1 with W = R^-1 when all
// sigmas are equal. A degenerate configuration gives kUnknownPoseVariance * I.
Eigen::Matrix<double, 6, 6> poseCovariance(const CameraIntrinsics& camera,
                                           const Eigen::Isometry3d& T_camera_object,
                                           const Eigen::Vector3d& dimensions_rel,
                                           const CornerArray& sigma_px, const CornerMask& use);

constexpr double kUnknownPoseVariance = 1e6;

class CuboidPnP {
 public:
  CuboidPnP() = default;
  // params with its pixel constants in the corners' pixels (inImagePx).
  explicit CuboidPnP(const CoreParams& params)
      : min_corners_(params.pnp_min_corners),
        epnp_below_(params.pnp_epnp_below),
        retry_rms_px_(params.pnp_retry_rms_px) {}
  CuboidPnP(int min_corners, int epnp_below) : min_corners_(min_corners), epnp_below_(epnp_below) {}

  // Pose from the corners with use[i] (and finite values and sigma):
  //   1. fewer than min_corners -> invalid;
  //   2. with a valid initial_guess (tracking: the previous pose), iterative LM
  //      from it; otherwise iterative LM (OpenCV's own start) with >= epnp_below
  //      corners, or EPnP followed by LM refinement below that;
  //   3. a result with a used corner or the centre at z <= 0, or one that ends
  //      far off (RMS > max(2 px, 3 RMS sigma)), is retried: cold after a warm
  //      start, EPnP after iterative, finally SQPnP; the lowest RMS is kept;
  //   4. RMS reprojection error and covariance (poseCovariance) of the result.
  // The centre keypoint is not used: the decoder's centre is the 2D box centre,
  // not the projection of the 3D centroid (SPEC 3).
  CuboidPose solve(const CornerArray& corner_px, const CornerArray& sigma_px, const CornerMask& use,
                   const Eigen::Vector3d& dimensions_rel, const CameraIntrinsics& camera,
                   const CuboidPose* initial_guess = nullptr) const;

  // The cuboid's shape from its corners (not in the paper, where PnP takes the
  // dimensions as given): eight projected corners fix a cuboid's relative
  // dimensions as well as its pose, so width and depth (height stays 1) are
  // estimated jointly with the pose, by Levenberg-Marquardt on
  //   sum |reprojection / sigma_px|^2 + sum ((log d - log d_prior) / (sigma_d / d_prior))^2,
  // the prior being the network's (or the dimension filter's) estimate.
  // Starts from a valid `pose` solved with `dimensions_rel` (solve() above) and
  // replaces it, `dimensions_rel` and `dimensions_sigma` (the posterior std)
  // when the cost drops; false (nothing changed) otherwise.
  bool refineDimensions(const CornerArray& corner_px, const CornerArray& sigma_px, const CornerMask& use,
                        const CameraIntrinsics& camera, CuboidPose* pose, Eigen::Vector3d* dimensions_rel,
                        Eigen::Vector3d* dimensions_sigma) const;

 private:
  int min_corners_ = 4;
  int epnp_below_ = 6;
  double retry_rms_px_ = 2.0;  // pixels of the corners given to solve()
};

}  // namespace centerpose_track
