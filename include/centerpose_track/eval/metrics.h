// The Objectron evaluation metrics (SPEC section 7, paper sec. IV-B): 2D corner
// error, viewpoint errors, average precision over 3D IoU / azimuth / elevation
// thresholds, the symmetric-object search, and the consistency score; plus an
// evaluator that accumulates them frame by frame.
#pragma once

#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "centerpose_track/core/camera.h"
#include "centerpose_track/core/cuboid.h"
#include "centerpose_track/core/metric_scale.h"
#include "centerpose_track/eval/box_iou.h"
#include "centerpose_track/io/sequence.h"

namespace centerpose_track {

// ---------------------------------------------------------------------------
// Per-pair metrics
// ---------------------------------------------------------------------------

// Mean over the 8 corners (keypoints 1..8) of the L2 distance between predicted
// and true corners in normalised image coordinates (x / width, y / height).
double meanCornerErrorNormalised(const Keypoints2d& predicted_px, const Keypoints2d& truth_px,
                                 int image_width_px, int image_height_px);

// Direction of the camera seen from the box centre, in the box frame
// (x right, y up, z front): azimuth = atan2(z, x), elevation = atan2(y, hypot(x, z)).
struct Viewpoint {
  double azimuth_deg = 0.0;
  double elevation_deg = 0.0;
};
Viewpoint viewpointOf(const Eigen::Isometry3d& T_camera_object);

// |a - b| wrapped into [0, 180] degrees.
double wrappedAngleErrorDeg(double a_deg, double b_deg);

// A box of relative dimensions (height 1, pose translation in units of the
// height) brought to metric scale with a known height: the translation and the
// dimensions are multiplied by height_m / dimensions_rel.y().
OrientedBox metricBox(const Eigen::Isometry3d& T_frame_object_rel, const Eigen::Vector3d& dimensions_rel,
                      double height_m);

// Objectron's other way to metric scale, for a box standing on a known support
// plane: groundPlaneScale (core/metric_scale.h, shared with the node's
// support_frame). It needs nothing of the true box, and the depth then comes
// from where the box touches the floor rather than from its apparent size.

// Rotation error between two cuboid orientations up to the cuboid's own
// symmetries (identity, half turns about x, y, z): 0 for the same box in space.
double cuboidRotationErrorDeg(const Eigen::Matrix3d& R_camera_pred, const Eigen::Matrix3d& R_camera_truth);

// Symmetric objects: the prediction rotated about its own up axis (object y)
// to angle_rad = 2 pi k / num_steps, k = 0..num_steps-1; the best IoU, its angle
// and the rotated pose.
struct SymmetricIou {
  double iou = 0.0;
  double angle_rad = 0.0;
  Eigen::Isometry3d best_pose = Eigen::Isometry3d::Identity();
};
SymmetricIou bestIouAboutUpAxis(const OrientedBox& predicted, const OrientedBox& truth, int num_steps = 100);

// ---------------------------------------------------------------------------
// Average precision
// ---------------------------------------------------------------------------

// VOC-style integration of a precision/recall curve (recall non-decreasing):
// precision made non-increasing from the right, summed over the recall steps,
// the curve closed with recall 0 and 1.
double vocAveragePrecision(const std::vector<double>& recall, const std::vector<double>& precision);

// Accumulates (confidence, is true positive) per prediction and the number of
// ground truths; compute() sorts by confidence, takes cumulative TP / FP,
// recall = TP / #GT, precision = TP / (TP + FP), and integrates VOC-style.
class AveragePrecision {
 public:
  void addGroundTruths(int count) { num_ground_truths_ += count; }
  void addPrediction(double confidence, bool true_positive) { predictions_.emplace_back(confidence, true_positive); }
  int numGroundTruths() const { return num_ground_truths_; }
  int numPredictions() const { return int(predictions_.size()); }
  // 0 when there is no ground truth.
  double compute() const;

