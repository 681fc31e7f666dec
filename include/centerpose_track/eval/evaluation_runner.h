// The evaluation behind the paper's Table I (ablation: frame-by-frame decoding,
// "w/ filtering", "w/o filtering", full tracker) and Table II (track
// initialisation), paper sec. IV-B..IV-D and SPEC 7: runs the network, decoder,
// tracker and prior renderer over annotated sequences and scores every run.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "centerpose_track/core/decoder.h"
#include "centerpose_track/core/heads.h"
#include "centerpose_track/core/letterbox.h"
#include "centerpose_track/core/onnx_network.h"
#include "centerpose_track/core/params.h"
#include "centerpose_track/core/prior_renderer.h"
#include "centerpose_track/core/simulated_network.h"
#include "centerpose_track/core/tracker.h"
#include "centerpose_track/eval/bootstrap.h"
#include "centerpose_track/eval/metrics.h"
#include "centerpose_track/io/sequence.h"

namespace centerpose_track {

// Table I rows.
enum class TrackingMode {
  kFrameByFrame,   // CenterPose: decode + PnP per detection, zero prior heatmaps
  kFiltering,      // "w/ filtering": tracker (Kalman + dimension filters), zero priors
  kPriorNoFilter,  // "w/o filtering": prior heatmaps, both filters off
  kFull,           // CenterPoseTrack: prior heatmaps + both filters
};

// Table II rows: the tracks given before frame 0.
enum class InitMode {
  kNone,                 // the tracker starts from its own detections
  kGroundTruth,          // frame 0's ground-truth poses and sizes
  kNoisyGroundTruth,     // the same with noise (NoisyInitOptions)
  kFirstFrameDetection,  // the single-shot detector (zero priors) on frame 0
};

struct RunSpec {
  std::string key;    // the per-frame CSV's method column, e.g. "frame_by_frame"
  std::string label;  // the table row
  TrackingMode mode = TrackingMode::kFull;
  InitMode init = InitMode::kNone;
};

// frame_by_frame, filtering, prior_no_filter, full.
std::vector<RunSpec> tableOneRuns();
// init_none, init_gt, init_noisy_gt, init_detection (all TrackingMode::kFull).
std::vector<RunSpec> tableTwoRuns();

// Noise of the "noisy ground truth" initialisation (paper IV-D, after CAPTRA):
// per object a rotation about a random axis by N(0, sigma_rot), a translation
// N(0, sigma_trans) per axis and a size factor 1 + N(0, sigma_scale) per axis.
struct NoisyInitOptions {
  double sigma_scale = 0.2;
  double sigma_rot_deg = 5.0;
  double sigma_trans_m = 0.03;
  uint32_t seed = 7;  // sequence i draws from seed + sim_seed + i
  // Corner std (px) the tracker is told the noisy init has. Above ~5 px the
  // corner confidence (SPEC 4.7) keeps the init out of the output until a
  // detection corrects it.
  double corner_sigma_px = 3.0;
};

struct EvaluationOptions {
  std::string network = "simulated";  // "simulated" or "onnx"
  std::string model_path;             // onnx
  std::string description_path;       // onnx; empty: beside the model
  int num_threads = 0;                // onnx: cv::setNumThreads (<= 0: leave)
  FlipTest flip_test = FlipTest::kOff;  // onnx: OnnxNetworkOptions::flip_test
  bool sparse_heads = true;             // onnx: OnnxNetworkOptions::sparse_heads
  bool preload_images = false;        // onnx: read a sequence's images at beginSequence
  CoreParams core;
  EvaluatorParams eval;
  BootstrapParams bootstrap{0};  // scene intervals of AP@iou_threshold (bootstrap.h); 0 resamples: none
  double min_visible = 0.1;  // ground truths less visible do not count
  int max_frames = -1;       // per sequence, -1 = all
  // Simulated network: sequence i uses sim_seed + i in every run.
  uint32_t sim_seed = 1;
  int sim_input_size = 512;
  SimulatedNetworkOptions sim;
  NoisyInitOptions noisy_init;
};

// The network behind a run: the simulated one (HeadEncoder + noise, no image
// read, the prior ignored) or an ONNX model (images read, the prior fed).
class EvalNetwork {
 public:
  virtual ~EvalNetwork() = default;
  // A new sequence: frames come in order 0, 1, ...; seed drives the simulated noise.
  virtual bool beginSequence(const Sequence& sequence, const std::string& folder, uint32_t seed,
                             std::string* error) = 0;
  virtual Letterbox letterbox() const = 0;
  // Heads of frame k, conditioned on prior (nullptr: zero heatmaps).
  virtual bool infer(int k, const PriorHeatmaps* prior, Heads* heads, std::string* error) = 0;
  // The single-shot detector for InitMode::kFirstFrameDetection: zero priors
  // (simulated: its own noise, so the runs' noise streams stay aligned).
  virtual bool inferDetector(int k, Heads* heads, std::string* error) = 0;
  // Whether the prior heatmaps can change the output.
  virtual bool usesPrior() const = 0;
  virtual std::string describe() const = 0;
  // The core parameters as this network needs them (paramsForModel; the
  // simulated network: as given).
  virtual CoreParams paramsFor(const CoreParams& params) const { return params; }
  // Preprocess / forward / copy times of the last infer() (zeros when simulated).
  virtual InferenceStats lastStats() const { return {}; }
};

// nullptr and *error on a bad option or a model that does not load.
std::unique_ptr<EvalNetwork> makeEvalNetwork(const EvaluationOptions& options, std::string* error);

// The ground truths of one frame that count (visible_fraction >= min_visible).
std::vector<EvalGroundTruth> frameGroundTruths(const Sequence& sequence, const SequenceFrame& frame,
                                               double min_visible);
// The HeadEncoder objects of one frame (the simulated network's input and the
// training targets' objects: class 0, unit dimensions for an unknown id).
std::vector<EncoderObject> frameEncoderObjects(const Sequence& sequence, const SequenceFrame& frame);

// Tracker inits from one frame's ground truth (relative units: translation and
// dimensions divided by the height); with noise when `noise` is given.
std::vector<TrackInit> groundTruthInits(const Sequence& sequence, const SequenceFrame& frame, double min_visible,
                                        const NoisyInitOptions* noise, std::mt19937* rng);
// Tracker inits from detections: PnP per detection above new_thresh.
std::vector<TrackInit> detectionInits(const std::vector<Detection>& detections, const CameraIntrinsics& camera,
                                      const Letterbox& letterbox, const CoreParams& core);

// Frame-by-frame predictions (PnP per detection) and the tracker's output.
std::vector<EvalPrediction> detectionPredictions(const std::vector<Detection>& detections,
                                                 const CameraIntrinsics& camera, const Letterbox& letterbox,
                                                 const CoreParams& core);
std::vector<EvalPrediction> trackPredictions(const std::vector<Track>& tracks, const CameraIntrinsics& camera);

// One run over one sequence, fed into `evaluator` (beginSequence included).
bool runSequence(const RunSpec& run, const Sequence& sequence, const std::string& folder, uint32_t seed,
                 const EvaluationOptions& options, EvalNetwork* network, ObjectronEvaluator* evaluator,
                 std::string* error);

struct RunResult {
  RunSpec run;
  Report report;
  std::vector<FrameRecord> records;            // the evaluator's, in order
  std::vector<std::string> record_sequences;   // the sequence name of each record
};

// The per-frame CSV rows of one run (method column = run.key), no header.
std::string perFrameCsvRows(const RunResult& result);

struct EvaluationResult {
  std::string network;  // EvalNetwork::describe()
  bool prior_used = false;
  int num_sequences = 0;
  int num_frames = 0;  // per run
  std::vector<RunResult> table1, table2;
  std::vector<std::string> notes;  // table footers
};

// Every run of both tables over every sequence (folders[i] holds sequences[i];
// folders may be empty for the simulated network). A run that appears in both
// tables (same mode and init) is run once.
bool runEvaluation(const std::vector<Sequence>& sequences, const std::vector<std::string>& folders,
                   const EvaluationOptions& options, const std::vector<RunSpec>& table1_runs,
                   const std::vector<RunSpec>& table2_runs, EvaluationResult* result, std::string* error);

// Each row's scene interval of AP@iou_threshold (Report::ap_iou_interval) and a
// note with every other Table I row's paired difference from frame by frame
// (bootstrap.h); nothing when params.resamples is 0. runEvaluation calls it.
void addSceneIntervals(const BootstrapParams& params, double iou_threshold, EvaluationResult* result);

constexpr const char* kTableOneTitle = "Table I: ablation (frame by frame, filtering, prior heatmaps)";
constexpr const char* kTableTwoTitle = "Table II: track initialisation (CenterPoseTrack)";

// Tables: columns AP@IoU, AP@azimuth, AP@elevation, 2D error, consistency, then
// the mean 3D IoU, the pose jitter, the counts and, when computed, the AP@IoU's
// scene interval.
std::string formatTerminalTable(const std::string& title, const std::vector<RunResult>& rows,
                                const EvaluatorParams& params);
std::string formatMarkdownTable(const std::string& title, const std::vector<RunResult>& rows,
                                const EvaluatorParams& params, const std::vector<std::string>& notes);
// Header + one line per row: key,label,ap_iou,ap_azimuth,ap_elevation,
// corner_error_norm,consistency,mean_iou,translation_jitter_m,
// rotation_jitter_deg,num_frames,num_predictions,num_ground_truths,num_matched,
// ap_iou_low,ap_iou_high (the scene interval; nan when not computed)
std::string formatCsvTable(const std::vector<RunResult>& rows);

// Writes table1.md, table1.csv, table2.md, table2.csv (tables without rows are
// skipped) and per_frame.csv (every run's rows, scripts/plot_sequence_errors.py's
// input) into out_dir (created).
bool writeEvaluation(const std::string& out_dir, const EvaluationResult& result, const EvaluatorParams& params,
                     std::string* error);

}  // namespace centerpose_track
