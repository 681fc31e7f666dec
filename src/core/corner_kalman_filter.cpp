// Constant-velocity Kalman filter on the cuboid corners (SPEC 4.5, 4.7), run as
// 16 independent 2-state filters, one per corner and image axis.
#include "centerpose_track/core/corner_kalman_filter.h"

#include <algorithm>
#include <cmath>

#include <Eigen/LU>

namespace centerpose_track {

namespace {
bool validMeasurement(double value, double variance) {
  return std::isfinite(value) && std::isfinite(variance) && variance > 0.0;
}
}  // namespace

double cornerConfidence(double sigma_px, double a, double b, double c) {
  if (!std::isfinite(sigma_px)) return 0.0;
  return std::max(1.0 - std::pow(c, (a - sigma_px) / (a - b)), 0.0);
}

void CornerKalmanFilter::initialise(const Corners& corner_px, const Corners& sigma_px,
                                    const Corners* velocity_px) {
  for (int i = 0; i < kNumCorners; ++i) {
    for (int axis = 0; axis < 2; ++axis) {
      const int f = 2 * i + axis;
      const double z = corner_px[i][axis];
      const double r = sigma_px[i][axis] * sigma_px[i][axis];
      Eigen::Vector2d& x = x_[f];
      Eigen::Matrix2d& P = P_[f];
      P.setZero();
      if (validMeasurement(z, r)) {
        x(0) = z;
        P(0, 0) = r;
      } else {
        x(0) = 0.0;
        P(0, 0) = kUnknownVariancePx2;
      }
      x(1) = 0.0;
      if (velocity_px && std::isfinite((*velocity_px)[i][axis])) x(1) = (*velocity_px)[i][axis];
      P(1, 1) = r_velocity_px2_;
    }
  }
  initialised_ = true;
}

void CornerKalmanFilter::halfTurnAboutUp() {
  for (int i = 0; i < kNumCorners; ++i) {
    const int j = halfTurnAboutUpCorner(i);
    if (j < i) continue;  // an involution: swap each pair once
    for (int axis = 0; axis < 2; ++axis) {
      std::swap(x_[2 * i + axis], x_[2 * j + axis]);
      std::swap(P_[2 * i + axis], P_[2 * j + axis]);
    }
  }
}

void CornerKalmanFilter::predict() {
  for (int f = 0; f < kNumFilters; ++f) {
    Eigen::Vector2d& x = x_[f];
    Eigen::Matrix2d& P = P_[f];
    x(0) += x(1);
    // F P F^T with F = [1 1; 0 1], written out.
    const double p00 = P(0, 0) + 2.0 * P(0, 1) + P(1, 1);
    const double p01 = P(0, 1) + P(1, 1);
    P(0, 0) = p00 + q_px2_;
    P(0, 1) = P(1, 0) = p01;
    P(1, 1) += q_px2_;
  }
}

void CornerKalmanFilter::update(const Corners& corner_px, const Corners& sigma_px,
                                const Corners* velocity_px) {
  for (int i = 0; i < kNumCorners; ++i) {
    for (int axis = 0; axis < 2; ++axis) {
      const int f = 2 * i + axis;
      Eigen::Vector2d& x = x_[f];
      Eigen::Matrix2d& P = P_[f];
      const double z_pos = corner_px[i][axis];
      const double r_pos = sigma_px[i][axis] * sigma_px[i][axis];
      const bool has_pos = validMeasurement(z_pos, r_pos);
      const bool has_vel = velocity_px && validMeasurement((*velocity_px)[i][axis], r_velocity_px2_);
      if (has_pos && has_vel) {
        // H = I: K = P (P + R)^-1.
        const Eigen::Vector2d z(z_pos, (*velocity_px)[i][axis]);
        Eigen::Matrix2d S = P;
        S(0, 0) += r_pos;
        S(1, 1) += r_velocity_px2_;
        const Eigen::Matrix2d K = P * S.inverse();
        x += K * (z - x);
        P = (Eigen::Matrix2d::Identity() - K) * P;
      } else if (has_pos || has_vel) {
        // One scalar measurement of state component m: H = e_m^T.
        const int m = has_pos ? 0 : 1;
        const double z = has_pos ? z_pos : (*velocity_px)[i][axis];
        const double s = P(m, m) + (has_pos ? r_pos : r_velocity_px2_);
        const Eigen::Vector2d K = P.col(m) / s;
        x += K * (z - x(m));
        P -= K * P.row(m);
      }
      P(0, 1) = P(1, 0) = 0.5 * (P(0, 1) + P(1, 0));  // keep it symmetric
    }
  }
}

Eigen::Vector2d CornerKalmanFilter::positionSigma(int corner) const {
  return {std::sqrt(P_[2 * corner](0, 0)), std::sqrt(P_[2 * corner + 1](0, 0))};
}

double CornerKalmanFilter::sigma(int corner) const {
  return std::sqrt(P_[2 * corner](0, 0) + P_[2 * corner + 1](0, 0));
}

}  // namespace centerpose_track
