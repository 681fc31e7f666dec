// Kalman filter on the 8 projected cuboid corners (SPEC 4.5, paper III-D):
// state per corner (x, y, vx, vy) in image px, constant velocity, dt = 1 frame,
// plus the corner confidence k of SPEC 4.7 derived from its covariance.
#pragma once

#include <array>

#include <Eigen/Core>

#include "centerpose_track/core/cuboid.h"

namespace centerpose_track {

// SPEC 4.7: k = max(1 - c^((a - sigma) / (a - b)), 0); k(b) = 1 - c, k(a) = 0.
double cornerConfidence(double sigma_px, double a = 9.0, double b = 3.0, double c = 0.15);

// The 32-state filter of the paper has block-diagonal F, Q, H and R (corners and
// image axes do not interact under constant velocity), so it is run as 16
// independent (position, velocity) filters: the same estimates, no allocation.
class CornerKalmanFilter {
 public:
  using Corners = std::array<Eigen::Vector2d, kNumCorners>;

  CornerKalmanFilter() = default;
  // process_noise_px2: Q diagonal (position and velocity, per frame);
  // velocity_variance_px2: R of a velocity measurement (R_velocity = 20).
  CornerKalmanFilter(double process_noise_px2, double velocity_variance_px2)
      : q_px2_(process_noise_px2), r_velocity_px2_(velocity_variance_px2) {}

  // P0 = R: position (corner_px, sigma_px^2); velocity (velocity_px or 0,
  // R_velocity). A non-finite corner or sigma starts that coordinate with an
  // uninformative variance (kUnknownVariancePx2), so its k is 0 until observed.
  void initialise(const Corners& corner_px, const Corners& sigma_px, const Corners* velocity_px = nullptr);

  // x <- F x, P <- F P F^T + Q with F = [1 1; 0 1].
  void predict();

  // Position measurement (variance sigma_px^2), plus a velocity measurement
  // (current minus previous = -tracking_hp, variance R_velocity) when given.
  // Non-finite or non-positive measurements of a coordinate are skipped.
  void update(const Corners& corner_px, const Corners& sigma_px, const Corners* velocity_px = nullptr);

  // Corner i takes corner halfTurnAboutUpCorner(i)'s state and covariance: the
  // same box labelled after a half turn about its up axis.
  void halfTurnAboutUp();

  bool initialised() const { return initialised_; }
  Eigen::Vector2d position(int corner) const { return {x_[2 * corner](0), x_[2 * corner + 1](0)}; }
  Eigen::Vector2d velocity(int corner) const { return {x_[2 * corner](1), x_[2 * corner + 1](1)}; }
  // (sqrt(P_xx), sqrt(P_yy)) of the position.
  Eigen::Vector2d positionSigma(int corner) const;
  // sigma = sqrt(P_xx + P_yy) (SPEC 4.7).
  double sigma(int corner) const;
  double confidence(int corner, double a, double b, double c) const {
    return cornerConfidence(sigma(corner), a, b, c);
  }
  // 2x2 covariance of (position, velocity) of one coordinate (axis 0 = x, 1 = y).
  const Eigen::Matrix2d& covariance(int corner, int axis) const { return P_[2 * corner + axis]; }
  const Eigen::Vector2d& state(int corner, int axis) const { return x_[2 * corner + axis]; }

  static constexpr double kUnknownVariancePx2 = 1e6;

 private:
  static constexpr int kNumFilters = 2 * kNumCorners;
  double q_px2_ = 1.0;
  double r_velocity_px2_ = 20.0;
  bool initialised_ = false;
  std::array<Eigen::Vector2d, kNumFilters> x_{};  // (position, velocity) per corner axis
  std::array<Eigen::Matrix2d, kNumFilters> P_{};
};

}  // namespace centerpose_track
