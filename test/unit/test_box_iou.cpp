// 3D IoU of oriented boxes (SPEC section 7): analytic overlaps, degenerate
// contacts, and agreement of the clipped-face volume with the convex hull of
// Objectron's point set and with Monte Carlo integration.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "centerpose_track/eval/box_iou.h"

using namespace centerpose_track;

namespace {

OrientedBox boxAt(const Eigen::Vector3d& centre, const Eigen::Vector3d& dims,
                  const Eigen::Matrix3d& R = Eigen::Matrix3d::Identity()) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = R;
  pose.translation() = centre;
  return OrientedBox(pose, dims);
}

Eigen::Matrix3d rotation(double angle_rad, const Eigen::Vector3d& axis) {
  return Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
}

Eigen::Matrix3d randomRotation(std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(*rng), n(*rng), n(*rng), n(*rng));
  return q.normalized().toRotationMatrix();
}

double monteCarloIntersection(const OrientedBox& a, const OrientedBox& b, int samples, std::mt19937* rng) {
  // Sample uniformly inside a; the fraction inside b times V_a.
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  int inside = 0;
  for (int i = 0; i < samples; ++i) {
    const Eigen::Vector3d local(u(*rng) * a.dimensions.x(), u(*rng) * a.dimensions.y(), u(*rng) * a.dimensions.z());
    if (b.contains(a.pose * local, 0.0)) ++inside;
  }
  return a.volume() * inside / samples;
}

}  // namespace

TEST(BoxIouTest, IdenticalBoxesHaveIouOne) {
  const OrientedBox a = boxAt({0.3, -1.0, 4.0}, {0.5, 1.2, 0.8}, rotation(0.7, {1, 2, 3}));
  EXPECT_NEAR(iou3d(a, a), 1.0, 1e-9);
  EXPECT_NEAR(intersectionVolume(a, a), a.volume(), 1e-9);
  const OrientedBox axis_aligned = boxAt({0, 0, 0}, {1, 2, 3});
  EXPECT_NEAR(iou3d(axis_aligned, axis_aligned), 1.0, 1e-12);
}

TEST(BoxIouTest, DisjointAndTouchingBoxesHaveIouZero) {
  const OrientedBox a = boxAt({0, 0, 0}, {1, 1, 1});
  EXPECT_DOUBLE_EQ(iou3d(a, boxAt({3, 0, 0}, {1, 1, 1})), 0.0);
  EXPECT_DOUBLE_EQ(iou3d(a, boxAt({2, 2, 2}, {1, 1, 1}, rotation(0.5, {0, 1, 0}))), 0.0);
  // Shared face, shared edge, shared corner: zero volume.
  EXPECT_NEAR(iou3d(a, boxAt({1, 0, 0}, {1, 1, 1})), 0.0, 1e-12);
  EXPECT_NEAR(iou3d(a, boxAt({1, 1, 0}, {1, 1, 1})), 0.0, 1e-12);
  EXPECT_NEAR(iou3d(a, boxAt({1, 1, 1}, {1, 1, 1})), 0.0, 1e-12);
  // A face touching with a smaller, offset neighbour.
  EXPECT_NEAR(iou3d(a, boxAt({0.75, 0.2, -0.1}, {0.5, 0.3, 0.4})), 0.0, 1e-12);
}

TEST(BoxIouTest, AxisAlignedShiftAlongOneAxis) {
  const Eigen::Vector3d dims(2, 3, 4);
  const OrientedBox a = boxAt({0, 0, 0}, dims);
  for (double shift : {0.25, 0.5, 1.3}) {
    const OrientedBox b = boxAt({shift, 0, 0}, dims);
    const double inter = (2.0 - shift) * 3.0 * 4.0;
    EXPECT_NEAR(intersectionVolume(a, b), inter, 1e-9) << shift;
    EXPECT_NEAR(iou3d(a, b), inter / (48.0 - inter), 1e-9) << shift;
  }
}

TEST(BoxIouTest, AxisAlignedShiftAlongTwoAxes) {
  const Eigen::Vector3d dims(2, 3, 4);
  const OrientedBox a = boxAt({1, 2, -1}, dims);
  const OrientedBox b = boxAt({1.5, 1.0, -1}, dims);
  const double inter = 1.5 * 2.0 * 4.0;
  EXPECT_NEAR(iou3d(a, b), inter / (48.0 - inter), 1e-9);
  EXPECT_NEAR(iou3d(b, a), inter / (48.0 - inter), 1e-9);
}

TEST(BoxIouTest, RotatedCubeInsideLargerCube) {
  const OrientedBox big = boxAt({0, 0, 0}, {3, 3, 3});
  // Rotated 45 deg about x the unit cube reaches sqrt(2)/2 < 1.5 in y and z.
  const OrientedBox small = boxAt({0.2, -0.3, 0.1}, {1, 1, 1}, rotation(M_PI / 4, {1, 0, 0}));
  EXPECT_NEAR(iou3d(small, big), 1.0 / 27.0, 1e-9);
  EXPECT_NEAR(iou3d(big, small), 1.0 / 27.0, 1e-9);
}

