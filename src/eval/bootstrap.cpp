// Scene bootstrap of AP (bootstrap.h): one set of resampling weights per run
// (how many times each scene is drawn), and each resample's AP computed by
// AveragePrecision with every record counted as often as its scene was drawn.
#include "centerpose_track/eval/bootstrap.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace centerpose_track {

namespace {

// weights[b][s]: times scene s is drawn in resample b (a multinomial draw).
std::vector<std::vector<int>> resampleWeights(int num_scenes, const BootstrapParams& params) {
  std::mt19937_64 engine(params.seed);
  std::uniform_int_distribution<int> pick(0, num_scenes - 1);
  std::vector<std::vector<int>> weights(size_t(params.resamples), std::vector<int>(size_t(num_scenes), 0));
  for (auto& w : weights)
    for (int k = 0; k < num_scenes; ++k) ++w[size_t(pick(engine))];
  return weights;
}

// The AP with scene s counted w[s] times: AveragePrecision's own curve (its
// ranking, ties and VOC rule), so that weights of 1 give the report's AP.
double resampledAp(const std::vector<FrameRecord>& records, const std::vector<int>& ground_truths,
                   const std::vector<int>& w, double iou_threshold) {
  AveragePrecision ap;
  for (size_t s = 0; s < w.size(); ++s) ap.addGroundTruths(w[s] * ground_truths[s]);
  for (const FrameRecord& r : records) {
    if (r.sequence < 0 || size_t(r.sequence) >= w.size()) continue;
    const bool true_positive = r.gt_id >= 0 && r.iou >= iou_threshold;
    for (int k = 0; k < w[size_t(r.sequence)]; ++k) ap.addPrediction(r.score, true_positive);
  }
  return ap.compute();
}

ApInterval percentiles(std::vector<double> values, double level) {
  ApInterval out;
  if (values.empty()) return out;
  std::sort(values.begin(), values.end());
  const double tail = 0.5 * (1.0 - level);
  auto at = [&](double q) { return values[size_t(std::lround(q * double(values.size() - 1)))]; };
  out.low = at(tail);
  out.high = at(1.0 - tail);
  return out;
}

}  // namespace

ApInterval bootstrapApInterval(const std::vector<FrameRecord>& records,
                               const std::vector<int>& ground_truths_per_sequence, double iou_threshold,
                               const BootstrapParams& params) {
  if (params.resamples <= 0 || ground_truths_per_sequence.empty()) return ApInterval();
  std::vector<double> ap;
  for (const auto& w : resampleWeights(int(ground_truths_per_sequence.size()), params))
    ap.push_back(resampledAp(records, ground_truths_per_sequence, w, iou_threshold));
  return percentiles(std::move(ap), params.level);
}

ApInterval bootstrapApDifference(const std::vector<FrameRecord>& a, const std::vector<FrameRecord>& b,
                                 const std::vector<int>& ground_truths_per_sequence, double iou_threshold,
                                 const BootstrapParams& params) {
  if (params.resamples <= 0 || ground_truths_per_sequence.empty()) return ApInterval();
  std::vector<double> difference;
  for (const auto& w : resampleWeights(int(ground_truths_per_sequence.size()), params))
    difference.push_back(resampledAp(a, ground_truths_per_sequence, w, iou_threshold) -
                         resampledAp(b, ground_truths_per_sequence, w, iou_threshold));
  return percentiles(std::move(difference), params.level);
}

}  // namespace centerpose_track
