// Replay scoring for the demo and its rostest: outputs per input frame, stamp
// agreement, id stability per object and pose error against ground truth
// (translation compared at metric scale as in SPEC 7, rotation angle, corners).
// A box's corner labels are a convention (a canonical-label model names them by
// the view): each truth is scored in the labelling nearest the prediction's
// rotation, its dimensions and corners relabelled alike.
#include "centerpose_track/ros/demo_evaluation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>

#include <Eigen/Geometry>

#include "centerpose_track/core/association.h"
#include "centerpose_track/core/cuboid.h"
#include "centerpose_track/eval/metrics.h"
#include "centerpose_track/ros/conversions.h"

namespace centerpose_track {
namespace {

Eigen::Vector2d boxCentre(const TrackedCuboid& c) {
  if (c.box_px[2] > c.box_px[0]) return {0.5 * (c.box_px[0] + c.box_px[2]), 0.5 * (c.box_px[1] + c.box_px[3])};
  return {c.keypoints_px[0], c.keypoints_px[1]};
}

double boxSide(const TrackedCuboid& c) {
  return std::max<double>(c.box_px[2] - c.box_px[0], c.box_px[3] - c.box_px[1]);
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Of the cuboid's 24 labellings (cubeRotations: R_old_new), the one whose
// rotation is nearest R_pred.
Eigen::Matrix3d nearestLabelling(const Eigen::Matrix3d& R_gt, const Eigen::Matrix3d& R_pred) {
  Eigen::Matrix3d best = Eigen::Matrix3d::Identity();
  double best_angle = std::numeric_limits<double>::infinity();
  for (const Eigen::Matrix3d& G : cubeRotations()) {
    const double angle = Eigen::AngleAxisd((R_gt * G).transpose() * R_pred).angle();
    if (angle < best_angle - 1e-12) best_angle = angle, best = G;
  }
  return best;
}

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / v.size();
}

}  // namespace

void DemoEvaluation::addImage(const ros::Time& stamp) { images_.push_back(stamp); }

void DemoEvaluation::addOutput(const TrackedCuboidArray& output) {
  ++outputs_received_;
  outputs_[output.header.stamp] = output;
}

void DemoEvaluation::addGroundTruth(const TrackedCuboidArray& ground_truth) {
  ground_truth_[ground_truth.header.stamp] = ground_truth;
}

DemoSummary DemoEvaluation::summarise() const {
  DemoSummary s;
  s.images = static_cast<int>(images_.size());
  s.outputs = outputs_received_;
  const std::set<ros::Time> image_stamps(images_.begin(), images_.end());
  if (!images_.empty()) {
    s.first_stamp_s = std::min_element(images_.begin(), images_.end())->toSec();
    s.last_stamp_s = std::max_element(images_.begin(), images_.end())->toSec();
  }
  for (const auto& o : outputs_) s.outputs_matching_stamp += image_stamps.count(o.first) > 0;
  for (const ros::Time& t : image_stamps) s.frames_with_output += outputs_.count(t) > 0;

  std::vector<double> t_err, t_rel, r_err, c_err, d_err;
  std::map<int, std::set<int>> ids;
  for (const auto& g : ground_truth_) {
    const auto out = outputs_.find(g.first);
    s.ground_truth_objects += static_cast<int>(g.second.cuboids.size());
    if (out == outputs_.end()) continue;
    // One-to-one matching by 2D box-centre distance within the object's box
    // side (the tracker's Hungarian assignment): two objects that overlap in
    // the image cannot both claim the same track.
    const std::vector<TrackedCuboid>& gts = g.second.cuboids;
    const std::vector<TrackedCuboid>& preds = out->second.cuboids;
    Eigen::MatrixXd cost = Eigen::MatrixXd::Constant(gts.size(), preds.size(), kInvalidAssociationCost);
    for (size_t i = 0; i < gts.size(); ++i) {
      for (size_t j = 0; j < preds.size(); ++j) {
        const double d = (boxCentre(preds[j]) - boxCentre(gts[i])).norm();
        if (d < std::max(boxSide(gts[i]), 1.0)) cost(i, j) = d;
      }
    }
    for (const auto& [gt_index, pred_index] : hungarianAssignment(cost).matches) {
      const TrackedCuboid& gt = gts[gt_index];
      const TrackedCuboid* best = &preds[pred_index];
      ++s.matched;
      ids[gt.track_id].insert(best->track_id);
      Eigen::Isometry3d T_gt = fromPoseMsg(gt.pose.pose);
      Eigen::Isometry3d T_pred = fromPoseMsg(best->pose.pose);
      const Eigen::Matrix3d G = nearestLabelling(T_gt.linear(), T_pred.linear());
      T_gt.linear() = T_gt.linear() * G;
      // The truth's metric dimensions in the labelling G (its height along the prediction's y).
      const Eigen::Vector3d d_gt_old =
          gt.metric_dimensions.y > 0
              ? Eigen::Vector3d(gt.metric_dimensions.x, gt.metric_dimensions.y, gt.metric_dimensions.z)
              : Eigen::Vector3d(gt.dimensions.x, gt.dimensions.y, gt.dimensions.z) * gt.scale_m;
      const Eigen::Vector3d d_gt = G.cwiseAbs().transpose() * d_gt_old;
      // Up-to-scale predictions (height = 1) take the ground-truth height.
      const double gt_height_m = d_gt.y();
      if (!best->is_metric && gt_height_m > 0) T_pred.translation() *= gt_height_m;
      if (best->is_metric) {
        ++s.matched_metric;
        s.matched_support_plane += best->scale_source == TrackedCuboid::SCALE_SUPPORT_PLANE;
        const Eigen::Vector3d d_pred(best->metric_dimensions.x, best->metric_dimensions.y, best->metric_dimensions.z);
        d_err.push_back((d_pred - d_gt).cwiseAbs().cwiseQuotient(d_gt.cwiseMax(1e-9)).maxCoeff());
      }
      const double e = (T_pred.translation() - T_gt.translation()).norm();
      t_err.push_back(e);
      t_rel.push_back(e / std::max(T_gt.translation().norm(), 1e-9));
      r_err.push_back(Eigen::AngleAxisd(T_gt.linear().transpose() * T_pred.linear()).angle() * 180.0 / M_PI);
      double corner_sum = 0.0;
      for (int k = 1; k < 9; ++k) {
        const int j = relabelledKeypoint(G, k);  // the truth's corner k in the labelling G
        corner_sum += std::hypot(best->reprojected_keypoints_px[2 * k] - gt.keypoints_px[2 * j],
                                 best->reprojected_keypoints_px[2 * k + 1] - gt.keypoints_px[2 * j + 1]);
      }
      c_err.push_back(corner_sum / 8.0);
    }
  }
  s.mean_translation_error_m = mean(t_err);
  s.median_translation_error_m = median(t_err);
  s.mean_relative_translation_error = mean(t_rel);
  s.median_relative_translation_error = median(t_rel);
  s.mean_rotation_error_deg = mean(r_err);
  s.median_rotation_error_deg = median(r_err);
  s.mean_corner_error_px = mean(c_err);
  s.median_dimension_error_rel = median(d_err);
  for (const auto& kv : ids) s.ids_per_object[kv.first] = std::vector<int>(kv.second.begin(), kv.second.end());
  return s;
}

std::string DemoSummary::toText() const {
  std::ostringstream o;
  o.precision(4);
  const double duration = last_stamp_s - first_stamp_s;
  o << "frames: " << images << "\n"
    << "outputs: " << outputs << "\n"
    << "frames_with_output: " << frames_with_output << " ("
    << (images ? 100.0 * frames_with_output / images : 0.0) << " %)\n"
    << "outputs_with_image_stamp: " << outputs_matching_stamp << " of " << outputs << "\n"
    << "sequence_duration_s: " << duration << "\n"
    << "output_rate_hz: " << (duration > 0 ? (frames_with_output - 1) / duration : 0.0) << "\n"
    << "ground_truth_objects: " << ground_truth_objects << "\n"
    << "matched: " << matched << " (" << (ground_truth_objects ? 100.0 * matched / ground_truth_objects : 0.0)
    << " %)\n"
    << "mean_translation_error_m: " << mean_translation_error_m << "\n"
    << "median_translation_error_m: " << median_translation_error_m << "\n"
    << "mean_relative_translation_error: " << mean_relative_translation_error << "\n"
    << "median_relative_translation_error: " << median_relative_translation_error << "\n"
    << "mean_rotation_error_deg: " << mean_rotation_error_deg << "\n"
    << "median_rotation_error_deg: " << median_rotation_error_deg << "\n"
    << "mean_corner_error_px: " << mean_corner_error_px << "\n"
    << "matched_metric: " << matched_metric << " (support plane: " << matched_support_plane << ")\n"
    << "median_dimension_error_rel: " << median_dimension_error_rel << "  (largest of the 3 axes; metric outputs)\n";
  for (const auto& kv : ids_per_object) {
    // The ids themselves, then how many: "2 (1 id)" is one track, id 2.
    o << "track_ids_of_object_" << kv.first << ":";
    for (int id : kv.second) o << " " << id;
    o << " (" << kv.second.size() << (kv.second.size() == 1 ? " id" : " ids") << ")\n";
  }
  return o.str();
}

}  // namespace centerpose_track
