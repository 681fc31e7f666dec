// Rendering the tracklet prior heatmaps pre_hm / pre_hm_hp that condition the
// next frame's network (SPEC section 5, paper sec. III-A "probabilistic heatmap
// rendering"), at network input resolution.
#pragma once

#include <vector>

#include "centerpose_track/core/heads.h"
#include "centerpose_track/core/letterbox.h"
#include "centerpose_track/core/params.h"
#include "centerpose_track/core/track.h"

namespace centerpose_track {

struct PriorHeatmaps {
  HeadTensor pre_hm;     // 1 x H x W (the letterbox's input size), values 0..1
  HeadTensor pre_hm_hp;  // 8 x H x W, channel j = corner j + 1
};

class PriorRenderer {
 public:
  explicit PriorRenderer(const CoreParams& params);

  // Tracks with score >= prior_min_score are drawn by per-pixel max:
  //  - radius r = heatmapRadius(box height, box width, prior_min_overlap) of the
  //    track's box_px mapped into input pixels; sigma = (2 r + 1) / 6;
  //  - centre blob at floor(input position of the box_px centre), peak = score;
  //  - corner blob j at floor(input position of corner_px[j]) (the filtered
  //    corner; with prior_at_filtered_corners off, of reprojected_px[j + 1]
  //    unless the pose is not valid), peak = corner_confidence[j].
  // Peaks are clamped to [0, 1]; non-finite positions or peaks draw nothing.
  PriorHeatmaps render(const std::vector<Track>& tracks, const Letterbox& letterbox) const;
  // The same into existing buffers (reallocated only when the size changes).
  void render(const std::vector<Track>& tracks, const Letterbox& letterbox, PriorHeatmaps* out) const;

 private:
  CoreParams params_;
};

}  // namespace centerpose_track
