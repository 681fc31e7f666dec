// Sparse heads: the non-heatmap heads at the cells the decoder reads, from the
// front graph's feature map and the weights it carries.
#include "centerpose_track/core/sparse_heads.h"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace centerpose_track {
namespace {

constexpr const char* kHiddenWeight = "sparse_heads.hidden.weight";
constexpr const char* kHiddenBias = "sparse_heads.hidden.bias";
constexpr const char* kOutWeight = "sparse_heads.out.weight";
constexpr const char* kOutBias = "sparse_heads.out.bias";

std::string dimsText(const std::vector<int64_t>& dims) { return "[" + shapeToString(dims) + "]"; }

}  // namespace

const std::vector<std::string>& SparseHeads::tensorNames() {
  static const std::vector<std::string> names = {kHiddenWeight, kHiddenBias, kOutWeight, kOutBias};
  return names;
}

std::string SparseHeads::load(const OnnxGraphInfo& graph, const ModelDescription& d) {
  for (const std::string& name : tensorNames())
    if (!graph.tensors.count(name)) return "the front graph has no initializer '" + name + "'";
  const OnnxTensor& hw = graph.tensors.at(kHiddenWeight);
  const OnnxTensor& hb = graph.tensors.at(kHiddenBias);
  const OnnxTensor& ow = graph.tensors.at(kOutWeight);
  const OnnxTensor& ob = graph.tensors.at(kOutBias);
  const int64_t K = int64_t(d.sparse_heads.size());
  // 1. Shapes: hidden [K*M, C, 3, 3] + [K*M]; out [K*G, M] + [K*G].
  if (hw.dims.size() != 4 || hw.dims[2] != 3 || hw.dims[3] != 3 || hw.dims[0] <= 0 || hw.dims[0] % K != 0 ||
      hw.dims[1] <= 0)
    return std::string(kHiddenWeight) + " should be [K*M, C, 3, 3] with K = " + std::to_string(K) +
           " sparse heads, found " + dimsText(hw.dims);
  const int64_t M = hw.dims[0] / K, C = hw.dims[1];
  if (ow.dims.size() != 2 || ow.dims[1] != M || ow.dims[0] <= 0 || ow.dims[0] % K != 0)
    return std::string(kOutWeight) + " should be [K*G, " + std::to_string(M) + "], found " + dimsText(ow.dims);
  const int64_t G = ow.dims[0] / K;
  if (hb.dims != std::vector<int64_t>{K * M}) return std::string(kHiddenBias) + " should be [" + std::to_string(K * M) + "], found " + dimsText(hb.dims);
  if (ob.dims != std::vector<int64_t>{K * G}) return std::string(kOutBias) + " should be [" + std::to_string(K * G) + "], found " + dimsText(ob.dims);
  // 2. Heads: their channel counts from the description, each within a group.
  names_.clear();
  channels_.clear();
  hp_offset_index_ = -1;
  for (const std::string& name : d.sparse_heads) {
    const int c = d.channels(name);
    if (c > G) return "sparse head '" + name + "' has " + std::to_string(c) + " channels, more than the group width " + std::to_string(G);
    if (name == head::kHpOffset) hp_offset_index_ = int(names_.size());
    names_.push_back(name);
    channels_.push_back(c);
  }
  in_channels_ = int(C);
  mid_ = int(M);
  group_ = int(G);
  hidden_w_ = Eigen::Map<const RowMatrix>(hw.values.data(), K * M, C * 9);
  hidden_b_ = Eigen::Map<const Eigen::VectorXf>(hb.values.data(), K * M);
  out_w_ = Eigen::Map<const RowMatrix>(ow.values.data(), K * G, M);
  out_b_ = Eigen::Map<const Eigen::VectorXf>(ob.values.data(), K * G);
  if (!hidden_w_.allFinite() || !hidden_b_.allFinite() || !out_w_.allFinite() || !out_b_.allFinite())
    return "the sparse heads' weights hold NaN or Inf";
  return "";
}

