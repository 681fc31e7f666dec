// The tracking step of CenterPoseTrack (SPEC 4, paper III-D/III-E): associate
// detections to tracks, Kalman-filter the corners, fuse the dimensions over the
// track's history, gate corners by confidence and solve PnP for the output pose.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "centerpose_track/core/association.h"
#include "centerpose_track/core/camera.h"
#include "centerpose_track/core/corner_kalman_filter.h"
#include "centerpose_track/core/cuboid_pnp.h"
#include "centerpose_track/core/detection.h"
#include "centerpose_track/core/dimension_filter.h"
#include "centerpose_track/core/letterbox.h"
#include "centerpose_track/core/params.h"
#include "centerpose_track/core/track.h"

namespace centerpose_track {

// A track given from outside (paper Table II: ground-truth, noisy ground-truth
// or first-frame initialisation).
struct TrackInit {
  int class_id = 0;
  // Up to scale: translation in units of the object's height (height = 1).
  Eigen::Isometry3d T_camera_object = Eigen::Isometry3d::Identity();
  Eigen::Vector3d dimensions_rel{1, 1, 1};
  double score = 1.0;
  double corner_sigma_px = 1.0;                  // std of the projected corners
  Eigen::Vector3d dimensions_sigma{0.05, 0.05, 0.05};
};

class Tracker {
 public:
  // params: pixel constants in network-input px (params.h).
  explicit Tracker(const CoreParams& params = CoreParams());

  // One frame (SPEC 4.3-4.8). Ids start at 1, strictly increase and are never
  // reused. Returns every live track; Track::output says which pass the gate
  // (valid pose and mean corner confidence above output_min_mean_confidence,
  // or, up to confirm_hits or while out the frame before, a detection scoring
  // output_min_score or more):
  // a track with good detections is out from its first frame, as TENTATIVE
  // until confirm_hits. `letterbox` (the frame's map into the network input)
  // converts the pixel constants to image px; a frame of another scale than
  // the last one resets the tracks (their corners are in other pixels).
  const std::vector<Track>& step(const std::vector<Detection>& detections, const CameraIntrinsics& camera,
                                 const Letterbox& letterbox);

  // Drops every track; ids go on increasing.
  void reset();
  // Replaces the tracks by the given ones (each with a new id, confirmed).
  void initialise(const std::vector<TrackInit>& inits, const CameraIntrinsics& camera, const Letterbox& letterbox);

  const std::vector<Track>& tracks() const { return tracks_; }
  // As given: pixel constants in network-input px.
  const CoreParams& params() const { return input_px_params_; }

 private:
  // The filters behind one Track (same index as in tracks_).
  struct TrackFilters {
    CornerKalmanFilter corners;
    DimensionFilter dimensions;
    Eigen::Vector2d center_velocity_px{0, 0};  // per frame, moves coasting tracks
    int half_turns_in_a_row = 0;               // matched detections relabelled in a row
    int swap_fits_better_in_a_row = 0;         // frames whose corners fit width and depth swapped
    Eigen::Vector3d last_dimensions_rel{1, 1, 1};  // the last matched detection's, relabelled
  };

  void birth(const Detection& detection, const CameraIntrinsics& camera);
  void updateMatched(Track& track, TrackFilters& filters, const Detection& detection);
  void coast(Track& track, TrackFilters& filters);
  void turnHalfAboutUp(Track& track, TrackFilters& filters);
  // Whether the track's fused width and depth exchanged fit its corners at
  // most kQuarterTurnFitRatio times as far off (that pose in *turned) while
  // the matched detection's width and depth are nearer exchanged too; refresh()
  // swaps the history after kQuarterTurnFrames such frames in a row.
  bool widthAndDepthFitSwapped(const Track& track, const TrackFilters& filters, const CornerMask& use,
                               const CameraIntrinsics& camera, CuboidPose* turned) const;
  static constexpr double kQuarterTurnFitRatio = 0.5;
  static constexpr int kQuarterTurnFrames = 3;
  // Corners, confidences, dimensions, PnP, reprojection and the output gate.
  void refresh(Track& track, TrackFilters& filters, const CameraIntrinsics& camera);
  // Converts the pixel constants for this letterbox's scale (resets on a change).
  void usePixelScale(const Letterbox& letterbox);

  CoreParams input_px_params_;
  double image_px_per_input_px_ = 1.0;
  CoreParams params_;  // input_px_params_ in image px (inImagePx)
  CuboidPnP pnp_;
  std::vector<Track> tracks_;
  std::vector<TrackFilters> filters_;
  std::vector<AssociationTrack> gates_;  // reused every step
  int next_id_ = 1;
};

// Frame-by-frame decoding without tracking ("CenterPose"): PnP on all finite
// fused corners of one detection with its own dimensions, refined jointly with
// the pose when params.pnp_refine_dimensions; the dimensions used (and their
// std) go to the optional outputs. params in network-input px, as the Tracker's.
CuboidPose solveDetection(const Detection& detection, const CameraIntrinsics& camera, const Letterbox& letterbox,
                          const CoreParams& params,
                          Eigen::Vector3d* dimensions_rel = nullptr, Eigen::Vector3d* dimensions_sigma = nullptr);

}  // namespace centerpose_track
