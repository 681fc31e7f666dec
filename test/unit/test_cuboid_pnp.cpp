// CuboidPnP (SPEC 3, 4.8): pose recovery, EPnP start, z > 0, and the
// first-order covariance against a Monte-Carlo run.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Dense>

#include "centerpose_track/core/cuboid_pnp.h"

using namespace centerpose_track;

namespace {

CameraIntrinsics testCamera(bool distorted = false) {
  CameraIntrinsics cam;
  cam.width = 640;
  cam.height = 480;
  cam.fx = 600;
  cam.fy = 590;
  cam.cx = 318;
  cam.cy = 243;
  if (distorted) cam.distortion = {-0.12, 0.05, 0.001, -0.0015, 0.0};
  return cam;
}

Eigen::Isometry3d testPose() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  // Upright object seen from slightly above: object y up = camera -y, rotated.
  T.linear() = (Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitY()))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.4, 0.2, 4.0);
  return T;
}

const Eigen::Vector3d kDims(0.8, 1.0, 0.6);

CornerArray project(const CameraIntrinsics& cam, const Eigen::Isometry3d& T) {
  Keypoints2d kp;
  EXPECT_TRUE(projectCuboid(cam, T, kDims, &kp));
  CornerArray c;
  for (int i = 0; i < kNumCorners; ++i) c[i] = kp[i + 1];
  return c;
}

CornerArray constantSigma(double s) {
  CornerArray c;
  c.fill(Eigen::Vector2d::Constant(s));
  return c;
}

CornerMask allCorners() {
  CornerMask m;
  m.fill(true);
  return m;
}

// (dt, dtheta) of estimate relative to truth in the covariance's convention.
Eigen::Matrix<double, 6, 1> poseError(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& truth) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = estimate.translation() - truth.translation();
  const Eigen::AngleAxisd aa(estimate.linear() * truth.linear().transpose());
  e.tail<3>() = aa.angle() * aa.axis();
  return e;
}

void expectPoseNear(const CuboidPose& pose, const Eigen::Isometry3d& truth, double tol) {
  ASSERT_TRUE(pose.valid);
  const Eigen::Matrix<double, 6, 1> e = poseError(pose.T_camera_object, truth);
  EXPECT_LT(e.head<3>().norm(), tol) << e.transpose();
  EXPECT_LT(e.tail<3>().norm(), tol) << e.transpose();
}

}  // namespace

TEST(CuboidPnPTest, RecoversKnownPoseFromExactCorners) {
  const CameraIntrinsics cam = testCamera();
  const Eigen::Isometry3d T = testPose();
  const CuboidPose pose = CuboidPnP().solve(project(cam, T), constantSigma(1.0), allCorners(), kDims, cam);
  expectPoseNear(pose, T, 1e-6);
  EXPECT_EQ(pose.num_corners_used, 8);
  EXPECT_LT(pose.reprojection_error_px, 1e-6);
  EXPECT_TRUE(pose.covariance.allFinite());
  EXPECT_GT(pose.covariance.diagonal().minCoeff(), 0.0);
}

TEST(CuboidPnPTest, RecoversPoseThroughLensDistortion) {
  const CameraIntrinsics cam = testCamera(true);
  const Eigen::Isometry3d T = testPose();
  const CuboidPose pose = CuboidPnP().solve(project(cam, T), constantSigma(1.0), allCorners(), kDims, cam);
  expectPoseNear(pose, T, 1e-6);
}

TEST(CuboidPnPTest, ConvergesFromFourCornersWithEpnpStart) {
  const CameraIntrinsics cam = testCamera();
  const Eigen::Isometry3d T = testPose();
  // A tetrahedron of corners (1, 4, 6, 7) and one face (2, 4, 6, 8).
  for (const std::array<int, 4>& subset : {std::array<int, 4>{0, 3, 5, 6}, std::array<int, 4>{1, 3, 5, 7}}) {
    CornerMask use{};
    for (int i : subset) use[i] = true;
    const CuboidPose pose = CuboidPnP().solve(project(cam, T), constantSigma(1.0), use, kDims, cam);
    expectPoseNear(pose, T, 1e-6);
    EXPECT_EQ(pose.num_corners_used, 4);
  }
  CornerMask three{};
  three[0] = three[3] = three[5] = true;
  EXPECT_FALSE(CuboidPnP().solve(project(cam, T), constantSigma(1.0), three, kDims, cam).valid);
}

TEST(CuboidPnPTest, WarmStartConvergesFromThePreviousPose) {
  const CameraIntrinsics cam = testCamera();
  const Eigen::Isometry3d T = testPose();
  CuboidPose guess;
  guess.valid = true;
  guess.T_camera_object = T;
  guess.T_camera_object.translation() += Eigen::Vector3d(0.1, -0.05, 0.3);
  guess.T_camera_object.linear() = Eigen::AngleAxisd(0.1, Eigen::Vector3d(1, 1, 0).normalized()) * T.linear();
  const CuboidPose pose = CuboidPnP().solve(project(cam, T), constantSigma(1.0), allCorners(), kDims, cam, &guess);
  expectPoseNear(pose, T, 1e-6);
  // A useless guess (far off, wrong basin) still ends at the true pose.
  guess.T_camera_object = Eigen::Isometry3d::Identity();
  guess.T_camera_object.translation() = Eigen::Vector3d(-3, 2, 20);
  expectPoseNear(CuboidPnP().solve(project(cam, T), constantSigma(1.0), allCorners(), kDims, cam, &guess), T, 1e-6);
}

