// CornerKalmanFilter (SPEC 4.5) and the corner confidence k (SPEC 4.7).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/Dense>

#include "centerpose_track/core/corner_kalman_filter.h"

using namespace centerpose_track;
using Corners = CornerKalmanFilter::Corners;

namespace {

// The paper's filter written as one 32-state Kalman filter with dense matrices:
// state (x, y, vx, vy) per corner, constant velocity, every state observed.
struct DenseFilter {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(32);
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(32, 32);
  Eigen::MatrixXd F = Eigen::MatrixXd::Identity(32, 32);
  double q, rv;
  DenseFilter(double q_, double rv_) : q(q_), rv(rv_) {
    for (int i = 0; i < 8; ++i) F(4 * i, 4 * i + 2) = F(4 * i + 1, 4 * i + 3) = 1.0;
  }
  void init(const Corners& z, const Corners& s, const Corners& v) {
    for (int i = 0; i < 8; ++i) {
      x.segment<4>(4 * i) << z[i].x(), z[i].y(), v[i].x(), v[i].y();
      P(4 * i, 4 * i) = s[i].x() * s[i].x();
      P(4 * i + 1, 4 * i + 1) = s[i].y() * s[i].y();
      P(4 * i + 2, 4 * i + 2) = P(4 * i + 3, 4 * i + 3) = rv;
    }
  }
  void predict() {
    x = F * x;
    P = F * P * F.transpose() + q * Eigen::MatrixXd::Identity(32, 32);
  }
  void update(const Corners& z, const Corners& s, const Corners* v) {
    const int m = v ? 32 : 16;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(m, 32), R = Eigen::MatrixXd::Zero(m, m);
    Eigen::VectorXd y(m);
    int row = 0;
    for (int i = 0; i < 8; ++i)
      for (int a = 0; a < 2; ++a, ++row) {
        H(row, 4 * i + a) = 1.0;
        R(row, row) = s[i][a] * s[i][a];
        y(row) = z[i][a];
      }
    if (v)
      for (int i = 0; i < 8; ++i)
        for (int a = 0; a < 2; ++a, ++row) {
          H(row, 4 * i + 2 + a) = 1.0;
          R(row, row) = rv;
          y(row) = (*v)[i][a];
        }
    const Eigen::MatrixXd S = H * P * H.transpose() + R;
    const Eigen::MatrixXd K = P * H.transpose() * S.inverse();
    x += K * (y - H * x);
    P = (Eigen::MatrixXd::Identity(32, 32) - K * H) * P;
  }
};

Corners constantCorners(double value) {
  Corners c;
  c.fill(Eigen::Vector2d::Constant(value));
  return c;
}

}  // namespace

TEST(CornerConfidenceTest, FollowsSpecCurve) {
  const double a = 9.0, b = 3.0, c = 0.15;
  EXPECT_NEAR(cornerConfidence(b, a, b, c), 1.0 - c, 1e-12);
  EXPECT_NEAR(cornerConfidence(a, a, b, c), 0.0, 1e-12);
  EXPECT_EQ(cornerConfidence(2.0 * a, a, b, c), 0.0);
  EXPECT_EQ(cornerConfidence(std::nan(""), a, b, c), 0.0);
  double previous = 2.0;
  for (double sigma = 0.0; sigma < 10.0; sigma += 0.25) {
    const double k = cornerConfidence(sigma, a, b, c);
    EXPECT_GE(k, 0.0);
    EXPECT_LT(k, 1.0);
    EXPECT_LE(k, previous);
    previous = k;
  }
}

