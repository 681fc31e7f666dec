// Bayesian (inverse-variance) fusion of independent estimates, per coordinate
// (paper eq. 4, SPEC section 2 step 5): sigma = (sum sigma_i^-2)^(-1/2),
// mu = sigma^2 * sum(sigma_i^-2 mu_i). Used for the two corner estimates of a
// detection; the dimension filter may use the same function.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "centerpose_track/core/detection.h"

namespace centerpose_track {

// Fuses n estimates (mu[i], sigma[i]) coordinate by coordinate. Estimates whose
// mu or sigma is non-finite, or whose sigma is <= 0, are skipped for that
// coordinate. Returns false (outputs untouched) if some coordinate has no usable
// estimate.
template <int N>
bool fuseInverseVariance(const Eigen::Matrix<double, N, 1>* mu, const Eigen::Matrix<double, N, 1>* sigma,
                         int n, Eigen::Matrix<double, N, 1>* mu_fused,
                         Eigen::Matrix<double, N, 1>* sigma_fused) {
  Eigen::Matrix<double, N, 1> m, s;
  for (int k = 0; k < N; ++k) {
    double info = 0.0, weighted = 0.0;
    for (int i = 0; i < n; ++i) {
      const double si = sigma[i][k], mi = mu[i][k];
      if (!std::isfinite(si) || !std::isfinite(mi) || !(si > 0.0)) continue;
      const double w = 1.0 / (si * si);
      if (!std::isfinite(w)) continue;
      info += w;
      weighted += w * mi;
    }
    if (!(info > 0.0) || !std::isfinite(info)) return false;
    s[k] = 1.0 / std::sqrt(info);
    m[k] = weighted / info;
  }
  *mu_fused = m;
  *sigma_fused = s;
  return true;
}

// Step 5 of SPEC section 2 for one detection: corner_px / corner_sigma_px from
// the displacement corners and, where corner_hm_valid, the heatmap corners.
// Corners without a valid heatmap estimate keep the displacement estimate.
void fuseCorners(Detection* detection);

}  // namespace centerpose_track
