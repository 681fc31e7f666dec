// CornerNet radius and Gaussian blobs (docs/head_targets.md steps 4-5, SPEC
// section 5). Followed literally so that the Python targets match bit for bit
// up to float rounding.
#include "centerpose_track/core/heatmap_drawing.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace centerpose_track {

double gaussianRadius(double h, double w, double m) {
  // Three overlap cases of CornerNet; roots as CenterNet writes them.
  const double b1 = h + w;
  const double c1 = w * h * (1.0 - m) / (1.0 + m);
  const double r1 = (b1 + std::sqrt(std::max(0.0, b1 * b1 - 4.0 * c1))) / 2.0;

  const double b2 = 2.0 * (h + w);
  const double c2 = (1.0 - m) * w * h;
  const double r2 = (b2 + std::sqrt(std::max(0.0, b2 * b2 - 16.0 * c2))) / 2.0;

  const double b3 = -2.0 * m * (h + w);
  const double c3 = (m - 1.0) * w * h;
  const double r3 = (b3 + std::sqrt(std::max(0.0, b3 * b3 - 16.0 * m * c3))) / 2.0;
  return std::min(r1, std::min(r2, r3));
}

int heatmapRadius(double h, double w, double m) {
  if (!std::isfinite(h) || !std::isfinite(w)) return 0;
  const double r = gaussianRadius(std::ceil(h), std::ceil(w), m);
  if (!std::isfinite(r) || r <= 0.0) return 0;
  return static_cast<int>(std::floor(std::min(r, 1e6)));  // far beyond any heatmap; keeps int arithmetic safe
}

void drawGaussian(float* plane, int width, int height, int cx, int cy, int radius, float peak) {
  if (radius < 0 || !(peak > 0.0f) || !std::isfinite(peak)) return;
  const int x0 = std::max(cx - radius, 0), x1 = std::min(cx + radius, width - 1);
  const int y0 = std::max(cy - radius, 0), y1 = std::min(cy + radius, height - 1);
  if (x0 > x1 || y0 > y1) return;
  // exp(-(dx^2 + dy^2) / 2s^2) = exp(-dx^2 / 2s^2) * exp(-dy^2 / 2s^2): one
  // exponential per clipped column and row instead of one per cell. Buffers are
  // reused per thread and never larger than the plane.
  const double s = gaussianSigma(radius);
  const double inv_two_s2 = 1.0 / (2.0 * s * s);
  thread_local std::vector<double> gx, gy;
  gx.resize(size_t(x1 - x0 + 1));
  gy.resize(size_t(y1 - y0 + 1));
  for (int x = x0; x <= x1; ++x) gx[size_t(x - x0)] = std::exp(-double(x - cx) * (x - cx) * inv_two_s2);
  for (int y = y0; y <= y1; ++y) gy[size_t(y - y0)] = peak * std::exp(-double(y - cy) * (y - cy) * inv_two_s2);
  for (int y = y0; y <= y1; ++y) {
    const double g_row = gy[size_t(y - y0)];
    float* row = plane + size_t(y) * width;
    for (int x = x0; x <= x1; ++x) {
      const float v = static_cast<float>(g_row * gx[size_t(x - x0)]);
      if (v > row[x]) row[x] = v;
    }
  }
}

}  // namespace centerpose_track
