// The runs of the paper's Table I (ablation) and Table II (initialisation),
// paper sec. IV-C/IV-D: network -> Decoder -> Tracker -> PriorRenderer per frame,
// scored by the Objectron evaluator (SPEC 7). Tables are formatted in
// evaluation_tables.cpp.
#include "centerpose_track/eval/evaluation_runner.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <utility>

#include <opencv2/imgcodecs.hpp>

namespace centerpose_track {

namespace {

constexpr double kDegToRad = M_PI / 180.0;
// Decorrelates the simulated single-shot detector's noise from the main stream.
constexpr uint32_t kDetectorSeedOffset = 0x9E3779B9u;

// ---------------------------------------------------------------------------
// Networks
// ---------------------------------------------------------------------------

// HeadEncoder + noise: a function of the ground truth only, so the prior
// heatmaps cannot change its output.
class SimulatedEvalNetwork : public EvalNetwork {
 public:
  explicit SimulatedEvalNetwork(const EvaluationOptions& options)
      : options_(options), network_(options.sim), detector_(options.sim) {}

  bool beginSequence(const Sequence& sequence, const std::string&, uint32_t seed, std::string* error) override {
    if (!sequence.camera.isValid()) {
      if (error) *error = "sequence " + sequence.name + ": invalid camera";
      return false;
    }
    sequence_ = &sequence;
    network_.reseed(seed);
    detector_.reseed(seed + kDetectorSeedOffset);
    letterbox_ = Letterbox(sequence.camera.width, sequence.camera.height, options_.sim_input_size, 4);
    return true;
  }
  Letterbox letterbox() const override { return letterbox_; }

  bool infer(int k, const PriorHeatmaps*, Heads* heads, std::string* error) override {
    return run(network_, k, heads, error);
  }
  bool inferDetector(int k, Heads* heads, std::string* error) override { return run(detector_, k, heads, error); }
  bool usesPrior() const override { return false; }
  std::string describe() const override { return "simulated (HeadEncoder targets + seeded noise)"; }

 private:
  bool run(SimulatedNetwork& network, int k, Heads* heads, std::string* error) {
    if (!sequence_ || k < 0 || k >= int(sequence_->frames.size())) {
      if (error) *error = "frame " + std::to_string(k) + " out of range";
      return false;
    }
    const std::vector<EncoderObject> objects = frameEncoderObjects(*sequence_, sequence_->frames[k]);
    // The tracking heads need the previous frame's annotation.
    std::vector<EncoderObject> previous;
    if (k > 0) previous = frameEncoderObjects(*sequence_, sequence_->frames[k - 1]);
    network.infer(objects, letterbox_, k > 0 ? &previous : nullptr, heads);
    return true;
  }

  EvaluationOptions options_;
  SimulatedNetwork network_, detector_;
  const Sequence* sequence_ = nullptr;
  Letterbox letterbox_;
};

// An ONNX model on the sequence's images; the prior goes into the network.
class OnnxEvalNetwork : public EvalNetwork {
 public:
  OnnxEvalNetwork(std::unique_ptr<OnnxNetwork> network, const EvaluationOptions& options)
      : network_(std::move(network)), options_(options) {}

  bool beginSequence(const Sequence& sequence, const std::string& folder, uint32_t, std::string* error) override {
    // The same sequence again (benchmark passes): its preloaded images stay.
    const bool same = sequence_ == &sequence && folder_ == folder && !images_.empty();
    sequence_ = &sequence;
    folder_ = folder;
    network_->reset();
    letterbox_ = network_->letterboxFor(sequence.camera.width, sequence.camera.height);
    cached_index_ = -1;
    if (same) return true;
    images_.clear();
    if (options_.preload_images) {
      const int n = options_.max_frames >= 0 ? std::min<int>(options_.max_frames, sequence.frames.size())
                                             : int(sequence.frames.size());
      for (int k = 0; k < n; ++k) {
        cv::Mat image;
        if (!read(k, &image, error)) return false;
        images_.push_back(image);
      }
    }
    return true;
  }
  Letterbox letterbox() const override { return letterbox_; }

