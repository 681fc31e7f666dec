// The network's output tensors by name (SPEC section 1), as the decoder reads
// them and the HeadEncoder writes them. Layout: channel-major, one float plane of
// height x width head cells per channel. Convention: `hm` and `hm_hp` hold
// probabilities (sigmoid already applied); the uncertainty heads hold
// log(lambda * sigma^2) with sigma in head cells.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace centerpose_track {

namespace head {
constexpr const char* kHm = "hm";                  // 1 per category, centre heatmap
constexpr const char* kWh = "wh";                  // 2, box size (cells)
constexpr const char* kHps = "hps";                // 16, corner offsets from the centre cell
constexpr const char* kReg = "reg";                // 2, sub-cell centre offset
constexpr const char* kHmHp = "hm_hp";             // 8, corner heatmaps
constexpr const char* kHpOffset = "hp_offset";     // 2, sub-cell corner offset
constexpr const char* kScale = "scale";            // 3, relative dimensions (h = 1)
constexpr const char* kTracking = "tracking";      // 2, previous minus current centre
constexpr const char* kTrackingHp = "tracking_hp"; // 16, previous minus current corners
constexpr const char* kHpsUncertainty = "hps_uncertainty";      // 16, log(lambda sigma^2)
constexpr const char* kScaleUncertainty = "scale_uncertainty";  // 3, log(lambda sigma^2)
}  // namespace head

// lambda of the KLD+ parameterisation (paper eq. 3, SPEC section 1).
constexpr double kUncertaintyLambda = 0.25;

struct HeadTensor {
  int channels = 0, height = 0, width = 0;
  std::vector<float> data;  // (c * height + y) * width + x

  HeadTensor() = default;
  HeadTensor(int c, int h, int w, float fill = 0.0f) : channels(c), height(h), width(w), data(size_t(c) * h * w, fill) {}
  float at(int c, int y, int x) const { return data[(size_t(c) * height + y) * width + x]; }
  float& at(int c, int y, int x) { return data[(size_t(c) * height + y) * width + x]; }
  const float* channel(int c) const { return data.data() + size_t(c) * height * width; }
  float* channel(int c) { return data.data() + size_t(c) * height * width; }
};

struct Heads {
  int height = 0, width = 0;  // head cells
  std::map<std::string, HeadTensor> tensors;

  bool has(const std::string& name) const { return tensors.count(name) > 0; }
  const HeadTensor& get(const std::string& name) const { return tensors.at(name); }
  HeadTensor& get(const std::string& name) { return tensors.at(name); }
  // Adds (or replaces) a zero-filled tensor with this head size.
  HeadTensor& add(const std::string& name, int channels) {
    return tensors[name] = HeadTensor(channels, height, width);
  }
  // CenterPoseTrack heads present (tracking + uncertainty); false for plain CenterPose.
  bool hasTracking() const { return has(head::kTracking) && has(head::kTrackingHp); }
  bool hasUncertainty() const { return has(head::kHpsUncertainty) && has(head::kScaleUncertainty); }
};

}  // namespace centerpose_track
