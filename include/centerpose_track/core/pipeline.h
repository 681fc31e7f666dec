// Pipeline: the per-frame glue of the ROS-free tracker (ARCHITECTURE "data path",
// SPEC 4 steps 1-8): network (with the previous frame's prior heatmaps) ->
// Decoder -> Tracker -> PriorRenderer, timed per stage. The nodelet, the
// evaluation tool and the benchmarks all run frames through this one class.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "centerpose_track/core/camera.h"
#include "centerpose_track/core/detection.h"
#include "centerpose_track/core/flip_test.h"
#include "centerpose_track/core/params.h"
#include "centerpose_track/core/track.h"

namespace centerpose_track {

struct PipelineConfig {
  std::string model_path;        // ONNX file
  std::string description_path;  // the model's description file (.yaml)
  CoreParams core;
  // Feed the rendered prior heatmaps of the current tracks to the network
  // (CenterPoseTrack). false = frame-by-frame network, tracking still on.
  bool use_prior_heatmaps = true;
  // Test-time flip (flip_test.h, OnnxNetworkOptions; not in the paper):
  // alternate is free and improves the tracked boxes (models/box_synthetic.md).
  FlipTest flip_test = FlipTest::kAlternate;
  // Sparse heads (sparse_heads.h) when the model has a front graph: the same
  // values at the cells the decoder reads, for less network time.
  bool sparse_heads = true;
};

// Wall-clock milliseconds of each stage of one process() call.
struct StageTimings {
  double network_ms = 0.0;  // preprocess (letterbox, normalise) + inference
  double decode_ms = 0.0;
  double track_ms = 0.0;
  double prior_ms = 0.0;    // render the prior heatmaps for the next frame
  double total_ms = 0.0;
};

class Pipeline {
 public:
  // Loads and checks the model; nullptr with *error naming the file and what
  // was expected when it is missing, unreadable or of the wrong shape.
  static std::unique_ptr<Pipeline> create(const PipelineConfig& config, std::string* error);
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  // One frame (8-bit BGR, any size; `camera` of the same size). Returns the
  // tracks that pass the output gate (Track::output), ordered by id; the
  // reference stays valid until the next process() or reset().
  const std::vector<Track>& process(const cv::Mat& bgr, const CameraIntrinsics& camera,
                                    StageTimings* timings = nullptr);
  // Forgets every track and the previous frame (a new sequence starts).
  void reset();

  // The model's name (its description file's name without extension).
  const std::string& modelName() const;
  // True when the network runs its front graph and the sparse heads.
  bool usesSparseHeads() const;
  // The network input width x height, px (from the model description).
  cv::Size inputPx() const;
  // Category names by class id (from the model description).
  const std::vector<std::string>& classNames() const;
  // The detections of the last processed frame (before tracking).
  const std::vector<Detection>& lastDetections() const;

  struct Impl;

 private:
  explicit Pipeline(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace centerpose_track
