// The Objectron metrics (SPEC section 7, paper sec. IV-B): 2D corner error,
// viewpoint errors, VOC-style AP over IoU / azimuth / elevation thresholds,
// the symmetric search, the consistency score, and the frame-by-frame evaluator.
#include "centerpose_track/eval/metrics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

namespace centerpose_track {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 180.0 / M_PI;

double meanOf(const std::vector<double>& values) {
  if (values.empty()) return kNaN;
  return std::accumulate(values.begin(), values.end(), 0.0) / double(values.size());
}

std::vector<double> linspace(double from, double to, int count) {
  std::vector<double> out;
  for (int i = 0; i < count; ++i) out.push_back(count > 1 ? from + (to - from) * i / (count - 1) : from);
  return out;
}

// IoU of two boxes, with the symmetric search when asked.
SymmetricIou compareBoxes(const OrientedBox& predicted, const OrientedBox& truth, int symmetric_steps) {
  if (symmetric_steps > 0) return bestIouAboutUpAxis(predicted, truth, symmetric_steps);
  SymmetricIou result;
  result.iou = iou3d(predicted, truth);
  result.best_pose = predicted.pose;
  return result;
}

}  // namespace

double meanCornerErrorNormalised(const Keypoints2d& predicted_px, const Keypoints2d& truth_px,
                                 int image_width_px, int image_height_px) {
  const Eigen::Vector2d scale(1.0 / image_width_px, 1.0 / image_height_px);
  double sum = 0.0;
  for (int k = 1; k < kNumKeypoints; ++k) {
    sum += (predicted_px[k] - truth_px[k]).cwiseProduct(scale).norm();
  }
  return sum / kNumCorners;
}

Viewpoint viewpointOf(const Eigen::Isometry3d& T_camera_object) {
  // The camera centre in the object frame is the ray from the box centre to it.
  const Eigen::Vector3d ray = T_camera_object.inverse().translation();
  Viewpoint v;
  v.azimuth_deg = std::atan2(ray.z(), ray.x()) * kRadToDeg;
  v.elevation_deg = std::atan2(ray.y(), std::hypot(ray.x(), ray.z())) * kRadToDeg;
  return v;
}

double wrappedAngleErrorDeg(double a_deg, double b_deg) {
  const double d = std::fmod(std::abs(a_deg - b_deg), 360.0);
  return d > 180.0 ? 360.0 - d : d;
}

OrientedBox metricBox(const Eigen::Isometry3d& T_frame_object_rel, const Eigen::Vector3d& dimensions_rel,
                      double height_m) {
  const double scale = height_m / dimensions_rel.y();
  OrientedBox box;
  box.pose = T_frame_object_rel;
  box.pose.translation() *= scale;
  box.dimensions = dimensions_rel * scale;
  return box;
}

SymmetricIou bestIouAboutUpAxis(const OrientedBox& predicted, const OrientedBox& truth, int num_steps) {
  SymmetricIou best;
  best.iou = -1.0;
  const int steps = std::max(num_steps, 1);
  for (int k = 0; k < steps; ++k) {
    const double angle = 2.0 * M_PI * k / steps;
    OrientedBox rotated = predicted;
    rotated.pose = predicted.pose * Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY());
    const double iou = iou3d(rotated, truth);
    // Ties (a box's half turn) keep the smaller angle: rounding must not flip it.
    if (iou > best.iou + 1e-9) {
      best.iou = iou;
      best.angle_rad = angle;
      best.best_pose = rotated.pose;
    }
  }
  return best;
}

double vocAveragePrecision(const std::vector<double>& recall, const std::vector<double>& precision) {
  // Close the curve: recall from 0 to 1, precision 0 beyond the last point.
  std::vector<double> r{0.0}, p{0.0};
  r.insert(r.end(), recall.begin(), recall.end());
  p.insert(p.end(), precision.begin(), precision.end());
  r.push_back(1.0);
  p.push_back(0.0);
  // 1. Monotone precision: the best precision at any recall at least this high.
  for (int i = int(p.size()) - 2; i >= 0; --i) p[i] = std::max(p[i], p[i + 1]);
  // 2. Sum the rectangles where recall steps.
  double ap = 0.0;
  for (size_t i = 1; i < r.size(); ++i) {
    if (r[i] != r[i - 1]) ap += (r[i] - r[i - 1]) * p[i];
  }
  return ap;
}