  bool infer(int k, const PriorHeatmaps* prior, Heads* heads, std::string* error) override {
    const cv::Mat* image = imageOf(k, error);
    if (!image) return false;
    try {
      *heads = network_->infer(*image, prior, &stats_);
    } catch (const std::exception& e) {
      if (error) *error = e.what();
      return false;
    }
    return true;
  }
  bool inferDetector(int k, Heads* heads, std::string* error) override { return infer(k, nullptr, heads, error); }
  bool usesPrior() const override { return network_->isTracking(); }
  std::string describe() const override {
    return "ONNX model " + network_->description().name +
           (network_->isTracking() ? " (CenterPoseTrack inputs)" : " (CenterPose, no prior inputs)");
  }
  InferenceStats lastStats() const override { return stats_; }
  CoreParams paramsFor(const CoreParams& params) const override {
    return paramsForModel(params, network_->description());
  }

 private:
  bool read(int k, cv::Mat* image, std::string* error) const {
    const std::string path = folder_ + "/" + sequence_->frames[k].image;
    *image = cv::imread(path, cv::IMREAD_COLOR);
    if (image->empty()) {
      if (error) *error = "cannot read image " + path;
      return false;
    }
    if (image->cols != sequence_->camera.width || image->rows != sequence_->camera.height) {
      if (error)
        *error = path + ": image is " + std::to_string(image->cols) + "x" + std::to_string(image->rows) +
                 ", the annotation says " + std::to_string(sequence_->camera.width) + "x" +
                 std::to_string(sequence_->camera.height);
      return false;
    }
    return true;
  }
  const cv::Mat* imageOf(int k, std::string* error) {
    if (!sequence_ || k < 0 || k >= int(sequence_->frames.size())) {
      if (error) *error = "frame " + std::to_string(k) + " out of range";
      return nullptr;
    }
    if (k < int(images_.size())) return &images_[k];
    // The detector and the tracker look at the same frame: read it once.
    if (k != cached_index_) {
      if (!read(k, &cached_, error)) return nullptr;
      cached_index_ = k;
    }
    return &cached_;
  }

