// Inverse-variance fusion of the relative dimensions over a track's history
// (SPEC 4.6, paper eq. 4 applied over time).
#include "centerpose_track/core/dimension_filter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace centerpose_track {

void DimensionFilter::reset() {
  sum_weight_.setZero();
  sum_weighted_value_.setZero();
  count_ = 0;
}

void DimensionFilter::swapWidthAndDepth() {
  std::swap(sum_weight_.x(), sum_weight_.z());
  std::swap(sum_weighted_value_.x(), sum_weighted_value_.z());
}

void DimensionFilter::update(const Eigen::Vector3d& dimensions_rel, const Eigen::Vector3d& sigma) {
  bool any = false;
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(dimensions_rel[k]) || !std::isfinite(sigma[k]) || !(sigma[k] > 0.0)) continue;
    const double s = std::max(sigma[k], kMinSigma);
    const double w = 1.0 / (s * s);
    sum_weight_[k] += w;
    sum_weighted_value_[k] += w * dimensions_rel[k];
    any = true;
  }
  if (any) ++count_;
}

Eigen::Vector3d DimensionFilter::dimensions(const Eigen::Vector3d& fallback_dimensions) const {
  Eigen::Vector3d d;
  for (int k = 0; k < 3; ++k)
    d[k] = sum_weight_[k] > 0.0 ? sum_weighted_value_[k] / sum_weight_[k] : fallback_dimensions[k];
  return d;
}

Eigen::Vector3d DimensionFilter::sigma() const {
  Eigen::Vector3d s;
  for (int k = 0; k < 3; ++k)
    s[k] = sum_weight_[k] > 0.0 ? 1.0 / std::sqrt(sum_weight_[k]) : std::numeric_limits<double>::infinity();
  return s;
}

}  // namespace centerpose_track
