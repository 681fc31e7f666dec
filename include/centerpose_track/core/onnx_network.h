// The CenterPose / CenterPoseTrack network on OpenCV DNN (SPEC section 1): loads
// an ONNX model with its description (docs/model_description.md), checks one
// against the other, and turns a frame (+ the tracklet prior, paper sec. III-A)
// into Heads.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>

#include "centerpose_track/core/flip_test.h"
#include "centerpose_track/core/heads.h"
#include "centerpose_track/core/letterbox.h"
#include "centerpose_track/core/model_description.h"
#include "centerpose_track/core/preprocess.h"
#include "centerpose_track/core/prior_renderer.h"
#include "centerpose_track/core/sparse_heads.h"

namespace centerpose_track {

struct OnnxNetworkOptions {
  // cv::setNumThreads at load (it is process-wide: it also sets the threads of
  // every other OpenCV call). <= 0 leaves OpenCV's current setting.
  int num_threads = 0;
  // Test-time flip (flip_test.h; not in the paper).
  FlipTest flip_test = FlipTest::kOff;
  // With a description that names a front graph: run it and evaluate the other
  // heads only at the cells above these thresholds (sparse_heads.h; the same
  // values there as the whole graph). false: the whole graph, every cell.
  bool sparse_heads = true;
  SparseCellThresholds sparse_cells;
};

struct InferenceStats {
  double preprocess_ms = 0.0;  // letterbox + normalise
  double forward_ms = 0.0;     // cv::dnn forward (with the flip test: both passes; side by side with kAverage)
  double copy_ms = 0.0;        // outputs -> Heads (+ sigmoid, NaN scrub, sparse heads)
  int nonfinite_count = 0;     // NaN / Inf values replaced in the outputs
};

// Blobs as the network takes them, all 1 x C x H x W CV_32F. pre_* are used only
// by centerpose_track models; an empty pre_hm / pre_hm_hp means zeros.
struct NetworkInputs {
  cv::Mat image;      // C = 3, normalised
  cv::Mat pre_img;    // C = 3, normalised (empty: the image itself)
  cv::Mat pre_hm;     // C = 1, 0..1
  cv::Mat pre_hm_hp;  // C = 8, 0..1
};

// Replaces NaN / +-Inf by `replacement`; returns how many there were.
int scrubNonFinite(float* data, size_t count, float replacement = 0.0f);
int scrubNonFinite(HeadTensor* tensor, float replacement = 0.0f);
// Logistic sigmoid in place.
void sigmoidInPlace(HeadTensor* tensor);

// Not thread-safe (it keeps the previous frame): one instance per image stream.
class OnnxNetwork {
 public:
  // Loads and checks a model. On failure returns nullptr and sets *error to
  // "<file>: <what was expected> <what was found>". Checks: both files readable;
  // the description valid; the ONNX graph's inputs are exactly the description's,
  // each 1 x C x H x W; every listed head is a graph output; one forward pass on
  // zeros gives each head as 1 x C x H/stride x W/stride. With sparse heads, the
  // front graph is checked the same way (hm, hm_hp and features as its outputs,
  // the weights' shapes against the description) and runs instead.
  static std::unique_ptr<OnnxNetwork> load(const std::string& onnx_path, const std::string& description_path,
                                           std::string* error, const OnnxNetworkOptions& options = {});
  // The description beside a model: "<dir>/<stem>.yaml" for "<dir>/<stem>.onnx".
  static std::string descriptionPathFor(const std::string& onnx_path);

  // One frame (8-bit BGR, any size). For centerpose_track models pre_img is the
  // previous frame given to infer() (this frame on the first call and after
  // reset()), pre_hm / pre_hm_hp come from `prior` (nullptr: zeros; sizes must be
  // 1 / 8 x H x W). Plain centerpose models ignore `prior`. hm / hm_hp come out as
  // probabilities; NaN / Inf outputs become 0 (counted in stats). Throws
  // std::invalid_argument on a bad image or prior, std::runtime_error if OpenCV fails.
  Heads infer(const cv::Mat& image_bgr, const PriorHeatmaps* prior = nullptr, InferenceStats* stats = nullptr);
  // The network on ready blobs (no preprocessing, no pre_img bookkeeping).
  Heads forward(const NetworkInputs& inputs, InferenceStats* stats = nullptr);
  // Forgets the previous frame (a new sequence starts).
  void reset() {
    has_previous_ = false;
    passes_ = 0;
  }

  const InferenceStats& lastStats() const { return last_stats_; }
  const ModelDescription& description() const { return description_; }
  bool isTracking() const { return description_.isTracking(); }
  FlipTest flipTest() const { return flip_test_; }
  // True when the front graph and the sparse heads run (OnnxNetworkOptions).
  bool usesSparseHeads() const { return !sparse_.empty(); }
  cv::Size inputPx() const { return preprocessor_.inputPx(); }
  // The letterbox infer() applies to a frame of this size (decoder, renderer).
  Letterbox letterboxFor(int image_width, int image_height) const {
    return preprocessor_.letterboxFor(image_width, image_height);
  }
  // The preprocessed blob of the last infer() (what pre_img will be next frame).
  const cv::Mat& lastInputBlob() const { return current_blob_; }

 private:
  OnnxNetwork() = default;
  // Runs the net (mirrored, or twice, as the flip test says); on failure throws
  // std::runtime_error with the model's name.
  Heads runNet(const NetworkInputs& inputs, InferenceStats* stats);
  // One pass of `net`; safe to run on net_ and mirror_net_ at the same time.
  // With sparse heads, *features (when given) gets the front graph's feature map
  // and the heads are hm and hm_hp only; otherwise *features is left alone.
  Heads runNetOnce(cv::dnn::Net& net, const NetworkInputs& inputs, InferenceStats* stats,
                   cv::Mat* features = nullptr) const;
  // With sparse heads, adds them to one pass's heads; with `mirrored` (the
  // mirrored pass of kAverage), to both at one set of cells: where either pass's
  // heatmaps pass the thresholds, which holds wherever their average does.
  // Does nothing with the whole graph.
  void addSparseHeads(Heads* heads, const cv::Mat& features, Heads* mirrored = nullptr,
                      const cv::Mat& mirrored_features = cv::Mat());
  // Throws std::invalid_argument naming the input whose blob has the wrong shape.
  void checkInputs(const NetworkInputs& inputs) const;

  ModelDescription description_;
  std::string onnx_path_;
  cv::dnn::Net net_;
  cv::dnn::Net mirror_net_;  // kAverage only: a second copy, so the two passes run side by side
  Preprocessor preprocessor_;
  std::vector<std::pair<std::string, int>> outputs_;  // requested, with channels: the description's (sparse: the front's)
  std::vector<std::string> output_names_;              // the same names, for forward()
  SparseHeads sparse_;                     // empty: the whole graph runs
  SparseCellThresholds sparse_cells_;
  SparseCellMask cell_mask_;
  cv::Mat current_blob_, previous_blob_;
  cv::Mat zeros_pre_hm_, zeros_pre_hm_hp_;
  bool has_previous_ = false;
  FlipTest flip_test_ = FlipTest::kOff;
  long passes_ = 0;  // kAlternate: passes since reset(); the odd ones are mirrored
  std::array<float, 3> image_pad_{{0.f, 0.f, 0.f}};  // a black pixel, normalised
  NetworkInputs mirrored_inputs_;                      // the mirrored pass's blobs
  InferenceStats last_stats_;
};

}  // namespace centerpose_track
