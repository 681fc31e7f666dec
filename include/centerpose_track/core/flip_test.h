// Test-time flip averaging (CenterNet's "flip test"; not in the CenterPoseTrack
// paper): the network also runs on the mirror image of its inputs and the two
// sets of heads are averaged, which lowers the variance of every head at twice
// the network time. The training mirrors its samples the same way (x -> -x, the
// corners relabelled by mirrorXCorner), so the mirrored pass is in distribution.
//
// The mirror is x' = W - x in input pixels, W the input width (a flip plus a
// one-pixel shift), so that at stride 4 head cell j maps exactly onto cell
// W / 4 - 1 - j: no resampling, and a sub-cell offset o becomes 1 - o.
#pragma once

#include <array>
#include <string>

#include <opencv2/core.hpp>

#include "centerpose_track/core/heads.h"

namespace centerpose_track {

// 1 x C x H x W blob mirrored as x' = W - x; column 0 (x = W, outside the
// input) is filled with pad_value[c] per channel (or 0 beyond 3 channels).
// channel_source[c] (optional, C entries) names the input channel that output
// channel c is read from (the corner heatmaps are relabelled).
// *out is (re)allocated only when its shape differs: the per-frame call reuses it.
void mirrorBlob(const cv::Mat& blob, cv::Mat* out, const std::array<float, 3>& pad_value = {{0.f, 0.f, 0.f}},
                const int* channel_source = nullptr);
inline cv::Mat mirrorBlob(const cv::Mat& blob, const std::array<float, 3>& pad_value = {{0.f, 0.f, 0.f}},
                          const int* channel_source = nullptr) {
  cv::Mat out;
  mirrorBlob(blob, &out, pad_value, channel_source);
  return out;
}

// Corner channel order for pre_hm_hp / hm_hp under the mirror (8 entries).
const int* mirroredCornerChannels();

enum class FlipTest {
  kOff,        // one pass per frame
  kAverage,    // both passes every frame (side by side), the heads averaged (~2x the network time)
  kAlternate,  // one pass per frame, every other frame the mirrored one: the
               // tracker's filters average the two over time at no extra cost
};
// "off", "average", "alternate"; false for another name.
bool parseFlipTest(const std::string& name, FlipTest* mode);
// The same for command lines: throws std::invalid_argument naming the modes.
FlipTest flipTestFromName(const std::string& name);
const char* flipTestName(FlipTest mode);

// heads <- (heads + the mirrored pass's heads mapped back) / 2, head by head
// (hm, hm_hp, wh, reg, hps, hp_offset, scale, tracking, tracking_hp and the
// uncertainty heads); a head only one of them has is left as it is. Throws
// std::invalid_argument when the two have different head sizes.
void averageWithMirrored(Heads* heads, const Heads& mirrored);
// The mirrored pass's heads mapped back alone (the heads listed above).
Heads unmirrorHeads(const Heads& mirrored);

}  // namespace centerpose_track