void SparseHeads::markCells(const Heads& heads, const SparseCellThresholds& thresholds, bool mirrored,
                            SparseCellMask* mask) {
  const int H = heads.height, W = heads.width;
  mask->resize(size_t(H) * W, kCellNone);
  // Compared in float, as the decoder's peak search does.
  auto mark = [&](const std::string& name, double threshold_d, SparseCell level) {
    if (!heads.has(name)) return;
    const float threshold = float(threshold_d);
    const HeadTensor& t = heads.get(name);
    for (int c = 0; c < t.channels; ++c) {
      const float* plane = t.channel(c);
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
          if (plane[y * W + x] > threshold) {
            uint8_t& cell = (*mask)[size_t(y) * W + (mirrored ? W - 1 - x : x)];
            cell = std::max<uint8_t>(cell, level);
          }
    }
  };
  mark(head::kHm, thresholds.centre, kCellCentre);
  mark(head::kHmHp, thresholds.corner, kCellCorner);
}

void SparseHeads::evaluate(const cv::Mat& features, const SparseCellMask& mask, bool mirrored, Heads* heads) const {
  const int H = heads->height, W = heads->width, C = in_channels_;
  if (features.dims != 4 || features.type() != CV_32F || !features.isContinuous() || features.size[0] != 1 ||
      features.size[1] != C || features.size[2] != H || features.size[3] != W || mask.size() != size_t(H) * W)
    throw std::invalid_argument("SparseHeads::evaluate: features or mask do not match the heads' size");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (size_t k = 0; k < names_.size(); ++k) heads->tensors[names_[k]] = HeadTensor(channels_[k], H, W, nan);

  // 1. The marked cells' 3x3 patches (zero outside the map, as the conv pads),
  // one column each: centre cells first, then the corner-only ones.
  std::vector<int> cells;  // mask index (y * W + x)
  for (size_t i = 0; i < mask.size(); ++i)
    if (mask[i] == kCellCentre) cells.push_back(int(i));
  const size_t num_centre = cells.size();
  if (hp_offset_index_ >= 0)
    for (size_t i = 0; i < mask.size(); ++i)
      if (mask[i] == kCellCorner) cells.push_back(int(i));
  if (cells.empty()) return;
  const float* f = features.ptr<float>();
  Eigen::MatrixXf patches = Eigen::MatrixXf::Zero(C * 9, Eigen::Index(cells.size()));
  for (size_t n = 0; n < cells.size(); ++n) {
    const int y = cells[n] / W, x_mask = cells[n] % W, x = mirrored ? W - 1 - x_mask : x_mask;
    for (int dy = -1; dy <= 1; ++dy) {
      if (y + dy < 0 || y + dy >= H) continue;
      for (int dx = -1; dx <= 1; ++dx) {
        if (x + dx < 0 || x + dx >= W) continue;
        const float* src = f + size_t(y + dy) * W + (x + dx);
        for (int c = 0; c < C; ++c) patches(c * 9 + (dy + 1) * 3 + (dx + 1), Eigen::Index(n)) = src[size_t(c) * H * W];
      }
    }
  }

  // 2. Hidden layer (ReLU) and the head's 1x1 conv: head k over columns
  // [0, end) where end covers the corner-only columns for hp_offset alone.
  for (size_t k = 0; k < names_.size(); ++k) {
    const Eigen::Index end = int(k) == hp_offset_index_ ? Eigen::Index(cells.size()) : Eigen::Index(num_centre);
    if (end == 0) continue;
    const Eigen::MatrixXf hidden =
        ((hidden_w_.middleRows(k * mid_, mid_) * patches.leftCols(end)).colwise() + hidden_b_.segment(k * mid_, mid_))
            .cwiseMax(0.0f);
    const Eigen::MatrixXf out =
        (out_w_.middleRows(k * group_, channels_[k]) * hidden).colwise() + out_b_.segment(k * group_, channels_[k]);
    HeadTensor& t = heads->get(names_[k]);
    for (Eigen::Index n = 0; n < end; ++n) {
      const int y = cells[n] / W, x_mask = cells[n] % W, x = mirrored ? W - 1 - x_mask : x_mask;
      for (int c = 0; c < channels_[k]; ++c) t.at(c, y, x) = out(c, n);
    }
  }
}

}  // namespace centerpose_track
