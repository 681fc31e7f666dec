// Test-time flip (flip_test.h): the mirror of the input blobs and the head by
// head rules that map the mirrored pass back onto the frame (docs/evaluation.md).
#include "centerpose_track/core/flip_test.h"

#include <stdexcept>
#include <string>

#include "centerpose_track/core/cuboid.h"

namespace centerpose_track {
namespace {

// What a mirrored value becomes for a head's x component: sub-cell positions
// measured from a cell's left edge (o -> 1 - o), x differences (d -> -d), or
// anything that does not change with x (sizes, scores, log-variances).
enum class XRule { kNone, kFromCellEdge, kDifference };

struct HeadRule {
  const char* name;
  bool per_corner_xy;  // 16 channels (x, y) per corner: relabel the corners
  bool per_corner;     // 8 channels, one per corner: relabel the corners
  XRule x_rule;        // applied to the even channels (x, y interleaved: x first)
};

constexpr HeadRule kRules[] = {
    {head::kHm, false, false, XRule::kNone},
    {head::kHmHp, false, true, XRule::kNone},
    {head::kWh, false, false, XRule::kNone},
    {head::kReg, false, false, XRule::kFromCellEdge},
    {head::kHps, true, false, XRule::kFromCellEdge},
    {head::kHpOffset, false, false, XRule::kFromCellEdge},
    {head::kScale, false, false, XRule::kNone},
    {head::kTracking, false, false, XRule::kFromCellEdge},
    {head::kTrackingHp, true, false, XRule::kDifference},
    {head::kHpsUncertainty, true, false, XRule::kNone},
    {head::kScaleUncertainty, false, false, XRule::kNone},
};

constexpr std::array<int, kNumCorners> kMirroredCorners = {
    {mirrorXCorner(0), mirrorXCorner(1), mirrorXCorner(2), mirrorXCorner(3), mirrorXCorner(4), mirrorXCorner(5),
     mirrorXCorner(6), mirrorXCorner(7)}};

// heads <- w heads + (1 - w) (mirrored mapped back): 1/2 averages, 0 replaces.
void blendMirrored(Heads* heads, const Heads& mirrored, float self_weight) {
  if (heads->height != mirrored.height || heads->width != mirrored.width) {
    throw std::invalid_argument("blendMirrored: head sizes differ (" + std::to_string(heads->width) + " vs " +
                                std::to_string(mirrored.width) + ")");
  }
  const int h = heads->height, w = heads->width;
  for (const HeadRule& rule : kRules) {
    if (!heads->has(rule.name) || !mirrored.has(rule.name)) continue;
    HeadTensor& t = heads->get(rule.name);
    const HeadTensor& m = mirrored.get(rule.name);
    if (t.channels != m.channels) continue;
    for (int c = 0; c < t.channels; ++c) {
      // 1. Which mirrored channel holds this one: corners are relabelled.
      int src_c = c;
      if (rule.per_corner && t.channels == kNumCorners) src_c = kMirroredCorners[c];
      if (rule.per_corner_xy && t.channels == 2 * kNumCorners) src_c = 2 * kMirroredCorners[c / 2] + c % 2;
      // 2. How its value changes: only x components do.
      const XRule x_rule = c % 2 == 0 ? rule.x_rule : XRule::kNone;
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          float v = m.at(src_c, y, w - 1 - x);  // cell j <-> cell W - 1 - j
          if (x_rule == XRule::kFromCellEdge) v = 1.0f - v;
          if (x_rule == XRule::kDifference) v = -v;
          float& out = t.at(c, y, x);
          out = self_weight * out + (1.0f - self_weight) * v;
        }
      }
    }
  }
}

}  // namespace

const int* mirroredCornerChannels() { return kMirroredCorners.data(); }

bool parseFlipTest(const std::string& name, FlipTest* mode) {
  for (FlipTest m : {FlipTest::kOff, FlipTest::kAverage, FlipTest::kAlternate}) {
    if (name == flipTestName(m)) {
      *mode = m;
      return true;
    }
  }
  return false;
}

FlipTest flipTestFromName(const std::string& name) {
  FlipTest mode;
  if (!parseFlipTest(name, &mode))
    throw std::invalid_argument("flip test: off, average or alternate, not '" + name + "'");
  return mode;
}

const char* flipTestName(FlipTest mode) {
  switch (mode) {
    case FlipTest::kAverage: return "average";
    case FlipTest::kAlternate: return "alternate";
    default: return "off";
  }
}

void mirrorBlob(const cv::Mat& blob, cv::Mat* out, const std::array<float, 3>& pad_value, const int* channel_source) {
  if (blob.dims != 4 || blob.size[0] != 1 || blob.type() != CV_32F || !blob.isContinuous()) {
    throw std::invalid_argument("mirrorBlob: expected a continuous 1 x C x H x W float blob");
  }
  if (out == &blob || out->data == blob.data) throw std::invalid_argument("mirrorBlob: cannot mirror in place");
  const int channels = blob.size[1], height = blob.size[2], width = blob.size[3];
  out->create(blob.dims, blob.size.p, CV_32F);
  const size_t plane = size_t(height) * width;
  for (int c = 0; c < channels; ++c) {
    const int src_c = channel_source ? channel_source[c] : c;
    const float* src = blob.ptr<float>() + size_t(src_c) * plane;
    float* dst = out->ptr<float>() + size_t(c) * plane;
    const float pad = c < 3 ? pad_value[c] : 0.0f;
    for (int y = 0; y < height; ++y) {
      const float* s = src + size_t(y) * width;
      float* d = dst + size_t(y) * width;
      d[0] = pad;
      for (int x = 1; x < width; ++x) d[x] = s[width - x];  // x' = W - x
    }
  }
}

void averageWithMirrored(Heads* heads, const Heads& mirrored) { blendMirrored(heads, mirrored, 0.5f); }

Heads unmirrorHeads(const Heads& mirrored) {
  Heads heads;
  heads.height = mirrored.height;
  heads.width = mirrored.width;
  for (const HeadRule& rule : kRules)
    if (mirrored.has(rule.name)) heads.add(rule.name, mirrored.get(rule.name).channels);
  blendMirrored(&heads, mirrored, 0.0f);
  return heads;
}

}  // namespace centerpose_track
