// DimensionFilter (SPEC 4.6): inverse-variance fusion of a track's dimensions.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "centerpose_track/core/dimension_filter.h"

using namespace centerpose_track;

// No history container: the state is a fixed handful of numbers (two sums per
// dimension and a count), so an update costs the same at any track age.
static_assert(sizeof(DimensionFilter) <= 7 * sizeof(double) + sizeof(int), "DimensionFilter must hold O(1) state");

TEST(DimensionFilterTest, EqualsClosedFormWeightedMean) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> value(0.3, 2.0), sigma(0.02, 0.5);
  DimensionFilter filter;
  std::vector<Eigen::Vector3d> d, s;
  for (int n = 0; n < 500; ++n) {
    d.emplace_back(value(rng), 1.0, value(rng));
    s.emplace_back(sigma(rng), sigma(rng), sigma(rng));
    filter.update(d.back(), s.back());
  }
  for (int k = 0; k < 3; ++k) {
    double sw = 0.0, swx = 0.0;
    for (size_t n = 0; n < d.size(); ++n) {
      const double w = 1.0 / (s[n][k] * s[n][k]);
      sw += w;
      swx += w * d[n][k];
    }
    EXPECT_NEAR(filter.dimensions()[k], swx / sw, 1e-10);
    EXPECT_NEAR(filter.sigma()[k], 1.0 / std::sqrt(sw), 1e-12);
  }
  EXPECT_EQ(filter.count(), 500);
}

TEST(DimensionFilterTest, EqualSigmasGiveThePlainAverage) {
  DimensionFilter filter;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int n = 0; n < 10; ++n) {
    const Eigen::Vector3d d(0.5 + 0.1 * n, 1.0, 2.0 - 0.05 * n * n);
    sum += d;
    filter.update(d, Eigen::Vector3d::Constant(0.2));
  }
  EXPECT_TRUE(filter.dimensions().isApprox(sum / 10.0, 1e-12));
  EXPECT_NEAR(filter.sigma().x(), 0.2 / std::sqrt(10.0), 1e-12);
}

TEST(DimensionFilterTest, IgnoresNonFiniteComponentsAndStartsUnknown) {
  DimensionFilter filter;
  EXPECT_FALSE(filter.initialised());
  EXPECT_TRUE(filter.dimensions(Eigen::Vector3d(0.7, 1.0, 0.4)).isApprox(Eigen::Vector3d(0.7, 1.0, 0.4)));
  EXPECT_TRUE(std::isinf(filter.sigma().x()));
  filter.update(Eigen::Vector3d(0.5, 1.0, 0.8), Eigen::Vector3d::Constant(0.1));
  filter.update(Eigen::Vector3d(std::nan(""), 1.0, 0.6), Eigen::Vector3d(0.1, 0.1, std::nan("")));
  filter.update(Eigen::Vector3d(0.9, 1.0, 0.6), Eigen::Vector3d(0.1, -1.0, 0.1));
  EXPECT_TRUE(filter.initialised());
  EXPECT_NEAR(filter.dimensions().x(), 0.7, 1e-12);  // NaN value skipped
  EXPECT_NEAR(filter.dimensions().z(), 0.7, 1e-12);  // NaN sigma skipped
  EXPECT_TRUE(filter.dimensions().allFinite());
  EXPECT_NEAR(filter.sigma().y(), 0.1 / std::sqrt(2.0), 1e-12);  // negative sigma skipped
  filter.reset();
  EXPECT_FALSE(filter.initialised());
  EXPECT_EQ(filter.count(), 0);
}

TEST(DimensionFilterTest, SwappingWidthAndDepthSwapsTheWholeHistory) {
  DimensionFilter f;
  f.update(Eigen::Vector3d(0.3, 1.0, 0.8), Eigen::Vector3d(0.1, 0.05, 0.2));
  f.update(Eigen::Vector3d(0.4, 1.0, 0.9), Eigen::Vector3d(0.2, 0.05, 0.1));
  const Eigen::Vector3d d = f.dimensions(), s = f.sigma();
  f.swapWidthAndDepth();
  EXPECT_DOUBLE_EQ(f.dimensions().x(), d.z());
  EXPECT_DOUBLE_EQ(f.dimensions().y(), d.y());
  EXPECT_DOUBLE_EQ(f.dimensions().z(), d.x());
  EXPECT_DOUBLE_EQ(f.sigma().x(), s.z());
  EXPECT_DOUBLE_EQ(f.sigma().z(), s.x());
  // Later measurements fuse with the swapped history.
  f.update(Eigen::Vector3d(0.85, 1.0, 0.35), Eigen::Vector3d(0.1, 0.05, 0.1));
  EXPECT_GT(f.dimensions().x(), 0.8);
  EXPECT_LT(f.dimensions().z(), 0.4);
}
