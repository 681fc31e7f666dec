// Heatmap primitives shared by the HeadEncoder (docs/head_targets.md steps 4-5,
// 7) and the PriorRenderer (SPEC section 5): the CornerNet Gaussian radius and a
// peak-scaled Gaussian blob drawn by per-pixel max. The Python training code
// mirrors these formulas literally.
#pragma once

namespace centerpose_track {

// The CornerNet radius as CenterNet computes it (docs/head_targets.md step 4):
// min(r1, r2, r3) for a box of height x width (any unit) and minimum overlap m.
// The quadratic roots are kept exactly as the reference writes them, so the
// radius differs from the "true" CornerNet bound; training and decoding agree.
double gaussianRadius(double height, double width, double min_overlap);

// The integer radius used for drawing: max(0, floor(gaussianRadius(ceil(h), ceil(w), m))).
int heatmapRadius(double height, double width, double min_overlap);

// Blob sigma for an integer radius: (2 r + 1) / 6.
inline double gaussianSigma(int radius) { return (2.0 * radius + 1.0) / 6.0; }

// Draws peak * exp(-(dx^2 + dy^2) / (2 sigma^2)), sigma = gaussianSigma(radius),
// on the integer grid |dx|, |dy| <= radius around (center_x, center_y), into a
// row-major float plane of width x height by per-pixel max. Cells outside the
// plane are clipped. A negative radius or a non-positive / non-finite peak draws
// nothing.
void drawGaussian(float* plane, int width, int height, int center_x, int center_y,
                  int radius, float peak = 1.0f);

}  // namespace centerpose_track
