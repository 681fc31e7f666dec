// Inverse-variance fusion (paper eq. 4, SPEC section 2 step 5) against values
// computed by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "centerpose_track/core/fusion.h"

using namespace centerpose_track;

TEST(FusionTest, MatchesTheClosedFormForTwoEstimates) {
  // x: sigma 1 and 2 -> weights 1 and 1/4: mu = (10 + 12/4) / 1.25 = 10.4, sigma = 1/sqrt(1.25).
  // y: sigma 2 and 1 -> mu = (20/4 + 16) / 1.25 = 16.8.
  const Eigen::Vector2d mu[2] = {{10.0, 20.0}, {12.0, 16.0}};
  const Eigen::Vector2d sigma[2] = {{1.0, 2.0}, {2.0, 1.0}};
  Eigen::Vector2d m, s;
  ASSERT_TRUE(fuseInverseVariance(mu, sigma, 2, &m, &s));
  EXPECT_NEAR(m.x(), 10.4, 1e-12);
  EXPECT_NEAR(m.y(), 16.8, 1e-12);
  EXPECT_NEAR(s.x(), 0.894427190999916, 1e-12);
  EXPECT_NEAR(s.y(), 0.894427190999916, 1e-12);
}

TEST(FusionTest, ThreeEqualEstimatesAverageAndShrinkBySqrtThree) {
  const Eigen::Vector3d mu[3] = {{0, 1, 2}, {3, 4, 5}, {6, 7, 8}};
  const Eigen::Vector3d sigma[3] = {{1, 1, 1}, {1, 1, 1}, {1, 1, 1}};
  Eigen::Vector3d m, s;
  ASSERT_TRUE(fuseInverseVariance(mu, sigma, 3, &m, &s));
  EXPECT_TRUE(m.isApprox(Eigen::Vector3d(3, 4, 5), 1e-12));
  EXPECT_NEAR(s.z(), 1.0 / std::sqrt(3.0), 1e-12);
}

TEST(FusionTest, SkipsUnusableEstimatesAndFailsWithoutAny) {
  const Eigen::Vector2d mu[2] = {{1.0, 2.0}, {NAN, 5.0}};
  const Eigen::Vector2d sigma[2] = {{0.5, 0.0}, {1.0, 2.0}};  // x: second mu NaN; y: first sigma 0
  Eigen::Vector2d m(-1, -1), s(-1, -1);
  ASSERT_TRUE(fuseInverseVariance(mu, sigma, 2, &m, &s));
  EXPECT_DOUBLE_EQ(m.x(), 1.0);
  EXPECT_DOUBLE_EQ(s.x(), 0.5);
  EXPECT_DOUBLE_EQ(m.y(), 5.0);
  EXPECT_DOUBLE_EQ(s.y(), 2.0);
  const Eigen::Vector2d bad_sigma[1] = {{INFINITY, -1.0}};
  m.setConstant(7.0);
  EXPECT_FALSE(fuseInverseVariance(mu, bad_sigma, 1, &m, &s));
  EXPECT_DOUBLE_EQ(m.x(), 7.0);  // untouched
}

TEST(FusionTest, FusesOnlyValidHeatmapCorners) {
  Detection d;
  for (int i = 0; i < kNumCorners; ++i) {
    d.corner_disp_px[i] = Eigen::Vector2d(100.0 + i, 50.0);
    d.corner_disp_sigma_px[i] = Eigen::Vector2d(3.0, 4.0);
    d.corner_hm_px[i] = Eigen::Vector2d(104.0 + i, 47.0);
    d.corner_hm_sigma_px[i] = Eigen::Vector2d(3.0, 2.0);
    d.corner_hm_valid[i] = (i % 2 == 0);
  }
  fuseCorners(&d);
  for (int i = 0; i < kNumCorners; ++i) {
    if (i % 2 == 0) {
      // x: equal sigmas -> midpoint 102 + i, sigma 3/sqrt(2).
      // y: weights 1/16 and 1/4 -> (50/16 + 47/4) / (5/16) = 47.6, sigma 4/sqrt(5).
      EXPECT_NEAR(d.corner_px[i].x(), 102.0 + i, 1e-12);
      EXPECT_NEAR(d.corner_px[i].y(), 47.6, 1e-12);
      EXPECT_NEAR(d.corner_sigma_px[i].x(), 3.0 / std::sqrt(2.0), 1e-12);
      EXPECT_NEAR(d.corner_sigma_px[i].y(), 4.0 / std::sqrt(5.0), 1e-12);
    } else {
      EXPECT_EQ(d.corner_px[i], d.corner_disp_px[i]);
      EXPECT_EQ(d.corner_sigma_px[i], d.corner_disp_sigma_px[i]);
    }
  }
}
