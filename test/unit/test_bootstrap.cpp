// The scene bootstrap of AP (eval/bootstrap.h): one scene gives the AP itself,
// a perfect detector an interval of width 0, the interval holds the set's AP
// and narrows with more scenes, and the paired difference of two methods is 0
// for the same predictions and below 0 for one with extra false boxes.
#include <gtest/gtest.h>

#include <random>

#include "centerpose_track/eval/bootstrap.h"
#include "centerpose_track/eval/metrics.h"

using namespace centerpose_track;

namespace {

// num_scenes scenes of boxes_per_scene truths; each truth found (score ~ U)
// with probability p_found, a TP when the scene is an easy one (odd index) or
// with probability 0.5 in the others, plus one false box per scene.
std::vector<FrameRecord> syntheticRecords(int num_scenes, int boxes_per_scene, uint32_t seed,
                                          std::vector<int>* truths_per_scene) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<FrameRecord> records;
  truths_per_scene->assign(size_t(num_scenes), boxes_per_scene);
  for (int s = 0; s < num_scenes; ++s) {
    for (int b = 0; b < boxes_per_scene; ++b) {
      if (u(rng) > 0.9) continue;
      FrameRecord r;
      r.sequence = s;
      r.gt_id = b;
      r.score = u(rng);
      r.iou = (s % 2 == 1 || u(rng) < 0.5) ? 0.7 : 0.3;
      records.push_back(r);
    }
    FrameRecord false_box;
    false_box.sequence = s;
    false_box.score = u(rng);
    records.push_back(false_box);
  }
  return records;
}

double apOf(const std::vector<FrameRecord>& records, const std::vector<int>& truths_per_scene) {
  AveragePrecision ap;
  for (int n : truths_per_scene) ap.addGroundTruths(n);
  for (const FrameRecord& r : records) ap.addPrediction(r.score, r.gt_id >= 0 && r.iou >= 0.5);
  return ap.compute();
}

}  // namespace

TEST(BootstrapTest, OffGivesNoInterval) {
  std::vector<int> truths;
  const std::vector<FrameRecord> records = syntheticRecords(10, 4, 1, &truths);
  BootstrapParams off;
  off.resamples = 0;
  EXPECT_FALSE(bootstrapApInterval(records, truths, 0.5, off).valid());
  EXPECT_FALSE(bootstrapApInterval(records, {}, 0.5, BootstrapParams()).valid());
}

TEST(BootstrapTest, OneSceneResamplesToItsOwnAp) {
  // Every resample draws the one scene once: the weighted curve is AveragePrecision's.
  std::vector<int> truths;
  const std::vector<FrameRecord> records = syntheticRecords(1, 40, 2, &truths);
  const ApInterval i = bootstrapApInterval(records, truths, 0.5, BootstrapParams());
  const double ap = apOf(records, truths);
  ASSERT_TRUE(i.valid());
  EXPECT_GT(ap, 0.1);
  EXPECT_NEAR(i.low, ap, 1e-12);
  EXPECT_NEAR(i.high, ap, 1e-12);
}

TEST(BootstrapTest, APerfectDetectorHasNoSpread) {
  std::vector<FrameRecord> records;
  std::vector<int> truths(6, 3);
  for (int s = 0; s < 6; ++s)
    for (int b = 0; b < 3; ++b) {
      FrameRecord r;
      r.sequence = s;
      r.gt_id = b;
      r.score = 0.1 * (s + 1) + 0.01 * b;
      r.iou = 0.9;
      records.push_back(r);
    }
  const ApInterval i = bootstrapApInterval(records, truths, 0.5, BootstrapParams());
  EXPECT_NEAR(i.low, 1.0, 1e-12);
  EXPECT_NEAR(i.high, 1.0, 1e-12);
}

TEST(BootstrapTest, IntervalHoldsTheApAndNarrowsWithMoreScenes) {
  std::vector<int> truths_few, truths_many;
  const std::vector<FrameRecord> few = syntheticRecords(12, 6, 3, &truths_few);
  const std::vector<FrameRecord> many = syntheticRecords(192, 6, 4, &truths_many);
  const ApInterval i_few = bootstrapApInterval(few, truths_few, 0.5, BootstrapParams());
  const ApInterval i_many = bootstrapApInterval(many, truths_many, 0.5, BootstrapParams());
  EXPECT_LE(i_few.low, apOf(few, truths_few));
  EXPECT_GE(i_few.high, apOf(few, truths_few));
  EXPECT_LE(i_many.low, apOf(many, truths_many));
  EXPECT_GE(i_many.high, apOf(many, truths_many));
  // 16 times the scenes: about a quarter of the width.
  EXPECT_GT(i_few.high - i_few.low, 0.05);
  EXPECT_LT(i_many.high - i_many.low, 0.5 * (i_few.high - i_few.low));
  // The same seed, the same resamples.
  const ApInterval again = bootstrapApInterval(few, truths_few, 0.5, BootstrapParams());
  EXPECT_EQ(again.low, i_few.low);
  EXPECT_EQ(again.high, i_few.high);
}

TEST(BootstrapTest, PairedDifferenceSeesExtraFalseBoxes) {
  std::vector<int> truths;
  const std::vector<FrameRecord> a = syntheticRecords(24, 6, 5, &truths);
  const ApInterval same = bootstrapApDifference(a, a, truths, 0.5, BootstrapParams());
  EXPECT_EQ(same.low, 0.0);
  EXPECT_EQ(same.high, 0.0);
  // b: a with two confident false boxes in every scene.
  std::vector<FrameRecord> b = a;
  for (int s = 0; s < 24; ++s)
    for (int k = 0; k < 2; ++k) {
      FrameRecord r;
      r.sequence = s;
      r.score = 2.0 + k;
      b.push_back(r);
    }
  const ApInterval d = bootstrapApDifference(b, a, truths, 0.5, BootstrapParams());
  ASSERT_TRUE(d.valid());
  EXPECT_LT(d.high, 0.0);
  EXPECT_LE(d.low, apOf(b, truths) - apOf(a, truths));
  EXPECT_GE(d.high, apOf(b, truths) - apOf(a, truths));
}