TEST(BoxIouTest, CubeRotated45DegAboutYGivesOctagonalPrism) {
  const double s = 2.0;
  const OrientedBox a = boxAt({0, 0, 0}, {s, s, s});
  const OrientedBox b = boxAt({0, 0, 0}, {s, s, s}, rotation(M_PI / 4, {0, 1, 0}));
  // A square of side s and its 45-degree rotation meet in a regular octagon of
  // inradius r = s/2: area = 8 r^2 tan(pi/8) = 2 (sqrt(2) - 1) s^2.
  const double r = s / 2.0;
  const double octagon_area = 8.0 * r * r * std::tan(M_PI / 8.0);
  EXPECT_NEAR(octagon_area, 2.0 * (std::sqrt(2.0) - 1.0) * s * s, 1e-12);
  const double inter = octagon_area * s;
  EXPECT_NEAR(intersectionVolume(a, b), inter, 1e-9);
  EXPECT_NEAR(iou3d(a, b), inter / (2.0 * s * s * s - inter), 1e-9);
}

TEST(BoxIouTest, NestedBoxesGiveVolumeRatio) {
  const OrientedBox outer = boxAt({1, 1, 1}, {2, 4, 6}, rotation(0.4, {1, 1, 0}));
  // Inner box in outer's frame, off-centre but inside.
  Eigen::Isometry3d inner_pose = outer.pose * Eigen::Translation3d(0.3, -0.5, 1.0) *
                                 Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ());
  const OrientedBox inner(inner_pose, {0.5, 1.0, 1.5});
  EXPECT_NEAR(iou3d(inner, outer), inner.volume() / outer.volume(), 1e-9);
  // Nested with shared faces: inner fills the +x half of outer exactly.
  const OrientedBox half = boxAt({0.5, 0, 0}, {1, 2, 2});
  const OrientedBox whole = boxAt({0, 0, 0}, {2, 2, 2});
  EXPECT_NEAR(intersectionVolume(half, whole), 4.0, 1e-9);
  EXPECT_NEAR(intersectionVolume(whole, half), 4.0, 1e-9);
  EXPECT_NEAR(iou3d(half, whole), 0.5, 1e-9);
}

TEST(BoxIouTest, DegenerateBoxesGiveZero) {
  const OrientedBox a = boxAt({0, 0, 0}, {1, 1, 1});
  EXPECT_DOUBLE_EQ(iou3d(a, boxAt({0, 0, 0}, {1, 0, 1})), 0.0);
  EXPECT_DOUBLE_EQ(iou3d(a, boxAt({0, 0, 0}, {1, -1, 1})), 0.0);
  EXPECT_DOUBLE_EQ(iou3d(a, boxAt({0, 0, 0}, {NAN, 1, 1})), 0.0);
}

TEST(BoxIouTest, FarFromOriginMatchesNearOrigin) {
  const Eigen::Matrix3d R = rotation(0.3, {0, 1, 0});
  const double near = iou3d(boxAt({0, 0, 0}, {0.2, 0.3, 0.1}), boxAt({0.05, 0.02, 0}, {0.2, 0.3, 0.1}, R));
  const Eigen::Vector3d far(100, -50, 250);
  const double far_iou = iou3d(boxAt(far, {0.2, 0.3, 0.1}), boxAt(far + Eigen::Vector3d(0.05, 0.02, 0), {0.2, 0.3, 0.1}, R));
  EXPECT_GT(near, 0.1);
  EXPECT_NEAR(near, far_iou, 1e-9);
}

TEST(BoxIouTest, ConvexHullOfObjectronPointsAgreesWithClippedVolume) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> dim(0.3, 2.0), offset(-1.0, 1.0);
  int overlapping = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const OrientedBox a = boxAt({offset(rng), offset(rng), offset(rng)}, {dim(rng), dim(rng), dim(rng)},
                                randomRotation(&rng));
    const OrientedBox b = boxAt({offset(rng), offset(rng), offset(rng)}, {dim(rng), dim(rng), dim(rng)},
                                randomRotation(&rng));
    const double clipped = intersectionVolume(a, b);
    const double hull = convexHullVolume(intersectionPoints(a, b), 1e-9);
    EXPECT_NEAR(clipped, hull, 1e-8) << "trial " << trial;
    EXPECT_NEAR(clipped, intersectionVolume(b, a), 1e-9) << "trial " << trial;
    if (clipped > 0.0) ++overlapping;
  }
  EXPECT_GT(overlapping, 20);  // the check covered real overlaps
}

