// Scene bootstrap of AP (bootstrap.h): one set of resampling weights per run
// (how many times each scene is drawn), the records sorted by score once, and
// each resample's precision-recall curve walked with those weights.
#include "centerpose_track/eval/bootstrap.h"

#include <algorithm>
#include <cmath>
#include <numeric>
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

// The records of one method in the order AveragePrecision ranks them.
struct Ranked {
  std::vector<int> sequence;
  std::vector<bool> true_positive;
};

Ranked rank(const std::vector<FrameRecord>& records, double iou_threshold) {
  std::vector<size_t> order(records.size());
  std::iota(order.begin(), order.end(), size_t(0));
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return records[a].score > records[b].score; });
  Ranked r;
  for (size_t i : order) {
    r.sequence.push_back(records[i].sequence);
    r.true_positive.push_back(records[i].gt_id >= 0 && records[i].iou >= iou_threshold);
  }
  return r;
}

// AP of the ranked records with scene s counted w[s] times (VOC AP, as AveragePrecision).
double weightedAp(const Ranked& ranked, const std::vector<int>& ground_truths, const std::vector<int>& w) {
  double num_truths = 0.0;
  for (size_t s = 0; s < w.size(); ++s) num_truths += double(w[s]) * ground_truths[s];
  if (num_truths <= 0.0) return 0.0;
  std::vector<double> recall, precision;
  double tp = 0.0, fp = 0.0;
  for (size_t i = 0; i < ranked.sequence.size(); ++i) {
    const int s = ranked.sequence[i];
    if (s < 0 || size_t(s) >= w.size() || w[size_t(s)] == 0) continue;
    (ranked.true_positive[i] ? tp : fp) += w[size_t(s)];
    recall.push_back(tp / num_truths);
    precision.push_back(tp / (tp + fp));
  }
  return vocAveragePrecision(recall, precision);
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
  const Ranked ranked = rank(records, iou_threshold);
  std::vector<double> ap;
  for (const auto& w : resampleWeights(int(ground_truths_per_sequence.size()), params))
    ap.push_back(weightedAp(ranked, ground_truths_per_sequence, w));
  return percentiles(std::move(ap), params.level);
}

ApInterval bootstrapApDifference(const std::vector<FrameRecord>& a, const std::vector<FrameRecord>& b,
                                 const std::vector<int>& ground_truths_per_sequence, double iou_threshold,
                                 const BootstrapParams& params) {
  if (params.resamples <= 0 || ground_truths_per_sequence.empty()) return ApInterval();
  const Ranked ranked_a = rank(a, iou_threshold), ranked_b = rank(b, iou_threshold);
  std::vector<double> difference;
  for (const auto& w : resampleWeights(int(ground_truths_per_sequence.size()), params))
    difference.push_back(weightedAp(ranked_a, ground_truths_per_sequence, w) -
                         weightedAp(ranked_b, ground_truths_per_sequence, w));
  return percentiles(std::move(difference), params.level);
}

}  // namespace centerpose_track
