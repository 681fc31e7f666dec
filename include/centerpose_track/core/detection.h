// One decoded object of one frame (SPEC section 2), everything in original image
// pixels. Produced by the Decoder, consumed by the Tracker.
#pragma once

#include <array>

#include <Eigen/Core>

#include "centerpose_track/core/cuboid.h"

namespace centerpose_track {

struct Detection {
  int class_id = 0;
  double score = 0.0;               // centre heatmap peak, 0..1
  Eigen::Vector2d center_px{0, 0};  // 2D box centre (cell + reg)
  Eigen::Vector4d box_px{0, 0, 0, 0};  // x_min, y_min, x_max, y_max

  // Displacement corners (centre cell + hps) and their std. Without an
  // uncertainty head the std is filled by the decoder's fallback rule.
  std::array<Eigen::Vector2d, kNumCorners> corner_disp_px{};
  std::array<Eigen::Vector2d, kNumCorners> corner_disp_sigma_px{};

  // Heatmap corners (nearest hm_hp peak) with std from the window moments.
  std::array<Eigen::Vector2d, kNumCorners> corner_hm_px{};
  std::array<Eigen::Vector2d, kNumCorners> corner_hm_sigma_px{};
  std::array<double, kNumCorners> corner_hm_score{};
  std::array<bool, kNumCorners> corner_hm_valid{};

  // Fused corners (paper eq. 4) and their std: what the tracker uses.
  std::array<Eigen::Vector2d, kNumCorners> corner_px{};
  std::array<Eigen::Vector2d, kNumCorners> corner_sigma_px{};

  // Relative dimensions (w/h, 1, d/h) and their std.
  Eigen::Vector3d dimensions_rel{1, 1, 1};
  Eigen::Vector3d dimensions_sigma{1, 1, 1};

  // Tracking offsets, previous minus current (image px); valid if has_tracking.
  bool has_tracking = false;
  Eigen::Vector2d tracking_px{0, 0};
  std::array<Eigen::Vector2d, kNumCorners> tracking_hp_px{};

  bool has_uncertainty = false;  // sigmas come from the uncertainty heads
};

}  // namespace centerpose_track
