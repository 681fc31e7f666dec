// Scene bootstrap of AP (not in the paper, nor in Objectron's evaluation): how
// far an AP measured on a few dozen scenes would move on other scenes of the
// same kind. The scenes are drawn again with replacement, each resample's AP
// computed from the same predictions, and the percentile interval reported.
// A scene, not a frame, is the unit: a sequence's frames share its boxes, and
// on 48 scenes (96 boxes) a few hard boxes move the AP by hundredths.
#pragma once

#include <cstdint>
#include <vector>

#include "centerpose_track/eval/metrics.h"

namespace centerpose_track {

struct BootstrapParams {
  int resamples = 1000;  // 0: off
  double level = 0.95;   // central interval
  uint64_t seed = 1;     // the same resamples for every row of a run
};

// AP at iou_threshold (a record is a TP when matched with IoU >= threshold, as
// ObjectronEvaluator::report) over records whose sequence indexes
// ground_truths_per_sequence. Invalid when the params are off or no scene.
ApInterval bootstrapApInterval(const std::vector<FrameRecord>& records,
                               const std::vector<int>& ground_truths_per_sequence, double iou_threshold,
                               const BootstrapParams& params);

// AP(a) - AP(b) on the same resampled scenes (two methods on the same
// sequences): a paired interval, narrower than the two intervals suggest.
ApInterval bootstrapApDifference(const std::vector<FrameRecord>& a, const std::vector<FrameRecord>& b,
                                 const std::vector<int>& ground_truths_per_sequence, double iou_threshold,
                                 const BootstrapParams& params);

}  // namespace centerpose_track
