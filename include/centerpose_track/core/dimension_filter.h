// Bayesian filter on the relative cuboid dimensions (SPEC 4.6, paper III-D):
// inverse-variance fusion of every (dimensions, sigma) measurement of a track,
// kept as running sums so that an update is O(1) however old the track is.
#pragma once

#include <Eigen/Core>

namespace centerpose_track {

class DimensionFilter {
 public:
  // Forgets every measurement.
  void reset();

  // Adds one measurement of the relative dimensions (w/h, 1, d/h) with its std.
  // Per component, a non-finite value or a non-positive / non-finite std is
  // ignored; stds below kMinSigma are clamped so one sample cannot dominate forever.
  void update(const Eigen::Vector3d& dimensions_rel, const Eigen::Vector3d& sigma);

  // Fused estimate mu = sigma^2 * sum(sigma_i^-2 d_i) (paper eq. 4 over the
  // track's history). With equal stds it is the plain average.
  // Before any valid measurement of a component: fallback_dimensions.
  Eigen::Vector3d dimensions(const Eigen::Vector3d& fallback_dimensions = Eigen::Vector3d::Ones()) const;
  // sigma = (sum sigma_i^-2)^(-1/2); infinity for components never measured.
  Eigen::Vector3d sigma() const;

  // The same history with width and depth exchanged (a quarter turn about up).
  void swapWidthAndDepth();

  bool initialised() const { return (sum_weight_.array() > 0.0).all(); }
  int count() const { return count_; }

  static constexpr double kMinSigma = 1e-6;

 private:
  Eigen::Vector3d sum_weight_ = Eigen::Vector3d::Zero();           // sum sigma_i^-2
  Eigen::Vector3d sum_weighted_value_ = Eigen::Vector3d::Zero();   // sum sigma_i^-2 d_i
  int count_ = 0;
};

}  // namespace centerpose_track