 private:
  std::vector<std::pair<double, bool>> predictions_;
  int num_ground_truths_ = 0;
};

// ---------------------------------------------------------------------------
// Matching and consistency
// ---------------------------------------------------------------------------

// Greedy matching of one frame: predictions in decreasing score, each takes the
// unmatched ground truth of highest IoU if that IoU exceeds min_iou.
// iou[p][g] is the IoU of prediction p and ground truth g. Returns, per
// prediction, the index of its ground truth or -1.
std::vector<int> matchGreedy(const std::vector<double>& scores, const std::vector<std::vector<double>>& iou,
                             double min_iou = 0.0);

// One prediction of one track in a common (world) frame, at metric scale.
struct TimedBox {
  int frame = 0;
  OrientedBox box;
};

// Consistency of one static object: the mean 3D IoU over every pair of its
// boxes whose frames differ by 1..max_frame_gap. NaN when there is no such pair.
// symmetric_steps > 0 uses the best IoU about the up axis.
double consistencyOfTrack(const std::vector<TimedBox>& boxes, int max_frame_gap = 5, int symmetric_steps = 0);

// ---------------------------------------------------------------------------
// The evaluator
// ---------------------------------------------------------------------------

// What a method says of its own quality (NaN / -1 if unknown), for the
// per-frame CSV only: the detection score before any discount, the largest
// std over value of width and depth, the mean corner std over the 2D box
// diagonal, the track's matched frames, and the PnP's RMS reprojection error
// over the box diagonal (the confidence model's inputs, ConfidenceInputs, and
// scripts/fit_confidence.py's).
struct SelfAssessment {
  double detection_score = std::numeric_limits<double>::quiet_NaN();
  double dimension_sigma_rel = std::numeric_limits<double>::quiet_NaN();
  double corner_sigma_rel = std::numeric_limits<double>::quiet_NaN();
  int hits = -1;
  double reprojection_error_rel = std::numeric_limits<double>::quiet_NaN();
};

struct EvalPrediction {
  // Tracker id (>= 0). -1 (frame-by-frame methods): the matched ground truth
  // names the object for the consistency and jitter; unmatched ones have none.
  int track_id = -1;
  double score = 0.0;  // what the AP ranks by (the evaluation runner: Track::confidence)
  Eigen::Isometry3d T_camera_object = Eigen::Isometry3d::Identity();  // relative units (height 1)
  Eigen::Vector3d dimensions_rel{1, 1, 1};
  Keypoints2d keypoints_px{};  // projected keypoints (Objectron order), image pixels
  // Metric height if the method knows it (> 0); otherwise the matched ground
  // truth's height is used for the world-frame scores (consistency, jitter).
  // On the ground plane (MetricScale::kGroundPlane) neither is needed.
  double height_m = 0.0;
  SelfAssessment quality;
};

struct EvalGroundTruth {
  int id = 0;
  Eigen::Isometry3d T_camera_object = Eigen::Isometry3d::Identity();  // metric
  Eigen::Vector3d dimensions_m{1, 1, 1};
  Keypoints2d keypoints_px{};
  // kCube: the corner error, viewpoint and rotation errors are those of the
  // best of the cube's 24 labellings (bestCuboidLabelling); the IoU is label-free.
  ObjectSymmetry symmetry = ObjectSymmetry::kNone;
};

// The 24 rotations that map an axis-aligned cube onto itself (signed
// permutation matrices of determinant +1), the identity first.
const std::vector<Eigen::Matrix3d>& cubeRotations();

// The truth with its object frame turned by R_old_new (one of cubeRotations()):
// the same cuboid in space, its corners labelled from the turned frame and its
// dimensions permuted to the turned axes (a cube's stay as they are).
EvalGroundTruth relabelCuboid(const EvalGroundTruth& truth, const Eigen::Matrix3d& R_old_new);

// Of the 24 labellings of a cuboid, the one whose corners are nearest the
// prediction's (least mean normalised 2D corner error, the quantity the network
// predicts); ties keep the first.
EvalGroundTruth bestCuboidLabelling(const Keypoints2d& predicted_px, const EvalGroundTruth& truth,
                                    int image_width_px, int image_height_px);

// How a prediction of relative scale (height 1) is brought to metric scale
// (SPEC section 7): with the matched truth's height, or with the ground plane
// the objects stand on (Objectron's ground-plane rescaling).
enum class MetricScale { kTruthHeight, kGroundPlane };

struct EvaluatorParams {
  MetricScale metric_scale = MetricScale::kTruthHeight;
  // The support plane in the world frame, n . x + d = 0 as (n, d), n unit
  // and pointing up: the renderer's floor is world z = 0.
  Eigen::Vector4d ground_plane_world{0, 0, 1, 0};
  double iou_threshold = 0.5;
  double azimuth_threshold_deg = 15.0;
  double elevation_threshold_deg = 10.0;
  bool symmetric = false;   // bottle, cup: best IoU about the up axis
  // Every truth scored in its labelling nearest the prediction, as kCube ones
  // are (a box's labels are a convention: a model trained on canonical labels,
  // training/centerpose_track_training/labelling.py, names them by the view).
  bool any_labelling = false;
  int symmetric_steps = 100;
  int consistency_max_frame_gap = 5;
  double min_match_iou = 0.0;  // a match needs IoU above this
  // AP curves: num_curve_bins thresholds from 0 to 1 (IoU), 0 to the max (angles).
  int num_curve_bins = 21;
  double max_azimuth_curve_deg = 30.0;
  double max_elevation_curve_deg = 30.0;
};

// One prediction of one frame: what the per-frame CSV holds (see csvHeader()).
// NaN where a value does not exist (unmatched prediction, first frame of a track).
struct FrameRecord {
  int sequence = 0;  // index of beginSequence() calls, from 0
  int frame = 0;     // frame index within the sequence
  int track_id = -1;
  int gt_id = -1;    // matched ground truth, -1 if none
  double score = 0.0;
  double iou = 0.0;  // 0 if unmatched
  double corner_error_norm = 0.0;
  double azimuth_error_deg = 0.0;
  double elevation_error_deg = 0.0;
  // What limits the IoU of a match (NaN if unmatched), the prediction at the
  // run's metric scale: rotation error up to the cuboid's half-turn symmetries
  // (the same box in space), centre distance over the truth's range, and the
  // largest relative error of the three dimensions.
  double rotation_error_deg = 0.0;
  double translation_error_rel = 0.0;
  double dimension_error_rel = 0.0;
  double translation_jitter_m = 0.0;  // world-frame change since the track's previous frame
  double rotation_jitter_deg = 0.0;
  SelfAssessment quality;  // the EvalPrediction's
};

struct ApCurve {
  std::vector<double> thresholds;
  std::vector<double> ap;
};

// A central interval of an AP (eval/bootstrap.h); NaN: not computed.
struct ApInterval {
  double low = std::numeric_limits<double>::quiet_NaN();
  double high = std::numeric_limits<double>::quiet_NaN();
  bool valid() const { return std::isfinite(low) && std::isfinite(high); }
};

struct Report {
  int num_frames = 0;
  int num_predictions = 0;
  int num_ground_truths = 0;
  int num_matched = 0;
  double ap_iou = 0.0;        // at params.iou_threshold
  double ap_azimuth = 0.0;    // at params.azimuth_threshold_deg
  double ap_elevation = 0.0;  // at params.elevation_threshold_deg
  // Means over matched predictions (NaN if none).
  double mean_iou = 0.0;
  double mean_corner_error_norm = 0.0;
  double mean_azimuth_error_deg = 0.0;
  double mean_elevation_error_deg = 0.0;
  // Mean over tracks of consistencyOfTrack (NaN if no track has a pair).
  double consistency = 0.0;
  int num_consistency_tracks = 0;
  // Means over the records that have them (NaN if none).
  double mean_translation_jitter_m = 0.0;
  double mean_rotation_jitter_deg = 0.0;
  ApCurve ap_vs_iou, ap_vs_azimuth, ap_vs_elevation;
  std::vector<int> ground_truths_per_sequence;  // by FrameRecord::sequence
  ApInterval ap_iou_interval;  // over scenes (bootstrap.h), filled by the evaluation runner when asked
};

class ObjectronEvaluator {
 public:
  explicit ObjectronEvaluator(const EvaluatorParams& params = EvaluatorParams()) : params_(params) {}

