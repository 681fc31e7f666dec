// evaluate: runs frame-by-frame CenterPose and CenterPoseTrack over annotated
// sequences (docs/sequence_format.md) and scores them with the Objectron
// protocol (SPEC section 7): AP at 3D IoU / azimuth / elevation, 2D error,
// consistency; writes a JSON summary and the per-frame CSV of
// scripts/plot_sequence_errors.py.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "centerpose_track/core/decoder.h"
#include "centerpose_track/core/pipeline.h"
#include "centerpose_track/core/simulated_network.h"
#include "centerpose_track/core/tracker.h"
#include "centerpose_track/eval/metrics.h"
#include "centerpose_track/io/sequence.h"

using namespace centerpose_track;

namespace {

void usage() {
  std::cerr
      << "usage: evaluate --sequences DIR [options]\n"
         "  --sequences DIR       a sequence folder, or a folder of sequence folders\n"
         "  --network NAME        simulated (default: noisy encoding of the ground truth,\n"
         "                        no images read) or onnx (--model FILE [--description FILE])\n"
         "  --methods LIST        comma list of centerpose (frame by frame, PnP per detection),\n"
         "                        filtering (tracker, no prior heatmaps), tracked (tracker +\n"
         "                        prior heatmaps); default centerpose,tracked\n"
         "  --symmetric           best IoU about the up axis (bottle, cup)\n"
         "  --min-visible F       ground truths less visible than F are not counted (default 0.1)\n"
         "  --max-frames N        frames per sequence (default all)\n"
         "  --csv FILE            per-frame CSV (one row per prediction)\n"
         "  --json FILE           summary (per method)\n"
         " simulated network:\n"
         "  --sim-seed S          (default 1; sequence i uses S + i, the same for every method)\n"
         "  --sim-input-size PX   network input side (default 512)\n"
         "  --sim-disp-sigma PX   displacement corner std (default 2)\n"
         "  --sim-hm-sigma PX     heatmap corner std (default 2)\n"
         "  --sim-miss P          per-object miss probability (default 0)\n"
         "  --sim-false-peak P    per-frame false peak probability (default 0)\n";
}

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

struct Options {
  std::string sequences, network = "simulated", model, description, csv, json;
  std::vector<std::string> methods{"centerpose", "tracked"};
  EvaluatorParams eval;
  double min_visible = 0.1;
  int max_frames = -1;
  uint32_t sim_seed = 1;
  int sim_input_size = 512;
  SimulatedNetworkOptions sim;
  CoreParams core;
};

// The ground truths of one frame that count.
std::vector<EvalGroundTruth> groundTruths(const Sequence& sequence, const SequenceFrame& frame, double min_visible) {
  std::vector<EvalGroundTruth> truths;
  for (const FrameObject& o : frame.objects) {
    const SequenceObject* object = sequence.object(o.id);
    if (!object || o.visible_fraction < min_visible) continue;
    EvalGroundTruth gt;
    gt.id = o.id;
    gt.T_camera_object = o.T_camera_object;
    gt.dimensions_m = object->dimensions_m;
    gt.keypoints_px = o.keypoints_px;
    truths.push_back(gt);
  }
  return truths;
}

std::vector<EncoderObject> encoderObjects(const Sequence& sequence, const SequenceFrame& frame) {
  std::vector<EncoderObject> objects;
  for (const FrameObject& o : frame.objects) {
    const SequenceObject* object = sequence.object(o.id);
    if (!object) continue;
    EncoderObject e;
    e.id = o.id;
    e.keypoints_px = o.keypoints_px;
    e.dimensions_m = object->dimensions_m;
    e.visible_fraction = o.visible_fraction;
    objects.push_back(e);
  }
  return objects;
}

// A relative-scale pose and its projected keypoints as one prediction.
bool toPrediction(int track_id, double score, const CuboidPose& pose, const Eigen::Vector3d& dimensions_rel,
                  const CameraIntrinsics& camera, EvalPrediction* prediction) {
  if (!pose.valid) return false;
  prediction->track_id = track_id;
  prediction->score = score;
  prediction->T_camera_object = pose.T_camera_object;
  prediction->dimensions_rel = dimensions_rel;
  return projectCuboid(camera, pose.T_camera_object, dimensions_rel, &prediction->keypoints_px);
}

std::vector<EvalPrediction> framePredictions(const std::vector<Detection>& detections, const CameraIntrinsics& camera,
                                             const CoreParams& core) {
  std::vector<EvalPrediction> out;
  for (const Detection& d : detections) {
    EvalPrediction p;
    if (toPrediction(-1, d.score, solveDetection(d, camera, core), d.dimensions_rel, camera, &p)) out.push_back(p);
  }
  return out;
}

std::vector<EvalPrediction> trackPredictions(const std::vector<Track>& tracks, const CameraIntrinsics& camera) {
  std::vector<EvalPrediction> out;
  for (const Track& t : tracks) {
    EvalPrediction p;
    if (t.output && toPrediction(t.id, t.score, t.pose, t.dimensions_rel, camera, &p)) out.push_back(p);
  }
  return out;
}

// One method over one sequence, fed into the evaluator. Returns false on error.
bool runSequence(const Options& options, const std::string& method, const std::string& folder,
                 const Sequence& sequence, uint32_t seed, ObjectronEvaluator* evaluator, std::string* error) {
  const bool frame_by_frame = method == "centerpose";
  const CameraIntrinsics& camera = sequence.camera;
  const int num_frames = options.max_frames >= 0 ? std::min<int>(options.max_frames, sequence.frames.size())
                                                 : int(sequence.frames.size());
  evaluator->beginSequence();

  if (options.network == "simulated") {
    SimulatedNetworkOptions sim = options.sim;
    sim.seed = seed;
    SimulatedNetwork network(sim);
    const Letterbox letterbox(camera.width, camera.height, options.sim_input_size, 4);
    const Decoder decoder(options.core);
    Tracker tracker(options.core);
    std::vector<EncoderObject> previous;
    for (int k = 0; k < num_frames; ++k) {
      const SequenceFrame& frame = sequence.frames[k];
      const std::vector<EncoderObject> objects = encoderObjects(sequence, frame);
      const Heads heads = network.infer(objects, letterbox, k > 0 ? &previous : nullptr);
      const std::vector<Detection> detections = decoder.decode(heads, letterbox);
      const std::vector<EvalPrediction> predictions =
          frame_by_frame ? framePredictions(detections, camera, options.core)
                         : trackPredictions(tracker.step(detections, camera), camera);
      evaluator->addFrame(predictions, groundTruths(sequence, frame, options.min_visible), camera,
                          frame.T_world_camera);
      previous = objects;
    }
    return true;
  }

  PipelineConfig config;
  config.model_path = options.model;
  config.description_path = options.description;
  config.core = options.core;
  config.use_prior_heatmaps = method == "tracked";
  std::unique_ptr<Pipeline> pipeline = Pipeline::create(config, error);
  if (!pipeline) return false;
  for (int k = 0; k < num_frames; ++k) {
    const SequenceFrame& frame = sequence.frames[k];
    const std::string image_path = folder + "/" + frame.image;
    const cv::Mat bgr = cv::imread(image_path, cv::IMREAD_COLOR);
    if (bgr.empty()) {
      *error = "cannot read image " + image_path;
      return false;
    }
    const std::vector<Track>& tracks = pipeline->process(bgr, camera);
    const std::vector<EvalPrediction> predictions =
        frame_by_frame ? framePredictions(pipeline->lastDetections(), camera, options.core)
                       : trackPredictions(tracks, camera);
    evaluator->addFrame(predictions, groundTruths(sequence, frame, options.min_visible), camera,
                        frame.T_world_camera);
  }
  return true;
}

nlohmann::json curveJson(const ApCurve& curve) {
  return {{"thresholds", curve.thresholds}, {"ap", curve.ap}};
}

// NaN is not JSON: null instead.
nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json reportJson(const Report& r, const EvaluatorParams& p) {
  return {{"num_frames", r.num_frames},
          {"num_predictions", r.num_predictions},
          {"num_ground_truths", r.num_ground_truths},
          {"num_matched", r.num_matched},
          {"iou_threshold", p.iou_threshold},
          {"azimuth_threshold_deg", p.azimuth_threshold_deg},
          {"elevation_threshold_deg", p.elevation_threshold_deg},
          {"ap_iou", number(r.ap_iou)},
          {"ap_azimuth", number(r.ap_azimuth)},
          {"ap_elevation", number(r.ap_elevation)},
          {"mean_iou", number(r.mean_iou)},
          {"mean_corner_error_norm", number(r.mean_corner_error_norm)},
          {"mean_azimuth_error_deg", number(r.mean_azimuth_error_deg)},
          {"mean_elevation_error_deg", number(r.mean_elevation_error_deg)},
          {"consistency", number(r.consistency)},
          {"num_consistency_tracks", r.num_consistency_tracks},
          {"mean_translation_jitter_m", number(r.mean_translation_jitter_m)},
          {"mean_rotation_jitter_deg", number(r.mean_rotation_jitter_deg)},
          {"ap_vs_iou", curveJson(r.ap_vs_iou)},
          {"ap_vs_azimuth", curveJson(r.ap_vs_azimuth)},
          {"ap_vs_elevation", curveJson(r.ap_vs_elevation)}};
}

bool parseArgs(int argc, char** argv, Options* o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error("missing value after " + a);
      return argv[++i];
    };
    if (a == "--sequences") o->sequences = value();
    else if (a == "--network") o->network = value();
    else if (a == "--model") o->model = value();
    else if (a == "--description") o->description = value();
    else if (a == "--methods") o->methods = splitList(value());
    else if (a == "--symmetric") o->eval.symmetric = true;
    else if (a == "--min-visible") o->min_visible = std::stod(value());
    else if (a == "--max-frames") o->max_frames = std::stoi(value());
    else if (a == "--csv") o->csv = value();
    else if (a == "--json") o->json = value();
    else if (a == "--sim-seed") o->sim_seed = uint32_t(std::stoul(value()));
    else if (a == "--sim-input-size") o->sim_input_size = std::stoi(value());
    else if (a == "--sim-disp-sigma") o->sim.displacement_sigma_px = std::stod(value());
    else if (a == "--sim-hm-sigma") o->sim.heatmap_sigma_px = std::stod(value());
    else if (a == "--sim-miss") o->sim.miss_probability = std::stod(value());
    else if (a == "--sim-false-peak") o->sim.false_peak_probability = std::stod(value());
    else if (a == "-h" || a == "--help") return false;
    else throw std::runtime_error("unknown option " + a);
  }
  if (o->sequences.empty()) throw std::runtime_error("--sequences is required");
  if (o->network != "simulated" && o->network != "onnx") throw std::runtime_error("--network: simulated or onnx");
  if (o->network == "onnx" && o->model.empty()) throw std::runtime_error("--network onnx needs --model");
  for (const std::string& m : o->methods) {
    if (m != "centerpose" && m != "filtering" && m != "tracked") throw std::runtime_error("unknown method " + m);
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  try {
    if (!parseArgs(argc, argv, &options)) {
      usage();
      return 0;
    }
  } catch (const std::exception& e) {
    std::cerr << "evaluate: " << e.what() << "\n";
    usage();
    return 2;
  }
  const std::vector<std::string> folders = listSequences(options.sequences);
  if (folders.empty()) {
    std::cerr << "evaluate: no sequence (annotation.json) in " << options.sequences << "\n";
    return 1;
  }
  std::vector<Sequence> sequences(folders.size());
  for (size_t i = 0; i < folders.size(); ++i) {
    std::string error;
    if (!loadSequence(folders[i], &sequences[i], &error)) {
      std::cerr << "evaluate: " << folders[i] << ": " << error << "\n";
      return 1;
    }
  }

  std::ofstream csv;
  if (!options.csv.empty()) {
    csv.open(options.csv);
    if (!csv) {
      std::cerr << "evaluate: cannot write " << options.csv << "\n";
      return 1;
    }
    csv << ObjectronEvaluator::csvHeader() << "\n";
  }
  nlohmann::json summary;
  summary["network"] = options.network;
  summary["num_sequences"] = sequences.size();
  std::printf("%-12s %8s %8s %8s %8s %10s %8s %8s\n", "method", "AP@IoU", "AP@az", "AP@el", "meanIoU", "2D err",
              "consist", "frames");
  for (const std::string& method : options.methods) {
    ObjectronEvaluator evaluator(options.eval);
    size_t written = 0;
    for (size_t i = 0; i < sequences.size(); ++i) {
      std::string error;
      if (!runSequence(options, method, folders[i], sequences[i], options.sim_seed + uint32_t(i), &evaluator, &error)) {
        std::cerr << "evaluate: " << method << " on " << folders[i] << ": " << error << "\n";
        return 1;
      }
      // This sequence's rows (the evaluator keeps every record in order).
      for (; written < evaluator.records().size(); ++written) {
        if (csv.is_open()) csv << ObjectronEvaluator::csvRow(evaluator.records()[written], sequences[i].name, method) << "\n";
      }
    }
    const Report r = evaluator.report();
    summary["methods"][method] = reportJson(r, options.eval);
    std::printf("%-12s %8.4f %8.4f %8.4f %8.4f %10.5f %8.4f %8d\n", method.c_str(), r.ap_iou, r.ap_azimuth,
                r.ap_elevation, r.mean_iou, r.mean_corner_error_norm, r.consistency, r.num_frames);
  }
  if (!options.json.empty()) {
    std::ofstream out(options.json);
    if (!out) {
      std::cerr << "evaluate: cannot write " << options.json << "\n";
      return 1;
    }
    out << summary.dump(2) << "\n";
  }
  return 0;
}
