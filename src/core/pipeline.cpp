// The per-frame glue of the ROS-free tracker (ARCHITECTURE "data path", SPEC 4
// steps 1-8), timed per stage: OnnxNetwork -> Decoder -> Tracker -> PriorRenderer.
#include "centerpose_track/core/pipeline.h"

#include <algorithm>
#include <chrono>

#include "centerpose_track/core/decoder.h"
#include "centerpose_track/core/onnx_network.h"
#include "centerpose_track/core/prior_renderer.h"
#include "centerpose_track/core/tracker.h"

namespace centerpose_track {

struct Pipeline::Impl {
  PipelineConfig config;
  std::unique_ptr<OnnxNetwork> network;
  Decoder decoder;
  Tracker tracker;
  PriorRenderer renderer;
  std::string model_name;
  std::vector<std::string> class_names;
  std::vector<Detection> detections;
  std::vector<Track> output;
  PriorHeatmaps prior;
  bool has_prior = false;  // `prior` belongs to the previous frame
  int frames_since_reset = 0;  // CoreParams::priorOnFrame's k
  int prior_width = 0, prior_height = 0;

  explicit Impl(const PipelineConfig& c)
      : config(c), decoder(c.core), tracker(c.core), renderer(c.core) {}
};

Pipeline::Pipeline(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Pipeline::~Pipeline() = default;

std::unique_ptr<Pipeline> Pipeline::create(const PipelineConfig& config, std::string* error) {
  const std::string description = config.description_path.empty()
                                      ? OnnxNetwork::descriptionPathFor(config.model_path)
                                      : config.description_path;
  std::string why;
  OnnxNetworkOptions options;  // threads: the caller's cv::setNumThreads
  options.flip_test = config.flip_test;
  options.sparse_heads = config.sparse_heads;
  options.sparse_cells = sparseCellThresholds(config.core);
  std::unique_ptr<OnnxNetwork> network = OnnxNetwork::load(config.model_path, description, &why, options);
  if (!network) {
    if (error) *error = why;
    return nullptr;
  }
  PipelineConfig adapted = config;
  adapted.core = paramsForModel(config.core, network->description());
  auto impl = std::make_unique<Impl>(adapted);
  impl->model_name = network->description().name;
  const int num_classes = std::max(1, network->description().channels(head::kHm));
  const std::string& category = network->description().category;
  for (int c = 0; c < num_classes; ++c)
    impl->class_names.push_back(num_classes == 1 ? category : category + "_" + std::to_string(c));
  impl->network = std::move(network);
  return std::unique_ptr<Pipeline>(new Pipeline(std::move(impl)));
}

const std::vector<Track>& Pipeline::process(const cv::Mat& bgr, const CameraIntrinsics& camera,
                                            StageTimings* timings) {
  using Clock = std::chrono::steady_clock;
  auto ms = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  Impl& p = *impl_;
  // A new image size invalidates the previous frame and its prior.
  if (p.has_prior && (bgr.cols != p.prior_width || bgr.rows != p.prior_height)) reset();
  const Letterbox letterbox = p.network->letterboxFor(bgr.cols, bgr.rows);

  // SPEC 4.2: the network on this frame, conditioned on the previous frame's tracks.
  const Clock::time_point t0 = Clock::now();
  const bool prior_frame = p.config.core.priorOnFrame(p.frames_since_reset++);  // frame k since the reset
  const bool feed_prior = p.config.use_prior_heatmaps && p.has_prior && prior_frame;
  const Heads heads = p.network->infer(bgr, feed_prior ? &p.prior : nullptr);
  const Clock::time_point t1 = Clock::now();
  p.detections = p.decoder.decode(heads, letterbox);
  const Clock::time_point t2 = Clock::now();
  // SPEC 4.3-4.8: associate, filter, PnP.
  const std::vector<Track>& tracks = p.tracker.step(p.detections, camera, letterbox);
  const Clock::time_point t3 = Clock::now();
  // SPEC 4.1 / 5, for the next frame: the prior heatmaps of every live track.
  if (p.config.use_prior_heatmaps && p.network->isTracking()) {
    p.renderer.render(tracks, letterbox, &p.prior);
    p.has_prior = true;
    p.prior_width = bgr.cols, p.prior_height = bgr.rows;
  }
  const Clock::time_point t4 = Clock::now();

  p.output.clear();
  for (const Track& t : tracks)
    if (t.output) p.output.push_back(t);
  std::sort(p.output.begin(), p.output.end(), [](const Track& a, const Track& b) { return a.id < b.id; });
  if (timings) {
    timings->network_ms = ms(t0, t1);
    timings->decode_ms = ms(t1, t2);
    timings->track_ms = ms(t2, t3);
    timings->prior_ms = ms(t3, t4);
    timings->total_ms = ms(t0, Clock::now());
  }
  return p.output;
}

void Pipeline::reset() {
  impl_->tracker.reset();
  impl_->network->reset();
  impl_->has_prior = false;
  impl_->frames_since_reset = 0;
  impl_->output.clear();
  impl_->detections.clear();
}

const std::string& Pipeline::modelName() const { return impl_->model_name; }
cv::Size Pipeline::inputPx() const { return impl_->network->inputPx(); }
bool Pipeline::usesSparseHeads() const { return impl_->network->usesSparseHeads(); }
const std::vector<std::string>& Pipeline::classNames() const { return impl_->class_names; }
const std::vector<Detection>& Pipeline::lastDetections() const { return impl_->detections; }

}  // namespace centerpose_track
