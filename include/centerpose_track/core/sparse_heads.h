// Sparse heads (not in the paper; an exact shortcut of the network stage): the
// decoder reads the heatmaps whole, but every other head only at a few cells,
// the centre peaks (hm above vis_thresh) and the corner peaks (hm_hp above
// hm_hp_thresh, where it reads hp_offset). The front graph
// (ModelDescription::front_model) emits hm, hm_hp and the feature map the heads
// read; this class evaluates the other heads (3x3 conv + ReLU + 1x1 conv each)
// at those cells only, from weights the front graph carries as initializers.
// At a 64 x 64 head map that is most of the heads' work saved: they were about
// half the network's multiply-adds (models/box_synthetic.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "centerpose_track/core/heads.h"
#include "centerpose_track/core/model_description.h"
#include "centerpose_track/core/onnx_graph_info.h"
#include "centerpose_track/core/params.h"

namespace centerpose_track {

// The cells whose values the decoder may read: above these scores.
struct SparseCellThresholds {
  double centre = 0.3;  // CoreParams::vis_thresh
  double corner = 0.1;  // CoreParams::hm_hp_thresh
};
// The decoder's own thresholds (the cells it reads are above them).
inline SparseCellThresholds sparseCellThresholds(const CoreParams& p) { return {p.vis_thresh, p.hm_hp_thresh}; }

// Per head cell, row-major: what to evaluate there.
enum SparseCell : uint8_t { kCellNone = 0, kCellCorner = 1, kCellCentre = 2 };
using SparseCellMask = std::vector<uint8_t>;

class SparseHeads {
 public:
  // Initializer names in the front graph (docs/model_description.md).
  static const std::vector<std::string>& tensorNames();

  // Takes the weights from `graph` (read with tensorNames()) and checks their
  // shapes against the description: sparse head k's M hidden filters are rows
  // k*M.. of hidden.weight [K*M, C, 3, 3]; its c_k outputs are rows k*G.. of
  // out.weight [K*G, M], G >= every c_k. "" on success, else the problem.
  std::string load(const OnnxGraphInfo& graph, const ModelDescription& description);

  int featureChannels() const { return in_channels_; }
  bool empty() const { return names_.empty(); }

  // Marks in *mask (height x width cells, kept marks are not lowered) the cells
  // where any hm channel > centre (kCellCentre) or any hm_hp channel > corner
  // (kCellCorner). mirrored: `heads` are a mirrored pass's (flip_test.h), and
  // cell x of theirs is marked as width - 1 - x, so that one mask serves both.
  static void markCells(const Heads& heads, const SparseCellThresholds& thresholds, bool mirrored,
                        SparseCellMask* mask);

  // Adds every sparse head to *heads: at the marked cells the value the dense
  // head has (kCellCorner: hp_offset only), NaN elsewhere (never read).
  // features: 1 x C x H x W CV_32F, H x W = the heads' size; mirrored as above
  // (mask cell x is this pass's cell width - 1 - x).
  void evaluate(const cv::Mat& features, const SparseCellMask& mask, bool mirrored, Heads* heads) const;

 private:
  using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  std::vector<std::string> names_;
  std::vector<int> channels_;
  int hp_offset_index_ = -1;
  int in_channels_ = 0, mid_ = 0, group_ = 0;
  RowMatrix hidden_w_;       // K*M x C*9 (patch index c*9 + dy*3 + dx)
  Eigen::VectorXf hidden_b_;  // K*M
  RowMatrix out_w_;          // K*G x M
  Eigen::VectorXf out_b_;     // K*G
};

}  // namespace centerpose_track