double AveragePrecision::compute() const {
  if (num_ground_truths_ <= 0) return 0.0;
  std::vector<std::pair<double, bool>> sorted = predictions_;
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<double> recall, precision;
  int tp = 0, fp = 0;
  for (const auto& [confidence, true_positive] : sorted) {
    (true_positive ? tp : fp) += 1;
    recall.push_back(double(tp) / num_ground_truths_);
    precision.push_back(double(tp) / double(tp + fp));
  }
  return vocAveragePrecision(recall, precision);
}

std::vector<int> matchGreedy(const std::vector<double>& scores, const std::vector<std::vector<double>>& iou,
                             double min_iou) {
  std::vector<int> order(scores.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return scores[a] > scores[b]; });
  std::vector<int> match(scores.size(), -1);
  std::vector<bool> taken;
  for (int p : order) {
    const std::vector<double>& row = iou[p];
    if (taken.size() < row.size()) taken.resize(row.size(), false);
    int best = -1;
    for (size_t g = 0; g < row.size(); ++g) {
      if (!taken[g] && row[g] > min_iou && (best < 0 || row[g] > row[best])) best = int(g);
    }
    if (best >= 0) {
      match[p] = best;
      taken[best] = true;
    }
  }
  return match;
}

double consistencyOfTrack(const std::vector<TimedBox>& boxes, int max_frame_gap, int symmetric_steps) {
  std::vector<double> ious;
  for (size_t i = 0; i < boxes.size(); ++i) {
    for (size_t j = 0; j < boxes.size(); ++j) {
      const int gap = boxes[j].frame - boxes[i].frame;
      if (gap < 1 || gap > max_frame_gap) continue;
      ious.push_back(compareBoxes(boxes[j].box, boxes[i].box, symmetric_steps).iou);
    }
  }
  return meanOf(ious);
}

// ---------------------------------------------------------------------------

double cuboidRotationErrorDeg(const Eigen::Matrix3d& R_camera_pred, const Eigen::Matrix3d& R_camera_truth) {
  // A cuboid maps onto itself under the identity and the half turns about its
  // three axes; the error is the smallest angle over those four labellings.
  double best = 180.0;
  for (int axis = -1; axis < 3; ++axis) {
    Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
    if (axis >= 0) S = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
    const Eigen::AngleAxisd delta(R_camera_truth.transpose() * R_camera_pred * S);
    best = std::min(best, std::abs(delta.angle()) * kRadToDeg);
  }
  return best;
}

void ObjectronEvaluator::beginSequence() {
  if (frame_ > 0) ++sequence_;
  frame_ = 0;
}

namespace {
// The relative box of a prediction times a scale factor.
OrientedBox scaledBox(const EvalPrediction& prediction, double scale) {
  return metricBox(prediction.T_camera_object, prediction.dimensions_rel, scale * prediction.dimensions_rel.y());
}
}  // namespace

const std::vector<Eigen::Matrix3d>& cubeRotations() {
  static const std::vector<Eigen::Matrix3d> rotations = [] {
    std::vector<Eigen::Matrix3d> out;
    const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    for (const auto& perm : perms)
      for (int signs = 0; signs < 8; ++signs) {
        Eigen::Matrix3d R = Eigen::Matrix3d::Zero();
        for (int c = 0; c < 3; ++c) R(perm[c], c) = (signs >> c & 1) ? -1.0 : 1.0;
        if (R.determinant() > 0) out.push_back(R);
      }
    return out;  // {0,1,2} with no sign flip first: the identity
  }();
  return rotations;
}

EvalGroundTruth relabelCuboid(const EvalGroundTruth& truth, const Eigen::Matrix3d& R_old_new) {
  EvalGroundTruth out = truth;
  out.T_camera_object.linear() = truth.T_camera_object.linear() * R_old_new;
  out.dimensions_m = R_old_new.cwiseAbs().transpose() * truth.dimensions_m;
  for (int k = 1; k < kNumKeypoints; ++k) out.keypoints_px[k] = truth.keypoints_px[relabelledKeypoint(R_old_new, k)];
  return out;
}

