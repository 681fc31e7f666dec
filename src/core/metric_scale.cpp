// Metric scale of the tracks (metric_scale.h): the support-plane scale of one
// box, and the per-track filter that makes it steady.
#include "centerpose_track/core/metric_scale.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "centerpose_track/core/cuboid.h"

namespace centerpose_track {

PlaneScale supportPlaneScale(const Eigen::Isometry3d& T_camera_object_rel, const Eigen::Vector3d& dimensions_rel,
                             const Eigen::Vector4d& plane_camera, double min_grazing_angle_rad) {
  PlaneScale out;
  const Eigen::Vector3d n = plane_camera.head<3>();
  const double d = plane_camera.w();  // the camera's height above the plane
  if (!(d > 0.0)) {
    out.status = PlaneScaleStatus::kCameraBelowPlane;
    return out;
  }
  // The four corners lowest along n (relative units, camera frame).
  const Keypoints3d corners_object = cuboidKeypoints(dimensions_rel);
  std::array<Eigen::Vector3d, kNumCorners> corners;
  for (int i = 0; i < kNumCorners; ++i) corners[i] = T_camera_object_rel * corners_object[i + 1];
  std::sort(corners.begin(), corners.end(),
            [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return n.dot(a) < n.dot(b); });
  const double min_sin = std::sin(min_grazing_angle_rad);
  std::array<double, 4> scales;
  for (int i = 0; i < 4; ++i) {
    const double height = n.dot(corners[i]);  // < 0: below the camera, towards the plane
    if (!(height < 0.0)) {
      out.status = PlaneScaleStatus::kAboveHorizon;
      return out;
    }
    // The ray's angle below the plane's horizon: sin = -n . c / |c|.
    if (-height / corners[i].norm() < min_sin) {
      out.status = PlaneScaleStatus::kGrazing;
      return out;
    }
    // A corner at s * c lies on the plane when s (n . c) = -d.
    scales[i] = -d / height;
  }
  double mean = 0.0, var = 0.0;
  for (double s : scales) mean += s / 4.0;
  for (double s : scales) var += (s - mean) * (s - mean) / 4.0;
  out.scale = mean;
  out.spread_rel = std::sqrt(var) / mean;
  return out;
}

double groundPlaneScale(const Eigen::Isometry3d& T_camera_object_rel, const Eigen::Vector3d& dimensions_rel,
                        const Eigen::Vector4d& plane_camera) {
  const PlaneScale s = supportPlaneScale(T_camera_object_rel, dimensions_rel, plane_camera, 0.0);
  return s.status == PlaneScaleStatus::kOk ? s.scale : std::numeric_limits<double>::quiet_NaN();
}

Eigen::Vector4d planeInCamera(const Eigen::Isometry3d& T_camera_support, double offset_m) {
  const Eigen::Vector3d n = T_camera_support.linear().col(2);
  const Eigen::Vector3d p = T_camera_support * Eigen::Vector3d(0, 0, offset_m);
  Eigen::Vector4d plane;
  plane << n, -n.dot(p);
  return plane;
}

TrackScale MetricScaler::fallback(const State* state) const {
  TrackScale out;
  if (state) {
    out.scale_m = std::exp(state->log_scale);
    out.scale_std_m = out.scale_m * std::sqrt(state->variance);
    out.source = ScaleSource::kSupportPlane;
  } else if (params_.object_height_m > 0.0) {
    out.scale_m = params_.object_height_m;  // a pose's unit is the height: the scale is the height
    out.source = ScaleSource::kObjectHeight;
  }
  return out;
}

std::vector<TrackScale> MetricScaler::update(const std::vector<Track>& tracks, const Eigen::Vector4d* plane_camera) {
  ++frame_;
  // Tracks unseen for a while lose their state (their ids never come back).
  for (auto it = states_.begin(); it != states_.end();)
    it = frame_ - it->second.last_frame > params_.forget_after_frames ? states_.erase(it) : std::next(it);

  const double q = params_.process_sigma_rel * params_.process_sigma_rel;
  std::vector<TrackScale> out;
  out.reserve(tracks.size());
  for (const Track& track : tracks) {
    auto it = states_.find(track.id);
    State* state = it == states_.end() ? nullptr : &it->second;
    if (state) {
      state->variance += q * double(frame_ - state->last_frame);  // 1. predict: a slow random walk
      state->last_frame = frame_;
    }
    if (!plane_camera || !track.pose.valid) {
      out.push_back(fallback(state));
      continue;
    }
    // 2. This frame's measurement.
    const PlaneScale m = supportPlaneScale(track.pose.T_camera_object, track.dimensions_rel, *plane_camera,
                                           params_.min_grazing_angle_deg * M_PI / 180.0);
    if (m.status != PlaneScaleStatus::kOk) {
      TrackScale f = fallback(state);
      f.plane_status = m.status;
      out.push_back(f);
      continue;
    }
    const double z = std::log(m.scale);
    const double r = std::pow(std::max(m.spread_rel, params_.measurement_sigma_floor_rel), 2);
    if (!state) {
      State fresh;
      fresh.log_scale = z;
      fresh.variance = r;
      fresh.last_frame = frame_;
      state = &states_.emplace(track.id, fresh).first->second;
    } else {
      // 3. Gate, then fuse (Kalman update of a scalar).
      const double innovation = z - state->log_scale;
      const double s = state->variance + r;
      if (innovation * innovation > params_.outlier_gate_sigma * params_.outlier_gate_sigma * s) {
        if (++state->outliers_in_a_row < params_.restart_after_outliers) {
          TrackScale f = fallback(state);
          f.plane_status = m.status;
          out.push_back(f);
          continue;
        }
        state->log_scale = z;  // the object did change (or the filter was wrong): start again here
        state->variance = r;
      } else {
        const double k = state->variance / s;
        state->log_scale += k * innovation;
        state->variance *= 1.0 - k;
      }
      state->outliers_in_a_row = 0;
    }
    TrackScale t = fallback(state);
    t.plane_measured = true;
    out.push_back(t);
  }
  return out;
}

Eigen::Matrix<double, 6, 6> metricCovariance(const Eigen::Matrix<double, 6, 6>& covariance_rel,
                                             const Eigen::Vector3d& translation_rel, double scale_m,
                                             double scale_std_m) {
  Eigen::Matrix<double, 6, 1> s;
  s << scale_m, scale_m, scale_m, 1.0, 1.0, 1.0;
  Eigen::Matrix<double, 6, 6> out = s.asDiagonal() * covariance_rel * s.asDiagonal();
  out.topLeftCorner<3, 3>() += scale_std_m * scale_std_m * translation_rel * translation_rel.transpose();
  return out;
}

}  // namespace centerpose_track