TEST(CornerKalmanFilterTest, MatchesDense32StateFilter) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 2.0);
  std::uniform_real_distribution<double> sig(0.5, 4.0);
  const double q = 0.7, rv = 20.0;
  CornerKalmanFilter kf(q, rv);
  DenseFilter dense(q, rv);
  auto random_corners = [&](double scale) {
    Corners c;
    for (auto& p : c) p = Eigen::Vector2d(scale * noise(rng), scale * noise(rng));
    return c;
  };
  auto random_sigmas = [&]() {
    Corners c;
    for (auto& p : c) p = Eigen::Vector2d(sig(rng), sig(rng));
    return c;
  };
  const Corners z0 = random_corners(50.0), s0 = random_sigmas(), v0 = random_corners(1.0);
  kf.initialise(z0, s0, &v0);
  dense.init(z0, s0, v0);
  for (int frame = 0; frame < 30; ++frame) {
    kf.predict();
    dense.predict();
    const Corners z = random_corners(50.0), s = random_sigmas(), v = random_corners(1.0);
    const bool with_velocity = frame % 3 != 0;
    kf.update(z, s, with_velocity ? &v : nullptr);
    dense.update(z, s, with_velocity ? &v : nullptr);
    for (int i = 0; i < 8; ++i)
      for (int axis = 0; axis < 2; ++axis) {
        EXPECT_NEAR(kf.position(i)[axis], dense.x(4 * i + axis), 1e-8);
        EXPECT_NEAR(kf.velocity(i)[axis], dense.x(4 * i + 2 + axis), 1e-8);
        EXPECT_NEAR(kf.covariance(i, axis)(0, 0), dense.P(4 * i + axis, 4 * i + axis), 1e-8);
        EXPECT_NEAR(kf.covariance(i, axis)(0, 1), dense.P(4 * i + axis, 4 * i + 2 + axis), 1e-8);
        EXPECT_NEAR(kf.covariance(i, axis)(1, 1), dense.P(4 * i + 2 + axis, 4 * i + 2 + axis), 1e-8);
      }
  }
}

TEST(CornerKalmanFilterTest, ConvergesOnConstantVelocityTrackAndCovarianceShrinks) {
  std::mt19937 rng(7);
  const double sigma_meas = 2.0;
  std::normal_distribution<double> pos_noise(0.0, sigma_meas), vel_noise(0.0, 2.0);
  Corners start, velocity;
  for (int i = 0; i < 8; ++i) {
    start[i] = Eigen::Vector2d(100.0 + 20.0 * i, 200.0 - 10.0 * i);
    velocity[i] = Eigen::Vector2d(1.5, -0.75);
  }
  const Corners sigma = constantCorners(sigma_meas);
  CornerKalmanFilter kf(1e-4, 20.0);
  double sigma_first = 0.0, sq_err_filter = 0.0, sq_err_meas = 0.0;
  int n_err = 0;
  for (int t = 0; t < 200; ++t) {
    Corners z, v;
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector2d truth = start[i] + t * velocity[i];
      z[i] = truth + Eigen::Vector2d(pos_noise(rng), pos_noise(rng));
      v[i] = velocity[i] + Eigen::Vector2d(vel_noise(rng), vel_noise(rng));
    }
    if (t == 0) {
      kf.initialise(z, sigma, &v);
      sigma_first = kf.sigma(0);
    } else {
      kf.predict();
      kf.update(z, sigma, &v);
    }
    if (t >= 100) {
      for (int i = 0; i < 8; ++i) {
        const Eigen::Vector2d truth = start[i] + t * velocity[i];
        sq_err_filter += (kf.position(i) - truth).squaredNorm();
        sq_err_meas += (z[i] - truth).squaredNorm();
        ++n_err;
      }
    }
  }
  const double rms_filter = std::sqrt(sq_err_filter / n_err), rms_meas = std::sqrt(sq_err_meas / n_err);
  EXPECT_LT(rms_filter, 0.5 * rms_meas);
  for (int i = 0; i < 8; ++i) {
    // Velocity error consistent with the filter's own covariance, and small.
    for (int axis = 0; axis < 2; ++axis) {
      const double velocity_sigma = std::sqrt(kf.covariance(i, axis)(1, 1));
      EXPECT_LT(velocity_sigma, 0.1);
      EXPECT_NEAR(kf.velocity(i)[axis], velocity[i][axis], 4.0 * velocity_sigma);
    }
    EXPECT_LT(kf.sigma(i), 0.5 * sigma_first);
    EXPECT_GT(kf.confidence(i, 9, 3, 0.15), cornerConfidence(sigma_first, 9, 3, 0.15));
  }
}