EvalGroundTruth bestCuboidLabelling(const Keypoints2d& predicted_px, const EvalGroundTruth& truth,
                                    int image_width_px, int image_height_px) {
  EvalGroundTruth best = truth;
  double best_error = std::numeric_limits<double>::infinity();
  for (const Eigen::Matrix3d& R : cubeRotations()) {
    EvalGroundTruth candidate = relabelCuboid(truth, R);
    const double error =
        meanCornerErrorNormalised(predicted_px, candidate.keypoints_px, image_width_px, image_height_px);
    if (error < best_error) {
      best_error = error;
      best = std::move(candidate);
    }
  }
  return best;
}

void ObjectronEvaluator::addFrame(const std::vector<EvalPrediction>& predictions,
                                  const std::vector<EvalGroundTruth>& truths, const CameraIntrinsics& camera,
                                  const Eigen::Isometry3d& T_world_camera) {
  const int steps = params_.symmetric ? params_.symmetric_steps : 0;
  ++num_frames_;
  num_ground_truths_ += int(truths.size());
  if (int(ground_truths_per_sequence_.size()) <= sequence_) ground_truths_per_sequence_.resize(size_t(sequence_) + 1, 0);
  ground_truths_per_sequence_[size_t(sequence_)] += int(truths.size());
  // 0. Each prediction's metric scale factor: the ground plane's, once per
  //    prediction (NaN when not asked, or when the box is above the horizon),
  //    else height_m / dimensions_rel.y() with the height of the truth it meets.
  std::vector<double> plane_scale(predictions.size(), kNaN);
  if (params_.metric_scale == MetricScale::kGroundPlane) {
    // The support plane in this camera's frame: n_c = R_wc^T n_w, d_c = n_w . t_wc + d_w.
    const Eigen::Vector3d n_world = params_.ground_plane_world.head<3>();
    Eigen::Vector4d plane_camera;
    plane_camera << T_world_camera.linear().transpose() * n_world,
        n_world.dot(T_world_camera.translation()) + params_.ground_plane_world.w();
    for (size_t p = 0; p < predictions.size(); ++p)
      plane_scale[p] = groundPlaneScale(predictions[p].T_camera_object, predictions[p].dimensions_rel, plane_camera);
  }
  const auto scale_of = [&](size_t p, double height_m) {
    return std::isfinite(plane_scale[p]) ? plane_scale[p] : height_m / predictions[p].dimensions_rel.y();
  };
  const auto metric = [&](size_t p, double height_m) { return scaledBox(predictions[p], scale_of(p, height_m)); };

  // 1. Every prediction against every ground truth, at that truth's scale (or
  //    the plane's), the truth in the labelling it is scored in: its own, or for
  //    a cube (or any box with any_labelling) the one nearest the prediction,
  //    whose height is then along the prediction's y.
  std::vector<double> scores;
  std::vector<std::vector<double>> iou(predictions.size(), std::vector<double>(truths.size(), 0.0));
  std::vector<std::vector<Eigen::Isometry3d>> best_pose(predictions.size(),
                                                        std::vector<Eigen::Isometry3d>(truths.size()));
  std::vector<std::vector<EvalGroundTruth>> labelled(predictions.size());
  for (size_t p = 0; p < predictions.size(); ++p) {
    const EvalPrediction& pred = predictions[p];
    scores.push_back(pred.score);
    for (size_t g = 0; g < truths.size(); ++g) {
      labelled[p].push_back(truths[g].symmetry == ObjectSymmetry::kCube || params_.any_labelling
                                ? bestCuboidLabelling(pred.keypoints_px, truths[g], camera.width, camera.height)
                                : truths[g]);
      const OrientedBox truth(truths[g].T_camera_object, truths[g].dimensions_m);
      const OrientedBox box = metric(p, labelled[p][g].dimensions_m.y());
      const SymmetricIou result = compareBoxes(box, truth, steps);
      iou[p][g] = result.iou;
      best_pose[p][g] = result.best_pose;
    }
  }
  // 2. Greedy matching by confidence.
  const std::vector<int> match = matchGreedy(scores, iou, params_.min_match_iou);

  // 3. One record per prediction.
  for (size_t p = 0; p < predictions.size(); ++p) {
    const EvalPrediction& pred = predictions[p];
    FrameRecord record;
    record.sequence = sequence_;
    record.frame = frame_;
    record.track_id = pred.track_id;
    record.score = pred.score;
    record.quality = pred.quality;
    record.corner_error_norm = record.azimuth_error_deg = record.elevation_error_deg = kNaN;
    record.rotation_error_deg = record.translation_error_rel = record.dimension_error_rel = kNaN;
    record.translation_jitter_m = record.rotation_jitter_deg = kNaN;
    const int g = match[p];
    if (g >= 0) {
      const EvalGroundTruth& truth = labelled[p][g];
      record.gt_id = truth.id;
      record.iou = iou[p][g];
      record.corner_error_norm = meanCornerErrorNormalised(pred.keypoints_px, truth.keypoints_px, camera.width,
                                                           camera.height);
      // Viewpoint of the (symmetry-aligned) prediction; angles are scale-free.
      const Viewpoint v_pred = viewpointOf(best_pose[p][g]);
      const Viewpoint v_truth = viewpointOf(truth.T_camera_object);
      record.azimuth_error_deg = wrappedAngleErrorDeg(v_pred.azimuth_deg, v_truth.azimuth_deg);
      record.elevation_error_deg = wrappedAngleErrorDeg(v_pred.elevation_deg, v_truth.elevation_deg);
      const OrientedBox box = metric(p, truth.dimensions_m.y());
      record.rotation_error_deg = cuboidRotationErrorDeg(box.pose.linear(), truth.T_camera_object.linear());
      record.translation_error_rel = (box.pose.translation() - truth.T_camera_object.translation()).norm() /
                                     std::max(truth.T_camera_object.translation().norm(), 1e-9);
      record.dimension_error_rel =
          ((box.dimensions - truth.dimensions_m).cwiseAbs().cwiseQuotient(truth.dimensions_m)).maxCoeff();
    }

    // 4. World-frame history for consistency and jitter, at metric scale.
    //    Without a track id the matched truth names the object (keys < 0).
    if (pred.track_id < 0 && g < 0) {
      records_.push_back(record);
      continue;
    }
    const int key = pred.track_id >= 0 ? pred.track_id : -1 - truths[g].id;
    TrackHistory& history = tracks_[{sequence_, key}];
    double height_m = pred.height_m;
    if (!(height_m > 0.0) && g >= 0) height_m = labelled[p][g].dimensions_m.y();
    if (!(height_m > 0.0)) height_m = history.height_m;
    if (height_m > 0.0) history.height_m = height_m;
    const double scale = scale_of(p, height_m);  // 0 without plane or height
    if (scale > 0.0) {
      const OrientedBox box_camera = scaledBox(pred, scale);
      const OrientedBox box_world(T_world_camera * box_camera.pose, box_camera.dimensions);
      if (!history.boxes.empty() && history.boxes.back().frame == frame_ - 1) {
        const Eigen::Isometry3d& previous = history.boxes.back().box.pose;
        record.translation_jitter_m = (box_world.pose.translation() - previous.translation()).norm();
        const Eigen::AngleAxisd delta(previous.linear().transpose() * box_world.pose.linear());
        record.rotation_jitter_deg = std::abs(delta.angle()) * kRadToDeg;
      }
      history.boxes.push_back({frame_, box_world});
    }
    records_.push_back(record);
  }
  ++frame_;
}

