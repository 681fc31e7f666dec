// Decoding one frame of network heads into detections (SPEC section 2, paper
// sec. III-D "Bayesian fusion"): centre peaks, displacement and heatmap corners
// with their stds, their fusion, relative dimensions, tracking offsets, soft-NMS.
#pragma once

#include <vector>

#include "centerpose_track/core/detection.h"
#include "centerpose_track/core/heads.h"
#include "centerpose_track/core/letterbox.h"
#include "centerpose_track/core/params.h"

namespace centerpose_track {

class Decoder {
 public:
  // A heatmap corner must lie inside the 2D box grown by this fraction of
  // max(w, h) on every side: the true corners lie on the box border, so any
  // noise puts half of them just outside it.
  static constexpr double kHeatmapCornerBoxMargin = 0.1;
  // Floor (cells) of the heatmap std from the window moments: guards a zero
  // mass or a one-cell spike against an overconfident corner.
  static constexpr double kMinHeatmapSigmaCells = 0.5;
  // Log-variance heads are clamped to this range before exp().
  static constexpr double kMaxAbsLogVariance = 30.0;

  explicit Decoder(const CoreParams& params);

  // Requires hm, wh, hps, reg, scale; hm_hp + hp_offset, tracking + tracking_hp,
  // hps_uncertainty, scale_uncertainty are optional. Heads of the wrong shape, or
  // missing required heads, give no detections. Non-finite values never reach a
  // Detection: such centres are dropped, such heatmap corners are invalid, such
  // uncertainties fall back to the defaults, such tracking offsets clear
  // has_tracking. Output in original image pixels, highest score first.
  std::vector<Detection> decode(const Heads& heads, const Letterbox& letterbox) const;

  const CoreParams& params() const { return params_; }

 private:
  CoreParams params_;
};

// IoU of two boxes (x_min, y_min, x_max, y_max); 0 for empty boxes.
double boxIou(const Eigen::Vector4d& a, const Eigen::Vector4d& b);

// Gaussian soft-NMS (SPEC section 2 step 6): in score order, every later box
// whose IoU with a kept box exceeds iou_threshold has its score multiplied by
// exp(-IoU^2 / sigma); boxes whose score ends at or below min_score are removed.
// The result is sorted by score, highest first. iou_threshold = 0 is classic
// Gaussian soft-NMS.
void softNms(std::vector<Detection>* detections, double iou_threshold, double sigma, double min_score);

}  // namespace centerpose_track