TEST(CornerKalmanFilterTest, PredictionGrowsUncertaintyAndMovesWithVelocity) {
  CornerKalmanFilter kf(1.0, 20.0);
  const Corners z = constantCorners(10.0), s = constantCorners(1.0), v = constantCorners(2.0);
  kf.initialise(z, s, &v);
  double sigma = kf.sigma(3);
  for (int step = 1; step <= 5; ++step) {
    kf.predict();
    EXPECT_NEAR(kf.position(3).x(), 10.0 + 2.0 * step, 1e-12);
    EXPECT_GT(kf.sigma(3), sigma);
    sigma = kf.sigma(3);
  }
}

TEST(CornerKalmanFilterTest, SkipsNonFiniteMeasurements) {
  CornerKalmanFilter kf(1.0, 20.0);
  kf.initialise(constantCorners(10.0), constantCorners(1.0));
  kf.predict();
  Corners z = constantCorners(12.0), s = constantCorners(1.0), v = constantCorners(0.0);
  z[2].x() = std::nan("");
  s[4].y() = std::numeric_limits<double>::infinity();
  v[5].x() = std::nan("");
  v[2].x() = std::nan("");  // no measurement at all of corner 2's x
  const double predicted_var = kf.covariance(2, 0)(0, 0);
  kf.update(z, s, &v);
  for (int i = 0; i < 8; ++i) {
    EXPECT_TRUE(kf.position(i).allFinite());
    EXPECT_TRUE(kf.velocity(i).allFinite());
    EXPECT_TRUE(std::isfinite(kf.sigma(i)));
  }
  // The NaN coordinate keeps its prediction; the others moved toward 12.
  EXPECT_DOUBLE_EQ(kf.position(2).x(), 10.0);
  EXPECT_DOUBLE_EQ(kf.covariance(2, 0)(0, 0), predicted_var);
  EXPECT_DOUBLE_EQ(kf.position(4).y(), 10.0);
  EXPECT_GT(kf.position(2).y(), 11.0);
  EXPECT_GT(kf.position(5).x(), 11.0);  // position still updated without velocity

  // An unknown corner at birth has no confidence until it is observed.
  Corners z0 = constantCorners(5.0);
  z0[6] = Eigen::Vector2d(std::nan(""), std::nan(""));
  CornerKalmanFilter fresh(1.0, 20.0);
  fresh.initialise(z0, constantCorners(1.0));
  EXPECT_EQ(fresh.confidence(6, 9, 3, 0.15), 0.0);
  EXPECT_GT(fresh.confidence(0, 9, 3, 0.15), 0.5);
}

TEST(CornerKalmanFilterTest, HalfTurnAboutUpSwapsStateAndCovarianceOfOppositeCorners) {
  CornerKalmanFilter::Corners corner_px, sigma_px, velocity_px;
  for (int i = 0; i < kNumCorners; ++i) {
    corner_px[i] = Eigen::Vector2d(10.0 * i, 100.0 + i);
    sigma_px[i] = Eigen::Vector2d(1.0 + i, 2.0 + i);
    velocity_px[i] = Eigen::Vector2d(i, -i);
  }
  CornerKalmanFilter kf(0.05, 20.0);
  kf.initialise(corner_px, sigma_px, &velocity_px);
  const CornerKalmanFilter before = kf;
  kf.halfTurnAboutUp();
  for (int i = 0; i < kNumCorners; ++i) {
    const int j = halfTurnAboutUpCorner(i);
    EXPECT_EQ(kf.position(i), before.position(j));
    EXPECT_EQ(kf.velocity(i), before.velocity(j));
    for (int axis = 0; axis < 2; ++axis) EXPECT_EQ(kf.covariance(i, axis), before.covariance(j, axis));
  }
  kf.halfTurnAboutUp();  // twice: back where it was
  for (int i = 0; i < kNumCorners; ++i) EXPECT_EQ(kf.position(i), before.position(i));
}