TEST(CuboidPnPTest, NeverReturnsAPoseBehindTheCamera) {
  const CameraIntrinsics cam = testCamera();
  // Corners of a cuboid behind the camera, projected by x/z as a pinhole would.
  Eigen::Isometry3d behind = testPose();
  behind.translation().z() = -4.0;
  const Keypoints3d object = cuboidKeypoints(kDims);
  CornerArray corners;
  for (int i = 0; i < kNumCorners; ++i) {
    const Eigen::Vector3d p = behind * object[i + 1];
    corners[i] = Eigen::Vector2d(cam.fx * p.x() / p.z() + cam.cx, cam.fy * p.y() / p.z() + cam.cy);
  }
  CuboidPose guess;
  guess.valid = true;
  guess.T_camera_object = behind;  // also offered as (invalid) guess
  for (const CuboidPose* g : {static_cast<const CuboidPose*>(nullptr), static_cast<const CuboidPose*>(&guess)}) {
    const CuboidPose pose = CuboidPnP().solve(corners, constantSigma(1.0), allCorners(), kDims, cam, g);
    if (pose.valid) {
      EXPECT_GT(pose.T_camera_object.translation().z(), 0.0);
      for (int i = 1; i < kNumKeypoints; ++i) EXPECT_GT((pose.T_camera_object * object[i]).z(), 0.0);
    }
  }
}

// Corners that no box shape explains (all on one line through a point, or
// scrambled) must not give a "pose" sent far away, where any box projects to a
// point: the fit must beat the point, rms under half the corners' spread.
TEST(CuboidPnPTest, RejectsAPoseThatFitsTheCornersNoBetterThanAPoint) {
  const CameraIntrinsics cam = testCamera();
  CornerArray scrambled;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-30.0, 30.0);
  for (int i = 0; i < kNumCorners; ++i) scrambled[i] = Eigen::Vector2d(320 + u(rng), 240 + u(rng));
  const CuboidPose pose = CuboidPnP().solve(scrambled, constantSigma(1.0), allCorners(), kDims, cam);
  if (pose.valid) {
    double spread_sq = 0.0;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& c : scrambled) mean += c / kNumCorners;
    for (const auto& c : scrambled) spread_sq += (c - mean).squaredNorm() / kNumCorners;
    EXPECT_LT(pose.reprojection_error_px, 0.5 * std::sqrt(spread_sq));
    EXPECT_LT(pose.T_camera_object.translation().norm(), 1e3);
  }
  // The exact corners of the test box still pass, and a far-away solution for
  // them is never preferred.
  const CuboidPose exact = CuboidPnP().solve(project(cam, testPose()), constantSigma(1.0), allCorners(), kDims, cam);
  ASSERT_TRUE(exact.valid);
  EXPECT_LT((exact.T_camera_object.translation() - testPose().translation()).norm(), 1e-6);
}

TEST(CuboidPnPTest, RejectsNonFiniteAndTooFewCorners) {
  const CameraIntrinsics cam = testCamera();
  CornerArray corners = project(cam, testPose());
  for (int i = 0; i < 5; ++i) corners[i] = Eigen::Vector2d(std::nan(""), 1.0);
  EXPECT_FALSE(CuboidPnP().solve(corners, constantSigma(1.0), allCorners(), kDims, cam).valid);
  CornerArray all_nan;
  all_nan.fill(Eigen::Vector2d::Constant(std::nan("")));
  EXPECT_FALSE(CuboidPnP().solve(all_nan, constantSigma(1.0), allCorners(), kDims, cam).valid);
}

TEST(CuboidPnPTest, JacobianMatchesNumericalDerivative) {
  for (bool distorted : {false, true}) {
    const CameraIntrinsics cam = testCamera(distorted);
    const Eigen::Isometry3d T = testPose();
    const Eigen::Vector3d p_object = cuboidKeypoints(kDims)[6];
    Eigen::Vector2d px;
    Eigen::Matrix<double, 2, 6> J;
    ASSERT_TRUE(reprojectionJacobian(cam, T, p_object, &px, &J));
    const double h = 1e-6;
    for (int k = 0; k < 6; ++k) {
      auto perturbed = [&](double s) {
        Eigen::Isometry3d Tp = T;
        if (k < 3) Tp.translation()[k] += s;
        else Tp.linear() = Eigen::AngleAxisd(s, Eigen::Vector3d::Unit(k - 3)) * T.linear();
        Eigen::Vector2d out;
        cam.project(Tp * p_object, &out);
        return out;
      };
      const Eigen::Vector2d numeric = (perturbed(h) - perturbed(-h)) / (2 * h);
      EXPECT_NEAR(J(0, k), numeric.x(), 1e-3 * std::max(1.0, numeric.norm())) << "column " << k;
      EXPECT_NEAR(J(1, k), numeric.y(), 1e-3 * std::max(1.0, numeric.norm())) << "column " << k;
    }
  }
}