Report ObjectronEvaluator::report() const {
  Report report;
  report.num_frames = num_frames_;
  report.num_predictions = int(records_.size());
  report.num_ground_truths = num_ground_truths_;
  report.ground_truths_per_sequence = ground_truths_per_sequence_;

  std::vector<double> ious, corner, azimuth, elevation, t_jitter, r_jitter;
  for (const FrameRecord& r : records_) {
    if (r.gt_id >= 0) {
      ++report.num_matched;
      ious.push_back(r.iou);
      corner.push_back(r.corner_error_norm);
      azimuth.push_back(r.azimuth_error_deg);
      elevation.push_back(r.elevation_error_deg);
    }
    if (!std::isnan(r.translation_jitter_m)) t_jitter.push_back(r.translation_jitter_m);
    if (!std::isnan(r.rotation_jitter_deg)) r_jitter.push_back(r.rotation_jitter_deg);
  }
  report.mean_iou = meanOf(ious);
  report.mean_corner_error_norm = meanOf(corner);
  report.mean_azimuth_error_deg = meanOf(azimuth);
  report.mean_elevation_error_deg = meanOf(elevation);
  report.mean_translation_jitter_m = meanOf(t_jitter);
  report.mean_rotation_jitter_deg = meanOf(r_jitter);

  // AP of one threshold: a matched prediction is a TP if its value passes.
  // Unmatched predictions have NaN angles (never pass) and IoU 0.
  auto ap_at = [&](double threshold, auto passes) {
    AveragePrecision ap;
    ap.addGroundTruths(num_ground_truths_);
    for (const FrameRecord& r : records_) ap.addPrediction(r.score, r.gt_id >= 0 && passes(r, threshold));
    return ap.compute();
  };
  const auto iou_passes = [](const FrameRecord& r, double t) { return r.iou >= t; };
  const auto azimuth_passes = [](const FrameRecord& r, double t) { return r.azimuth_error_deg <= t; };
  const auto elevation_passes = [](const FrameRecord& r, double t) { return r.elevation_error_deg <= t; };
  report.ap_iou = ap_at(params_.iou_threshold, iou_passes);
  report.ap_azimuth = ap_at(params_.azimuth_threshold_deg, azimuth_passes);
  report.ap_elevation = ap_at(params_.elevation_threshold_deg, elevation_passes);
  const int bins = std::max(params_.num_curve_bins, 2);
  report.ap_vs_iou.thresholds = linspace(0.0, 1.0, bins);
  report.ap_vs_azimuth.thresholds = linspace(0.0, params_.max_azimuth_curve_deg, bins);
  report.ap_vs_elevation.thresholds = linspace(0.0, params_.max_elevation_curve_deg, bins);
  for (double t : report.ap_vs_iou.thresholds) report.ap_vs_iou.ap.push_back(ap_at(t, iou_passes));
  for (double t : report.ap_vs_azimuth.thresholds) report.ap_vs_azimuth.ap.push_back(ap_at(t, azimuth_passes));
  for (double t : report.ap_vs_elevation.thresholds)
    report.ap_vs_elevation.ap.push_back(ap_at(t, elevation_passes));

  // Consistency: per track, then the mean over tracks.
  const int steps = params_.symmetric ? params_.symmetric_steps : 0;
  std::vector<double> per_track;
  for (const auto& [key, history] : tracks_) {
    const double c = consistencyOfTrack(history.boxes, params_.consistency_max_frame_gap, steps);
    if (!std::isnan(c)) per_track.push_back(c);
  }
  report.consistency = meanOf(per_track);
  report.num_consistency_tracks = int(per_track.size());
  return report;
}

