// Pinhole projection with OpenCV's distortion model.
#include "centerpose_track/core/camera.h"

#include <cmath>

#include <opencv2/calib3d.hpp>

namespace centerpose_track {

CameraIntrinsics CameraIntrinsics::pinhole(int width, int height, double focal_px, double cx, double cy) {
  CameraIntrinsics camera;
  camera.width = width;
  camera.height = height;
  camera.fx = camera.fy = focal_px;
  camera.cx = cx;
  camera.cy = cy;
  return camera;
}

bool CameraIntrinsics::isValid() const {
  return width > 0 && height > 0 && std::isfinite(fx) && std::isfinite(fy) && fx > 0.0 &&
         fy > 0.0 && std::isfinite(cx) && std::isfinite(cy);
}

cv::Matx33d CameraIntrinsics::K() const { return cv::Matx33d(fx, 0, cx, 0, fy, cy, 0, 0, 1); }

bool CameraIntrinsics::hasDistortion() const {
  for (double d : distortion)
    if (d != 0.0) return true;
  return false;
}

cv::Mat CameraIntrinsics::distortionCoeffs() const {
  if (!hasDistortion()) return cv::Mat();
  return cv::Mat(distortion, true).reshape(1, 1);
}

bool CameraIntrinsics::project(const Eigen::Vector3d& p_camera, Eigen::Vector2d* pixel) const {
  if (!(p_camera.z() > 1e-9)) return false;
  double x = p_camera.x() / p_camera.z(), y = p_camera.y() / p_camera.z();
  if (hasDistortion()) {
    // OpenCV's radial-tangential model, same coefficients as cv::projectPoints:
    // (k1 k2 p1 p2 [k3 [k4 k5 k6]]), k4..k6 the rational model's denominator.
    auto d = [this](size_t i) { return i < distortion.size() ? distortion[i] : 0.0; };
    const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
    const double radial = (1.0 + d(0) * r2 + d(1) * r4 + d(4) * r6) / (1.0 + d(5) * r2 + d(6) * r4 + d(7) * r6);
    const double xd = x * radial + 2 * d(2) * x * y + d(3) * (r2 + 2 * x * x);
    const double yd = y * radial + d(2) * (r2 + 2 * y * y) + 2 * d(3) * x * y;
    x = xd;
    y = yd;
  }
  *pixel = Eigen::Vector2d(fx * x + cx, fy * y + cy);
  return true;
}

std::string distortionProblem(const std::string& model, const std::vector<double>& D,
                              const std::string& rectify_hint) {
  for (double d : D)
    if (!std::isfinite(d)) return "D has a non-finite coefficient";
  bool all_zero = true;
  for (double d : D) all_zero = all_zero && d == 0.0;
  const size_t n = D.size();
  if (model == "plumb_bob" && (n == 4 || n == 5)) return "";
  if (model == "rational_polynomial" && n == 8) return "";
  if (all_zero && (model.empty() || model == "plumb_bob" || model == "rational_polynomial")) return "";
  if (model == "equidistant") return "distortion_model 'equidistant' (fisheye) is not supported: " + rectify_hint;
  if (model == "plumb_bob" || model == "rational_polynomial")
    return "distortion_model '" + model + "' needs " + (model == "plumb_bob" ? "4 or 5" : "8") +
           " coefficients in D, got " + std::to_string(n);
  return "unsupported distortion_model '" + model + "' (expected plumb_bob or rational_polynomial; or " +
         rectify_hint + ")";
}

bool projectCuboid(const CameraIntrinsics& camera, const Eigen::Isometry3d& T_camera_object,
                   const Eigen::Vector3d& dimensions, Keypoints2d* keypoints_px) {
  const Keypoints3d points_object = cuboidKeypoints(dimensions);
  bool all_in_front = true;
  for (int i = 0; i < kNumKeypoints; ++i)
    all_in_front &= camera.project(T_camera_object * points_object[i], &(*keypoints_px)[i]);
  return all_in_front;
}

}  // namespace centerpose_track