TEST(BoxIouTest, ClippedVolumeAgreesWithMonteCarlo) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> dim(0.5, 1.5), offset(-0.4, 0.4);
  for (int trial = 0; trial < 8; ++trial) {
    const OrientedBox a = boxAt({0, 0, 0}, {dim(rng), dim(rng), dim(rng)}, randomRotation(&rng));
    const OrientedBox b = boxAt({offset(rng), offset(rng), offset(rng)}, {dim(rng), dim(rng), dim(rng)},
                                randomRotation(&rng));
    const int samples = 200000;
    const double mc = monteCarloIntersection(a, b, samples, &rng);
    // Binomial std of the estimate; 5 sigma (plus a floor) keeps it deterministic-safe.
    const double p = mc / a.volume();
    const double sigma = a.volume() * std::sqrt(std::max(p * (1 - p), 1e-4) / samples);
    EXPECT_NEAR(intersectionVolume(a, b), mc, 5 * sigma + 1e-4) << "trial " << trial;
  }
}

TEST(BoxIouTest, ConvexHullVolumeOfKnownSolids) {
  // Unit cube corners plus an edge midpoint (collinear) and a duplicate.
  std::vector<Eigen::Vector3d> cube;
  for (int i = 0; i < 8; ++i) cube.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  cube.emplace_back(0.5, 0, 0);
  cube.emplace_back(1, 1, 1);
  EXPECT_NEAR(convexHullVolume(cube, 1e-9), 1.0, 1e-12);
  // Tetrahedron of volume 1/6, and a flat set.
  EXPECT_NEAR(convexHullVolume({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, 1e-9), 1.0 / 6.0, 1e-12);
  EXPECT_NEAR(convexHullVolume({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}}, 1e-9), 0.0, 1e-12);
}

TEST(BoxIouTest, ClipPolygonKeepsInsidePartOnly) {
  const std::vector<Eigen::Vector3d> square{{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}};
  const auto half = clipPolygonToHalfSpace(square, {1, 0, 0}, 1.0, 1e-12);
  ASSERT_EQ(half.size(), 4u);
  for (const auto& p : half) EXPECT_LE(p.x(), 1.0 + 1e-12);
  EXPECT_TRUE(clipPolygonToHalfSpace(square, {1, 0, 0}, -0.5, 1e-12).empty());
  EXPECT_EQ(clipPolygonToHalfSpace(square, {1, 0, 0}, 5.0, 1e-12).size(), 4u);
}

TEST(BoxIouTest, GridBoxesWithSharedPlanesMatchAnalyticOverlap) {
  // Boxes on an integer grid share many face planes (the hard case for
  // clipping); a common random rotation leaves the overlap unchanged.
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> lo(0, 3), len(1, 3);
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::Vector3d min_a, max_a, min_b, max_b;
    for (int i = 0; i < 3; ++i) {
      min_a[i] = lo(rng), max_a[i] = min_a[i] + len(rng);
      min_b[i] = lo(rng), max_b[i] = min_b[i] + len(rng);
    }
    double inter = 1.0;
    for (int i = 0; i < 3; ++i) inter *= std::max(0.0, std::min(max_a[i], max_b[i]) - std::max(min_a[i], min_b[i]));
    const Eigen::Matrix3d R = trial % 2 ? randomRotation(&rng) : Eigen::Matrix3d::Identity();
    const OrientedBox a = boxAt(R * (0.5 * (min_a + max_a)), max_a - min_a, R);
    const OrientedBox b = boxAt(R * (0.5 * (min_b + max_b)), max_b - min_b, R);
    EXPECT_NEAR(intersectionVolume(a, b), inter, 1e-8) << "trial " << trial;
    EXPECT_NEAR(iou3d(a, b), inter / (a.volume() + b.volume() - inter), 1e-9) << "trial " << trial;
  }
}

TEST(BoxIouTest, TinyPerturbationsChangeIouContinuously) {
  const OrientedBox a = boxAt({0.1, 0.2, 0.3}, {0.4, 0.5, 0.6}, rotation(0.3, {1, 1, 1}));
  for (double delta : {1e-12, 1e-10, 1e-8, 1e-6}) {
    OrientedBox b = a;
    b.pose = a.pose * Eigen::AngleAxisd(delta, Eigen::Vector3d(0.3, -1, 0.2).normalized());
    b.pose.translation() += Eigen::Vector3d(delta, -delta, 0.5 * delta);
    EXPECT_NEAR(iou3d(a, b), 1.0, 1e-4 * std::max(delta / 1e-6, 1e-3)) << delta;
    // Shifted by half the width along x, plus the perturbation: 1/3 overlap.
    OrientedBox c = b;
    c.pose.translation() += a.pose.linear() * Eigen::Vector3d(0.2, 0, 0);
    EXPECT_NEAR(iou3d(a, c), 1.0 / 3.0, 1e-5) << delta;
  }
}