TEST(CuboidPnPTest, CovarianceMatchesMonteCarloSpread) {
  const CameraIntrinsics cam = testCamera();
  const Eigen::Isometry3d T = testPose();
  const CornerArray exact = project(cam, T);
  // Unequal corner noise, one corner left out.
  CornerArray sigma;
  for (int i = 0; i < kNumCorners; ++i) sigma[i] = Eigen::Vector2d(0.6 + 0.25 * i, 1.8 - 0.15 * i);
  CornerMask use = allCorners();
  use[2] = false;
  const Eigen::Matrix<double, 6, 6> predicted = poseCovariance(cam, T, kDims, sigma, use);

  std::mt19937 rng(5);
  std::normal_distribution<double> n01(0.0, 1.0);
  const int trials = 3000;
  Eigen::Matrix<double, 6, 6> empirical = Eigen::Matrix<double, 6, 6>::Zero();
  int solved = 0;
  for (int trial = 0; trial < trials; ++trial) {
    CornerArray noisy = exact;
    for (int i = 0; i < kNumCorners; ++i)
      noisy[i] += Eigen::Vector2d(sigma[i].x() * n01(rng), sigma[i].y() * n01(rng));
    const CuboidPose pose = CuboidPnP().solve(noisy, sigma, use, kDims, cam);
    if (!pose.valid) continue;
    const Eigen::Matrix<double, 6, 1> e = poseError(pose.T_camera_object, T);
    empirical += e * e.transpose();
    ++solved;
  }
  ASSERT_GT(solved, trials * 0.99);
  empirical /= solved;
  for (int k = 0; k < 6; ++k) {
    const double ratio = std::sqrt(empirical(k, k) / predicted(k, k));
    EXPECT_GT(ratio, 0.8) << "axis " << k;
    EXPECT_LT(ratio, 1.2) << "axis " << k;
  }
  // The correlations (e.g. depth vs. size) come out the same too.
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < r; ++c) {
      const double rho_pred = predicted(r, c) / std::sqrt(predicted(r, r) * predicted(c, c));
      const double rho_emp = empirical(r, c) / std::sqrt(empirical(r, r) * empirical(c, c));
      EXPECT_NEAR(rho_emp, rho_pred, 0.1) << r << "," << c;
    }
}

TEST(CuboidPnPRefineTest, ExactCornersAndLoosePriorRecoverTheTrueShape) {
  const CameraIntrinsics cam = testCamera();
  const CornerArray corners = project(cam, testPose());
  const CuboidPnP pnp;
  // The prior is 30 % too wide and 25 % too shallow.
  Eigen::Vector3d dims(0.8 * 1.3, 1.0, 0.6 * 0.75), sigma(0.5, 0.1, 0.5);
  CuboidPose pose = pnp.solve(corners, constantSigma(1.0), allCorners(), dims, cam);
  ASSERT_TRUE(pose.valid);
  ASSERT_TRUE(pnp.refineDimensions(corners, constantSigma(1.0), allCorners(), cam, &pose, &dims, &sigma));
  EXPECT_NEAR(dims.x(), kDims.x(), 5e-3);
  EXPECT_EQ(dims.y(), 1.0);
  EXPECT_NEAR(dims.z(), kDims.z(), 5e-3);
  expectPoseNear(pose, testPose(), 1e-2);
  EXPECT_LT(pose.reprojection_error_px, 0.05);
  // The posterior std is far below the prior's.
  EXPECT_LT(sigma.x(), 0.05);
  EXPECT_LT(sigma.z(), 0.05);
}

TEST(CuboidPnPRefineTest, TightPriorAgainstNoisyCornersStaysNearThePrior) {
  const CameraIntrinsics cam = testCamera();
  const CornerArray corners = project(cam, testPose());
  const CuboidPnP pnp;
  const Eigen::Vector3d prior(0.8 * 1.3, 1.0, 0.6 * 0.75);
  Eigen::Vector3d dims = prior, sigma(0.001, 0.1, 0.001);
  CuboidPose pose = pnp.solve(corners, constantSigma(30.0), allCorners(), dims, cam);
  ASSERT_TRUE(pose.valid);
  pnp.refineDimensions(corners, constantSigma(30.0), allCorners(), cam, &pose, &dims, &sigma);
  EXPECT_NEAR(dims.x(), prior.x(), 2e-3);
  EXPECT_NEAR(dims.z(), prior.z(), 2e-3);
}

TEST(CuboidPnPRefineTest, RejectsAnInvalidStart) {
  const CameraIntrinsics cam = testCamera();
  const CuboidPnP pnp;
  CuboidPose pose;  // not valid
  Eigen::Vector3d dims = kDims, sigma(0.1, 0.1, 0.1);
  EXPECT_FALSE(pnp.refineDimensions(project(cam, testPose()), constantSigma(1.0), allCorners(), cam, &pose, &dims,
                                    &sigma));
  EXPECT_EQ(dims, kDims);
}