  std::unique_ptr<OnnxNetwork> network_;
  EvaluationOptions options_;
  const Sequence* sequence_ = nullptr;
  std::string folder_;
  Letterbox letterbox_;
  std::vector<cv::Mat> images_;
  cv::Mat cached_;
  int cached_index_ = -1;
  InferenceStats stats_;
};

// Relative units (height 1) of a metric pose and size.
TrackInit relativeInit(const Eigen::Isometry3d& T_camera_object_m, const Eigen::Vector3d& dimensions_m) {
  TrackInit init;
  const double height_m = dimensions_m.y();
  init.T_camera_object = T_camera_object_m;
  init.T_camera_object.translation() /= height_m;
  init.dimensions_rel = dimensions_m / height_m;
  return init;
}

bool toPrediction(int track_id, double score, const CuboidPose& pose, const Eigen::Vector3d& dimensions_rel,
                  const CameraIntrinsics& camera, EvalPrediction* prediction) {
  if (!pose.valid) return false;
  prediction->track_id = track_id;
  prediction->score = score;
  prediction->T_camera_object = pose.T_camera_object;
  prediction->dimensions_rel = dimensions_rel;
  return projectCuboid(camera, pose.T_camera_object, dimensions_rel, &prediction->keypoints_px);
}

// The per-frame CSV's SelfAssessment: the confidence model's inputs and the
// corner std (hits -1 frame by frame).
SelfAssessment selfAssessment(const ConfidenceInputs& in, const CornerArray& corner_sigma_px,
                              const Eigen::Vector4d& box_px, bool tracked) {
  SelfAssessment q;
  q.detection_score = in.score;
  q.dimension_sigma_rel = in.shape_sigma_rel;
  q.reprojection_error_rel = in.fit_error_rel;
  q.hits = tracked ? in.hits : -1;
  double sum_px = 0.0;
  for (const Eigen::Vector2d& s : corner_sigma_px) sum_px += s.norm();
  q.corner_sigma_rel = sum_px / double(corner_sigma_px.size()) / boxDiagonalPx(box_px);
  return q;
}

int framesOf(const Sequence& sequence, const EvaluationOptions& options) {
  return options.max_frames >= 0 ? std::min<int>(options.max_frames, sequence.frames.size())
                                 : int(sequence.frames.size());
}

}  // namespace

// ---------------------------------------------------------------------------

std::vector<RunSpec> tableOneRuns() {
  return {{"frame_by_frame", "CenterPose (frame by frame)", TrackingMode::kFrameByFrame, InitMode::kNone},
          {"filtering", "CenterPose w/ filtering", TrackingMode::kFiltering, InitMode::kNone},
          {"prior_no_filter", "CenterPoseTrack w/o filtering", TrackingMode::kPriorNoFilter, InitMode::kNone},
          {"full", "CenterPoseTrack", TrackingMode::kFull, InitMode::kNone}};
}

std::vector<RunSpec> tableTwoRuns() {
  return {{"init_gt", "GT", TrackingMode::kFull, InitMode::kGroundTruth},
          {"init_noisy_gt", "Noisy GT", TrackingMode::kFull, InitMode::kNoisyGroundTruth},
          {"init_detection", "CenterPose (first frame)", TrackingMode::kFull, InitMode::kFirstFrameDetection},
          {"init_none", "None", TrackingMode::kFull, InitMode::kNone}};
}

std::unique_ptr<EvalNetwork> makeEvalNetwork(const EvaluationOptions& options, std::string* error) {
  if (options.network == "simulated") return std::make_unique<SimulatedEvalNetwork>(options);
  if (options.network != "onnx") {
    if (error) *error = "network must be simulated or onnx, not " + options.network;
    return nullptr;
  }
  const std::string description = options.description_path.empty()
                                      ? OnnxNetwork::descriptionPathFor(options.model_path)
                                      : options.description_path;
  OnnxNetworkOptions onnx_options;
  onnx_options.num_threads = options.num_threads;
  onnx_options.flip_test = options.flip_test;
  onnx_options.sparse_heads = options.sparse_heads;
  onnx_options.sparse_cells = sparseCellThresholds(options.core);
  std::unique_ptr<OnnxNetwork> network = OnnxNetwork::load(options.model_path, description, error, onnx_options);
  if (!network) return nullptr;
  return std::make_unique<OnnxEvalNetwork>(std::move(network), options);
}

std::vector<EvalGroundTruth> frameGroundTruths(const Sequence& sequence, const SequenceFrame& frame,
                                               double min_visible) {
  std::vector<EvalGroundTruth> truths;
  for (const FrameObject& o : frame.objects) {
    const SequenceObject* object = sequence.object(o.id);
    if (!object || o.visible_fraction < min_visible) continue;
    EvalGroundTruth gt;
    gt.id = o.id;
    gt.T_camera_object = o.T_camera_object;
    gt.dimensions_m = object->dimensions_m;
    gt.keypoints_px = o.keypoints_px;
    gt.symmetry = object->symmetry;
    truths.push_back(gt);
  }
  return truths;
}

std::vector<EncoderObject> frameEncoderObjects(const Sequence& sequence, const SequenceFrame& frame) {
  std::vector<EncoderObject> objects;
  for (const FrameObject& o : frame.objects) {
    // As the training data builds them: an id missing from the sequence's
    // objects gets unit dimensions rather than being dropped.
    const SequenceObject* object = sequence.object(o.id);
    EncoderObject e;
    e.id = o.id;
    e.class_id = 0;
    e.keypoints_px = o.keypoints_px;
    e.dimensions_m = object ? object->dimensions_m : Eigen::Vector3d(1, 1, 1);
    e.visible_fraction = o.visible_fraction;
    objects.push_back(e);
  }
  return objects;
}

std::vector<TrackInit> groundTruthInits(const Sequence& sequence, const SequenceFrame& frame, double min_visible,
                                        const NoisyInitOptions* noise, std::mt19937* rng) {
  std::vector<TrackInit> inits;
  std::normal_distribution<double> n01(0.0, 1.0);
  for (const EvalGroundTruth& gt : frameGroundTruths(sequence, frame, min_visible)) {
    Eigen::Isometry3d T = gt.T_camera_object;
    Eigen::Vector3d dimensions_m = gt.dimensions_m;
    if (noise && rng) {
      Eigen::Vector3d axis(n01(*rng), n01(*rng), n01(*rng));
      if (axis.norm() < 1e-9) axis = Eigen::Vector3d::UnitY();
      const double angle_rad = noise->sigma_rot_deg * kDegToRad * n01(*rng);
      T.linear() = T.linear() * Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
      T.translation() += noise->sigma_trans_m * Eigen::Vector3d(n01(*rng), n01(*rng), n01(*rng));
      // A size factor below 0.2 would be a degenerate box, not an init error.
      for (int a = 0; a < 3; ++a) dimensions_m[a] *= std::max(0.2, 1.0 + noise->sigma_scale * n01(*rng));
    }
    if (T.translation().z() <= 0.0) continue;
    TrackInit init = relativeInit(T, dimensions_m);
    init.score = 1.0;
    init.corner_sigma_px = noise ? noise->corner_sigma_px : 1.0;
    if (noise) init.dimensions_sigma = Eigen::Vector3d::Constant(std::max(noise->sigma_scale, 0.01));
    inits.push_back(init);
  }
  return inits;
}

std::vector<TrackInit> detectionInits(const std::vector<Detection>& detections, const CameraIntrinsics& camera,
                                      const Letterbox& letterbox, const CoreParams& core) {
  std::vector<TrackInit> inits;
  for (const Detection& d : detections) {
    if (d.score <= core.new_thresh) continue;
    TrackInit init;
    const CuboidPose pose = solveDetection(d, camera, letterbox, core, &init.dimensions_rel, &init.dimensions_sigma);
    if (!pose.valid) continue;
    init.class_id = d.class_id;
    init.T_camera_object = pose.T_camera_object;
    init.score = d.score;
    double sum = 0.0;
    int n = 0;
    for (const Eigen::Vector2d& s : d.corner_sigma_px)
      if (s.allFinite()) sum += s.norm() / std::sqrt(2.0), ++n;
    init.corner_sigma_px = n > 0 ? sum / n : 1.0;
    inits.push_back(init);
  }
  return inits;
}

std::vector<EvalPrediction> detectionPredictions(const std::vector<Detection>& detections,
                                                 const CameraIntrinsics& camera, const Letterbox& letterbox,
                                                 const CoreParams& core) {
  std::vector<EvalPrediction> out;
  for (const Detection& d : detections) {
    EvalPrediction p;
    Eigen::Vector3d dimensions_rel, dimensions_sigma;
    const CuboidPose pose = solveDetection(d, camera, letterbox, core, &dimensions_rel, &dimensions_sigma);
    // Ranked as the tracker ranks its tracks (Track::confidence), as one view.
    const ConfidenceInputs in = confidenceInputs(d.score, dimensions_rel, dimensions_sigma, pose, d.box_px, 1);
    if (!toPrediction(-1, boxConfidence(in, core.confidence), pose, dimensions_rel, camera, &p)) continue;
    p.quality = selfAssessment(in, d.corner_sigma_px, d.box_px, false);
    out.push_back(p);
  }
  return out;
}

std::vector<EvalPrediction> trackPredictions(const std::vector<Track>& tracks, const CameraIntrinsics& camera) {
  std::vector<EvalPrediction> out;
  for (const Track& t : tracks) {
    EvalPrediction p;
    if (!t.output || !toPrediction(t.id, t.confidence, t.pose, t.dimensions_rel, camera, &p)) continue;
    p.quality = selfAssessment(confidenceInputs(t.score, t.dimensions_rel, t.dimensions_sigma, t.pose, t.box_px, t.hits),
                               t.corner_sigma_px, t.box_px, true);
    out.push_back(p);
  }
  return out;
}

bool runSequence(const RunSpec& run, const Sequence& sequence, const std::string& folder, uint32_t seed,
                 const EvaluationOptions& options, EvalNetwork* network, ObjectronEvaluator* evaluator,
                 std::string* error) {
  if (!network->beginSequence(sequence, folder, seed, error)) return false;
  evaluator->beginSequence();
  const CameraIntrinsics& camera = sequence.camera;
  const Letterbox letterbox = network->letterbox();

  CoreParams core = network->paramsFor(options.core);
  if (run.mode == TrackingMode::kPriorNoFilter) core.use_kalman_filter = core.use_dimension_filter = false;
  const bool frame_by_frame = run.mode == TrackingMode::kFrameByFrame;
  const bool feed_prior = run.mode == TrackingMode::kPriorNoFilter || run.mode == TrackingMode::kFull;
  const Decoder decoder(core);
  Tracker tracker(core);
  const PriorRenderer renderer(core);
  PriorHeatmaps prior;
  bool has_prior = false;
  Heads heads;
  const int num_frames = framesOf(sequence, options);

  // Table II: the tracks before frame 0 (and their prior for frame 0).
  if (!frame_by_frame && num_frames > 0 && run.init != InitMode::kNone) {
    std::vector<TrackInit> inits;
    if (run.init == InitMode::kFirstFrameDetection) {
      if (!network->inferDetector(0, &heads, error)) return false;
      inits = detectionInits(decoder.decode(heads, letterbox), camera, letterbox, core);
    } else {
      std::mt19937 rng(options.noisy_init.seed + seed);
      const bool noisy = run.init == InitMode::kNoisyGroundTruth;
      inits = groundTruthInits(sequence, sequence.frames[0], options.min_visible,
                               noisy ? &options.noisy_init : nullptr, &rng);
    }
    tracker.initialise(inits, camera, letterbox);
    if (feed_prior) {
      renderer.render(tracker.tracks(), letterbox, &prior);
      has_prior = true;
    }
  }

  for (int k = 0; k < num_frames; ++k) {
    const SequenceFrame& frame = sequence.frames[k];
    // SPEC 4.1-4.2: the network on this frame, conditioned on the last tracks.
    const bool with_prior = feed_prior && has_prior && core.priorOnFrame(k);
    if (!network->infer(k, with_prior ? &prior : nullptr, &heads, error)) return false;
    const std::vector<Detection> detections = decoder.decode(heads, letterbox);
    std::vector<EvalPrediction> predictions;
    if (frame_by_frame) {
      predictions = detectionPredictions(detections, camera, letterbox, core);
    } else {
      // SPEC 4.3-4.8, then SPEC 5 for the next frame.
      const std::vector<Track>& tracks = tracker.step(detections, camera, letterbox);
      predictions = trackPredictions(tracks, camera);
      if (feed_prior) {
        renderer.render(tracks, letterbox, &prior);
        has_prior = true;
      }
    }
    evaluator->addFrame(predictions, frameGroundTruths(sequence, frame, options.min_visible), camera,
                        frame.T_world_camera);
  }
  return true;
}

bool runEvaluation(const std::vector<Sequence>& sequences, const std::vector<std::string>& folders,
                   const EvaluationOptions& options, const std::vector<RunSpec>& table1_runs,
                   const std::vector<RunSpec>& table2_runs, EvaluationResult* result, std::string* error) {
  std::unique_ptr<EvalNetwork> network = makeEvalNetwork(options, error);
  if (!network) return false;
  *result = EvaluationResult();
  result->network = network->describe();
  result->prior_used = network->usesPrior();
  result->num_sequences = int(sequences.size());
  for (const Sequence& s : sequences) result->num_frames += framesOf(s, options);

  std::map<std::pair<TrackingMode, InitMode>, RunResult> done;
  auto evaluate = [&](const RunSpec& run, RunResult* out) -> bool {
    const auto key = std::make_pair(run.mode, run.init);
    auto it = done.find(key);
    if (it == done.end()) {
      ObjectronEvaluator evaluator(options.eval);
      RunResult r;
      size_t written = 0;
      for (size_t i = 0; i < sequences.size(); ++i) {
        const std::string folder = i < folders.size() ? folders[i] : std::string();
        std::string why;
        if (!runSequence(run, sequences[i], folder, options.sim_seed + uint32_t(i), options, network.get(),
                         &evaluator, &why)) {
          if (error) *error = run.key + " on " + sequences[i].name + ": " + why;
          return false;
        }
        for (; written < evaluator.records().size(); ++written) r.record_sequences.push_back(sequences[i].name);
      }
      r.records = evaluator.records();
      r.report = evaluator.report();
      it = done.emplace(key, std::move(r)).first;
    }
    *out = it->second;
    out->run = run;
    return true;
  };
  for (const RunSpec& run : table1_runs) {
    result->table1.emplace_back();
    if (!evaluate(run, &result->table1.back())) return false;
  }
  for (const RunSpec& run : table2_runs) {
    result->table2.emplace_back();
    if (!evaluate(run, &result->table2.back())) return false;
  }

  result->notes.push_back("Network: " + result->network + "; " + std::to_string(result->num_sequences) +
                          " sequences, " + std::to_string(result->num_frames) + " frames per row.");
  if (options.network == "simulated") {
    const SimulatedNetworkOptions& sim = options.sim;
    char text[400];
    std::snprintf(text, sizeof(text),
                  "Simulated noise: displacement corners %g px (%s), heatmap corners %g px, dimensions %g, "
                  "tracking %g px; object miss p = %g, heatmap corner miss p = %g, false peak p = %g per frame; "
                  "input %d px; seed %u + sequence index.",
                  sim.displacement_sigma_px, sim.distribution == NoiseDistribution::kLaplace ? "Laplace" : "Gaussian",
                  sim.heatmap_sigma_px, sim.dimension_sigma, sim.tracking_sigma_px, sim.miss_probability,
                  sim.heatmap_corner_miss_probability, sim.false_peak_probability, options.sim_input_size,
                  options.sim_seed);
    result->notes.push_back(text);
  }
  if (!table2_runs.empty()) {
    char text[200];
    std::snprintf(text, sizeof(text),
                  "Noisy GT init: size x (1 + N(0, %g)) per axis, rotation N(0, %g deg) about a random axis, "
                  "translation N(0, %g m) per axis.",
                  options.noisy_init.sigma_scale, options.noisy_init.sigma_rot_deg, options.noisy_init.sigma_trans_m);
    result->notes.push_back(text);
  }
  if (!result->prior_used)
    result->notes.push_back(
        "This network ignores the prior heatmaps: \"w/ filtering\" equals the full tracker, \"w/o filtering\" "
        "measures the tracker with both filters off, and an initialisation acts through the tracker's state only.");
  else
    result->notes.push_back(
        "Prior heatmaps: rendered from the previous step's tracks for CenterPoseTrack rows; zeros for frame by "
        "frame and \"w/ filtering\".");
  result->notes.push_back(options.eval.metric_scale == MetricScale::kGroundPlane
                              ? "Metric scale: each prediction stands on the ground plane (Objectron's "
                                "ground-plane rescaling; the truth's height where its bottom is above the horizon)."
                              : "Metric scale: each prediction at the height of the ground truth it is compared with.");
  result->notes.push_back(
      "Frame by frame: PnP per detection; tracker rows: the tracks that pass the output gate. 2D error: mean "
      "corner distance in normalised image coordinates; consistency: mean world-frame 3D IoU between a track's "
      "boxes at most 5 frames apart; jitter: world-frame pose change per frame.");
  addSceneIntervals(options.bootstrap, options.eval.iou_threshold, result);
  return true;
}

}  // namespace centerpose_track
