// Metric scale for the up-to-scale tracks (a monocular pose is known in units
// of the object's height, SPEC 3): from the category's known height, or from
// the support plane the objects stand on (Objectron's ground-plane rescaling;
// the evaluation's `--metric-scale plane` uses the same function), filtered
// per track so that a static object's size does not jump.
#pragma once

#include <limits>
#include <map>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "centerpose_track/core/track.h"

namespace centerpose_track {

// Where a track's metric scale comes from (TrackedCuboid.scale_source).
enum class ScaleSource { kNone = 0, kObjectHeight = 1, kSupportPlane = 2 };

// Why a frame gives no plane scale for a box.
enum class PlaneScaleStatus {
  kOk,
  kAboveHorizon,      // a bottom corner's ray never meets the plane
  kGrazing,           // a bottom corner's ray meets it at less than the minimum angle (plane edge-on)
  kCameraBelowPlane,  // the camera is not above the plane: a box would be below it
};

struct PlaneScale {
  double scale = std::numeric_limits<double>::quiet_NaN();  // metres per unit of height
  double spread_rel = 0.0;  // std of the four corners' scales over their mean
  PlaneScaleStatus status = PlaneScaleStatus::kOk;
};

// The scale that puts the box's four corners lowest along the plane normal on
// the plane n . x + d = 0 (camera frame, n unit, pointing up, away from the
// side the objects stand on): each corner c (relative units) meets it at
// s = -d / (n . c); the mean of the four. min_grazing_angle_rad: a ray closer
// to the plane than this is refused (a small angle error is a large depth
// error there).
PlaneScale supportPlaneScale(const Eigen::Isometry3d& T_camera_object_rel, const Eigen::Vector3d& dimensions_rel,
                             const Eigen::Vector4d& plane_camera, double min_grazing_angle_rad = 0.0);

// The same with no angle limit: NaN unless kOk (the evaluation's form).
double groundPlaneScale(const Eigen::Isometry3d& T_camera_object_rel, const Eigen::Vector3d& dimensions_rel,
                        const Eigen::Vector4d& plane_camera);

// The support plane z = offset_m of a frame S (normal +z), seen from the camera:
// (n, d) with n = R_camera_S e_z and n . p + d = 0 for its points p.
Eigen::Vector4d planeInCamera(const Eigen::Isometry3d& T_camera_support, double offset_m);

struct MetricScaleParams {
  double object_height_m = 0.0;           // > 0: the fallback scale (the category's height)
  double min_grazing_angle_deg = 3.0;     // plane rays closer than this are refused
  double measurement_sigma_floor_rel = 0.03;  // least relative std of one frame's plane scale
  double process_sigma_rel = 0.002;       // relative drift allowed per frame (a static object: small)
  double outlier_gate_sigma = 3.0;        // a frame's scale further than this many std is not fused
  int restart_after_outliers = 5;         // ... unless this many in a row: the filter restarts there
  int forget_after_frames = 60;           // a track unseen this long loses its scale
};

// One track's scale in one frame.
struct TrackScale {
  double scale_m = 0.0;      // metres per unit of height; 0 = up to scale
  double scale_std_m = 0.0;  // its std (0 for a known height)
  ScaleSource source = ScaleSource::kNone;
  // This frame's plane measurement: kOk and fused, or why there was none
  // (meaningless when no plane was given).
  PlaneScaleStatus plane_status = PlaneScaleStatus::kOk;
  bool plane_measured = false;  // the frame's plane scale was fused
};

// Per-track scalar filter on log(scale): the frame's plane scale is the
// measurement (std: its four corners' spread, floored), a random walk of
// process_sigma_rel per frame the model. Order per frame:
//   1. no plane (none configured, or the tf lookup failed): keep the track's
//      filtered scale; a track without one takes object_height_m, or none;
//   2. plane: measure each track (supportPlaneScale); a failed measurement
//      falls back as in 1;
//   3. gate the measurement against the filter (a wrong frame's bottom
//      corners must not move a static object's size), then fuse it.
class MetricScaler {
 public:
  explicit MetricScaler(const MetricScaleParams& params = MetricScaleParams()) : params_(params) {}
  // plane_camera: the support plane in this frame's camera frame, or nullptr.
  std::vector<TrackScale> update(const std::vector<Track>& tracks, const Eigen::Vector4d* plane_camera);
  void reset() { states_.clear(), frame_ = 0; }
  const MetricScaleParams& params() const { return params_; }

 private:
  struct State {
    double log_scale = 0.0;
    double variance = 0.0;  // of log_scale
    int outliers_in_a_row = 0;
    long long last_frame = 0;
  };
  TrackScale fallback(const State* state) const;

  MetricScaleParams params_;
  std::map<int, State> states_;  // by track id
  long long frame_ = 0;
};

// The translation covariance of a pose made metric with scale s of std sigma:
// s^2 C_tt (the PnP's, in height units) + sigma^2 t t^T (the scale's own
// uncertainty moves the box along its viewing ray). Rotation blocks unchanged.
Eigen::Matrix<double, 6, 6> metricCovariance(const Eigen::Matrix<double, 6, 6>& covariance_rel,
                                             const Eigen::Vector3d& translation_rel, double scale_m,
                                             double scale_std_m);

}  // namespace centerpose_track
