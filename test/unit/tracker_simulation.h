// Simulated detections for the tracker tests: projected ground-truth cuboids
// plus noise, no network (test_tracker.cpp, test_tracker_relabelling.cpp).
#pragma once

#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "centerpose_track/core/tracker.h"

namespace centerpose_track {
namespace tracker_simulation {


inline CameraIntrinsics testCamera() { return CameraIntrinsics::pinhole(640, 480, 500, 320, 240); }
// 0.8 network-input px per image px, the scale the pixel defaults were tuned at.
inline const Letterbox kLetterbox(640, 480, 512);

// Upright object (object y up = camera -y) seen slightly from above, turned by yaw.
inline Eigen::Isometry3d uprightPose(const Eigen::Vector3d& t, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()))
                   .toRotationMatrix();
  T.translation() = t;
  return T;
}

struct SimObject {
  int class_id = 0;
  Eigen::Vector3d dims_rel{1, 1, 1};
  std::function<Eigen::Isometry3d(int)> pose;
  std::function<bool(int)> visible = [](int) { return true; };
};

struct Noise {
  double corner_px = 1.5;
  double tracking_px = 0.5;
  double dims = 0.03;
};

// The corners of `T` and their 2D box, clipped to the image as the decoder's is.
inline void projectBox(const CameraIntrinsics& cam, const Eigen::Isometry3d& T, const Eigen::Vector3d& dims,
                       CornerArray* corners, Eigen::Vector2d* center, Eigen::Vector4d* box) {
  Keypoints2d kp;
  projectCuboid(cam, T, dims, &kp);
  Eigen::Vector2d lo = kp[1], hi = kp[1];
  for (int i = 0; i < kNumCorners; ++i) {
    (*corners)[i] = kp[i + 1];
    lo = lo.cwiseMin(kp[i + 1]);
    hi = hi.cwiseMax(kp[i + 1]);
  }
  const Eigen::Vector2d image_max(cam.width - 1, cam.height - 1);
  lo = lo.cwiseMax(Eigen::Vector2d::Zero()).cwiseMin(image_max);
  hi = hi.cwiseMax(Eigen::Vector2d::Zero()).cwiseMin(image_max);
  *box << lo.x(), lo.y(), hi.x(), hi.y();
  *center = 0.5 * (lo + hi);
}

inline Detection simulateDetection(const CameraIntrinsics& cam, const SimObject& object, int frame, const Noise& noise,
                                   bool with_tracking, std::mt19937& rng) {
  std::normal_distribution<double> n01(0.0, 1.0);
  auto jitter = [&](double s) { return Eigen::Vector2d(s * n01(rng), s * n01(rng)); };
  Detection d;
  d.class_id = object.class_id;
  d.score = 0.9;
  CornerArray truth;
  Eigen::Vector2d center;
  projectBox(cam, object.pose(frame), object.dims_rel, &truth, &center, &d.box_px);
  for (int i = 0; i < kNumCorners; ++i) {
    d.corner_px[i] = truth[i] + jitter(noise.corner_px);
    d.corner_sigma_px[i] = Eigen::Vector2d::Constant(noise.corner_px);
  }
  d.center_px = center + jitter(noise.tracking_px);
  d.dimensions_rel = object.dims_rel + Eigen::Vector3d(noise.dims * n01(rng), 0.0, noise.dims * n01(rng));
  d.dimensions_sigma = Eigen::Vector3d::Constant(noise.dims);
  d.has_uncertainty = true;
  if (with_tracking) {
    CornerArray previous;
    Eigen::Vector2d previous_center;
    Eigen::Vector4d previous_box;
    projectBox(cam, object.pose(frame - 1), object.dims_rel, &previous, &previous_center, &previous_box);
    d.has_tracking = true;
    d.tracking_px = previous_center - center + jitter(noise.tracking_px);
    for (int i = 0; i < kNumCorners; ++i) d.tracking_hp_px[i] = previous[i] - truth[i] + jitter(1.0);
  }
  return d;
}

inline bool trackIsFinite(const Track& t) {
  bool ok = t.center_px.allFinite() && t.box_px.allFinite() && t.dimensions_rel.allFinite() &&
            std::isfinite(t.score);
  for (int i = 0; i < kNumCorners; ++i)
    ok = ok && t.corner_px[i].allFinite() && t.corner_sigma_px[i].allFinite() && std::isfinite(t.corner_confidence[i]);
  if (t.pose.valid)
    ok = ok && t.pose.T_camera_object.matrix().allFinite() && t.pose.covariance.allFinite() &&
         std::isfinite(t.pose.reprojection_error_px);
  for (const auto& p : t.reprojected_px) ok = ok && p.allFinite();
  return ok;
}

// Three objects over 300 frames: A and B cross each other in the image (boxes
// overlapping, A in front), C is static and leaves twice: for 3 frames (at most
// max_age) and for max_age + 6 frames.
inline std::vector<SimObject> crossingScene(int max_age, int* long_gap_start, int* long_gap_end) {
  std::vector<SimObject> objects(3);
  objects[0].dims_rel = Eigen::Vector3d(0.8, 1.0, 0.6);
  objects[0].pose = [](int f) { return uprightPose(Eigen::Vector3d(-2.0 + 4.0 * f / 300.0, 0.05, 5.0), 0.4 + 0.002 * f); };
  objects[1].dims_rel = Eigen::Vector3d(1.2, 1.0, 0.9);
  objects[1].pose = [](int f) { return uprightPose(Eigen::Vector3d(2.6 - 5.2 * f / 300.0, 0.45, 7.0), -0.3); };
  objects[2].dims_rel = Eigen::Vector3d(0.5, 1.0, 0.5);
  objects[2].pose = [](int) { return uprightPose(Eigen::Vector3d(-1.4, -0.9, 6.0), 0.8); };
  *long_gap_start = 100;
  *long_gap_end = 100 + max_age + 6;
  const int a = *long_gap_start, b = *long_gap_end;
  objects[2].visible = [a, b](int f) { return !(f >= a && f < b) && !(f >= 200 && f < 203); };
  return objects;
}


}  // namespace tracker_simulation
}  // namespace centerpose_track
