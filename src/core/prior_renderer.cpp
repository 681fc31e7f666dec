// PriorRenderer: SPEC section 5. Track centres and filtered corners become
// Gaussian blobs whose peaks carry the track score and the corner confidence k
// (times prior_corner_peak_scale, 1 in the SPEC).
#include "centerpose_track/core/prior_renderer.h"

#include <algorithm>
#include <cmath>

#include "centerpose_track/core/heatmap_drawing.h"

namespace centerpose_track {

namespace {

void reset(HeadTensor* t, int channels, int height, int width) {
  if (t->channels == channels && t->height == height && t->width == width &&
      t->data.size() == size_t(channels) * height * width) {
    std::fill(t->data.begin(), t->data.end(), 0.0f);
  } else {
    *t = HeadTensor(channels, height, width);
  }
}

// floor() of a finite input position; false for non-finite or absurd values.
bool toPixel(const Eigen::Vector2d& p, int* x, int* y) {
  if (!p.allFinite() || std::abs(p.x()) > 1e7 || std::abs(p.y()) > 1e7) return false;
  *x = int(std::floor(p.x()));
  *y = int(std::floor(p.y()));
  return true;
}

float clampPeak(double v) { return std::isfinite(v) ? float(std::clamp(v, 0.0, 1.0)) : 0.0f; }

}  // namespace

PriorRenderer::PriorRenderer(const CoreParams& params) : params_(params) {}

PriorHeatmaps PriorRenderer::render(const std::vector<Track>& tracks, const Letterbox& L) const {
  PriorHeatmaps out;
  render(tracks, L, &out);
  return out;
}

void PriorRenderer::render(const std::vector<Track>& tracks, const Letterbox& L, PriorHeatmaps* out) const {
  const int W = L.inputWidth(), H = L.inputHeight();
  reset(&out->pre_hm, 1, H, W);
  reset(&out->pre_hm_hp, kNumCorners, H, W);
  for (const Track& t : tracks) {
    if (!(t.score >= params_.prior_min_score)) continue;
    // Radius from the 2D box measured in input pixels.
    const Eigen::Vector2d bmin = L.imageToInput(t.box_px.head<2>());
    const Eigen::Vector2d bmax = L.imageToInput(t.box_px.tail<2>());
    const Eigen::Vector2d size = (bmax - bmin).cwiseAbs();
    if (!size.allFinite()) continue;
    const int r = heatmapRadius(size.y(), size.x(), params_.prior_min_overlap);

    int x, y;
    if (toPixel(0.5 * (bmin + bmax), &x, &y)) drawGaussian(out->pre_hm.channel(0), W, H, x, y, r, clampPeak(t.score));
    const bool reprojected = t.pose.valid && !params_.prior_at_filtered_corners;
    for (int j = 0; j < kNumCorners; ++j) {
      const Eigen::Vector2d& corner_px = reprojected ? t.reprojected_px[j + 1] : t.corner_px[j];
      if (toPixel(L.imageToInput(corner_px), &x, &y))
        drawGaussian(out->pre_hm_hp.channel(j), W, H, x, y, r,
                     clampPeak(params_.prior_corner_peak_scale * t.corner_confidence[j]));
    }
  }
}

}  // namespace centerpose_track
