// Corner fusion of one detection, paper eq. 4 with n = 2 (displacement and
// heatmap estimate); SPEC section 2 step 5.
#include "centerpose_track/core/fusion.h"

namespace centerpose_track {

void fuseCorners(Detection* d) {
  for (int i = 0; i < kNumCorners; ++i) {
    d->corner_px[i] = d->corner_disp_px[i];
    d->corner_sigma_px[i] = d->corner_disp_sigma_px[i];
    if (!d->corner_hm_valid[i]) continue;
    const Eigen::Vector2d mu[2] = {d->corner_disp_px[i], d->corner_hm_px[i]};
    const Eigen::Vector2d sigma[2] = {d->corner_disp_sigma_px[i], d->corner_hm_sigma_px[i]};
    Eigen::Vector2d m, s;
    if (fuseInverseVariance<2>(mu, sigma, 2, &m, &s)) {
      d->corner_px[i] = m;
      d->corner_sigma_px[i] = s;
    }
  }
}

}  // namespace centerpose_track