std::string ObjectronEvaluator::csvHeader() {
  return "sequence,method,frame,track_id,gt_id,score,iou,corner_error_norm,azimuth_error_deg,"
         "elevation_error_deg,rotation_error_deg,translation_error_rel,dimension_error_rel,translation_jitter_m,"
         "rotation_jitter_deg,detection_score,dimension_sigma_rel,corner_sigma_rel,hits,reprojection_error_rel";
}

std::string ObjectronEvaluator::csvRow(const FrameRecord& r, const std::string& sequence_name,
                                       const std::string& method) {
  std::ostringstream out;
  out.precision(9);
  auto value = [&](double v) -> std::ostringstream& {
    out << ',';
    if (std::isnan(v)) out << "nan"; else out << v;
    return out;
  };
  out << sequence_name << ',' << method << ',' << r.frame << ',' << r.track_id << ',' << r.gt_id;
  value(r.score);
  value(r.iou);
  value(r.corner_error_norm);
  value(r.azimuth_error_deg);
  value(r.elevation_error_deg);
  value(r.rotation_error_deg);
  value(r.translation_error_rel);
  value(r.dimension_error_rel);
  value(r.translation_jitter_m);
  value(r.rotation_jitter_deg);
  value(r.quality.detection_score);
  value(r.quality.dimension_sigma_rel);
  value(r.quality.corner_sigma_rel);
  out << ',' << r.quality.hits;
  value(r.quality.reprojection_error_rel);
  return out.str();
}

}  // namespace centerpose_track