  // Starts a new sequence: frame indices restart at 0 and track ids are new
  // objects. Optional before the first sequence.
  void beginSequence();
  // One frame: predictions and ground truths in the camera frame, the camera
  // pose in the world (metric) for the world-frame scores.
  void addFrame(const std::vector<EvalPrediction>& predictions, const std::vector<EvalGroundTruth>& truths,
                const CameraIntrinsics& camera, const Eigen::Isometry3d& T_world_camera);

  Report report() const;
  const std::vector<FrameRecord>& records() const { return records_; }

  // Per-frame CSV: header line and one row per record (NaN written as "nan").
  // Columns: sequence,method,frame,track_id,gt_id,score,iou,corner_error_norm,
  // azimuth_error_deg,elevation_error_deg,rotation_error_deg,translation_error_rel,
  // dimension_error_rel,translation_jitter_m,rotation_jitter_deg,detection_score,
  // dimension_sigma_rel,corner_sigma_rel,hits,reprojection_error_rel
  static std::string csvHeader();
  static std::string csvRow(const FrameRecord& record, const std::string& sequence_name, const std::string& method);

 private:
  struct TrackHistory {
    std::vector<TimedBox> boxes;  // world frame, metric
    double height_m = 0.0;        // last height used
  };

  EvaluatorParams params_;
  int sequence_ = 0;
  int frame_ = 0;
  int num_frames_ = 0;
  int num_ground_truths_ = 0;
  std::vector<int> ground_truths_per_sequence_;
  std::vector<FrameRecord> records_;
  std::map<std::pair<int, int>, TrackHistory> tracks_;  // (sequence, track_id)
};

}  // namespace centerpose_track
