// Scores a replayed sequence: tracker outputs (TrackedCuboidArray) against the
// bag's ground truth (/ground_truth/cuboids, metric, same stamps). Shared by the
// demo report tool and the demo-replay rostest.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <ros/time.h>

#include "centerpose_track/TrackedCuboidArray.h"

namespace centerpose_track {

struct DemoSummary {
  int images = 0;             // input frames seen
  int outputs = 0;            // output arrays received
  int outputs_matching_stamp = 0;  // outputs whose stamp is an input stamp
  int frames_with_output = 0; // input frames answered by an output
  int ground_truth_objects = 0;  // (frame, object) pairs with ground truth
  int matched = 0;            // of those, matched to an output cuboid
  // Over matched pairs. The prediction is scaled to the ground-truth height
  // when it is not metric (SPEC 7: compared at metric scale).
  double mean_translation_error_m = 0.0;
  double median_translation_error_m = 0.0;
  double mean_relative_translation_error = 0.0;  // |t error| / |t ground truth|
  double median_relative_translation_error = 0.0;
  double mean_rotation_error_deg = 0.0;
  double median_rotation_error_deg = 0.0;
  double mean_corner_error_px = 0.0;  // reprojected corners vs ground-truth keypoints
  // Matched outputs that were metric, and of those made metric by the
  // support plane; over the metric ones, the median of the largest of the
  // three relative dimension errors (metric_dimensions against the truth's).
  int matched_metric = 0;
  int matched_support_plane = 0;
  double median_dimension_error_rel = 0.0;
  // Per ground-truth object: the distinct track ids it was matched to.
  std::map<int, std::vector<int>> ids_per_object;
  double first_stamp_s = 0.0, last_stamp_s = 0.0;  // of the input images

  std::string toText() const;  // one "key: value" line each
};

class DemoEvaluation {
 public:
  void addImage(const ros::Time& stamp);
  void addOutput(const TrackedCuboidArray& output);
  void addGroundTruth(const TrackedCuboidArray& ground_truth);
  // Pairs outputs and ground truth by stamp, then objects and output cuboids
  // one to one by 2D box-centre distance, closest pairs first, within the
  // object's box side.
  DemoSummary summarise() const;

 private:
  std::vector<ros::Time> images_;
  std::map<ros::Time, TrackedCuboidArray> outputs_, ground_truth_;
  int outputs_received_ = 0;
};

}  // namespace centerpose_track
