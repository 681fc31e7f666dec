// evaluate: the paper's Table I (frame by frame, "w/ filtering", "w/o filtering",
// full CenterPoseTrack) and Table II (track initialisation) over annotated
// sequences (docs/sequence_format.md), scored with the Objectron protocol
// (SPEC 7). Prints both tables; writes Markdown, CSV, per-frame CSV and JSON.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "centerpose_track/eval/evaluation_runner.h"

using namespace centerpose_track;

namespace {

void usage() {
  std::cerr
      << "usage: evaluate --sequences DIR [options]\n"
         "  --sequences DIR       a sequence folder, or a folder of sequence folders\n"
         "  --network NAME        simulated (default: HeadEncoder targets + noise, no image read,\n"
         "                        the prior heatmaps have no effect) or onnx\n"
         "  --model FILE          ONNX model (implies --network onnx)\n"
         "  --description FILE    its description (default: beside the model, .yaml)\n"
         "  --threads N           OpenCV threads for the ONNX network (default: OpenCV's)\n"
         "  --flip-test MODE      off, average (both passes, heads averaged) or alternate\n"
         "                        (every other frame mirrored; default off)\n"
         "  --sparse-heads 0|1    with a model that has a front graph: the heads other than the\n"
         "                        heatmaps only at the cells the decoder reads (default 1; same values)\n"
         "  --tables LIST         1, 2 or 1,2 (default 1,2)\n"
         "  --rows LIST           only these row keys (frame_by_frame, filtering, prior_no_filter,\n"
         "                        full, init_gt, init_noisy_gt, init_detection, init_none)\n"
         "  --out-dir DIR         writes table1.md/.csv, table2.md/.csv, per_frame.csv, summary.json\n"
         "  --csv FILE            per-frame CSV only (scripts/plot_sequence_errors.py input)\n"
         "  --json FILE           summary only\n"
         "  --symmetric           best IoU about the up axis (bottle, cup)\n"
         "  --any-labelling       every box scored in its labelling nearest the prediction (of the 24 of\n"
         "                        its cuboid, dimensions permuted), as \"symmetry\": \"cube\" objects are:\n"
         "                        for models trained on canonical labels (default: the annotated one)\n"
         "  --metric-scale NAME   height (the truth's; default) or plane (the box stands on the ground plane)\n"
         "  --ground-plane A,B,C,D  the plane A x + B y + C z + D = 0 in the world frame, normal up\n"
         "                        (default 0,0,1,0: the renderer's floor)\n"
         "  --min-visible F       ground truths less visible than F are not counted (default 0.1)\n"
         "  --max-frames N        frames per sequence (default all)\n"
         "  --max-sequences N     the first N sequences (by name; default all)\n"
         "  --bootstrap N         AP@0.5's 95 % interval over N resamples of the scenes, and each\n"
         "                        row's paired difference from frame by frame (default 1000; 0: off)\n"
         " noisy ground-truth initialisation (Table II):\n"
         "  --noisy-scale F       size std, fraction (default 0.2)\n"
         "  --noisy-rot-deg DEG   rotation std (default 5)\n"
         "  --noisy-trans-m M     translation std per axis (default 0.03)\n"
         "  --noisy-seed S        (default 7)\n"
         " tracker (CoreParams, SPEC 4; defaults as in params.h):\n"
         "  --process-noise PX2   Kalman process noise Q [network-input px^2] (default: the model\n"
         "                        description's, else 0.032)\n"
         "  --relabel 0|1         relabel detections turned half a turn against their track (default 1)\n"
         "  --relabel-quarter 0|1  ... and a quarter turn, with the fused width/depth swap of a track whose\n"
         "                        corners and detections turned (default: on for canonical corner labels)\n"
         "  --half-turn-track-after N  turn the track instead after N such detections in a row (default 3; 0: never)\n"
         "  --refine-dims 0|1     width and depth refined with the pose (default 0)\n"
         "  --prior-corners NAME  the prior's corner blobs at the filtered corners (filtered, the default)\n"
         "                        or reprojected from the pose (reprojected, SPEC 5)\n"
         "  --prior-every N       the prior heatmaps on one frame in N, zeros between (default 1)\n"
         "  --prior-corner-peak S  the prior's corner blobs peak at S x k, in (0, 1] (default: the model\n"
         "                        description's, else 1)\n"
         "  --output-min-confidence K  the output gate: tracks out above this mean corner confidence\n"
         "                        (default: the model description's, else 0.25)\n"
         "  --output-min-score S  ... or, up to confirm_hits or while out the frame before, matched to a\n"
         "                        detection scoring at least S, its corner std within 2 x a (default: the\n"
         "                        model description's, else 1.01: never)\n"
         "  --confidence-ab A,B    corner confidence k(sigma) = 0 at A, 1 - c at B [input px]\n"
         "                        (default: the model description's, else 7.2,2.4)\n"
         "  --pnp-min-confidence K  corners below this confidence are left out of a track's PnP\n"
         "                        (default: the model description's, else 0.15)\n"
         "  --confidence-weights S,D,F,H,B  the confidence model's weights (score, shape, fit, hits,\n"
         "                        bias; default the tracker's; 1,0,0,0,0: the detection score alone)\n"
         "  --dimension-filter 0|1  fused dimensions of the track, or the last detection's (default 1)\n"
         "  --vis-thresh F        detection score threshold\n"
         "  --new-thresh F        track birth threshold\n"
         "  --confirm-hits N      detections before a track is CONFIRMED (default 2)\n"
         "  --hm-hp-thresh F      heatmap corner score threshold (above 1: displacement corners only)\n"
         "  --association NAME    greedy or hungarian\n"
         " simulated network:\n"
         "  --sim-seed S          (default 1; sequence i uses S + i, the same in every row)\n"
         "  --sim-input-size PX   network input side (default 512)\n"
         "  --sim-disp-sigma PX   displacement corner std (default 2)\n"
         "  --sim-hm-sigma PX     heatmap corner std (default 2)\n"
         "  --sim-dim-sigma F     relative dimension std (default 0.02)\n"
         "  --sim-laplace         Laplace instead of Gaussian displacement noise\n"
         "  --sim-miss P          per-object miss probability (default 0)\n"
         "  --sim-corner-miss P   per-corner heatmap miss probability (default 0)\n"
         "  --sim-false-peak P    per-frame false peak probability (default 0)\n";
}

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

MetricScale parseMetricScale(const std::string& name) {
  if (name == "height") return MetricScale::kTruthHeight;
  if (name == "plane") return MetricScale::kGroundPlane;
  throw std::runtime_error("--metric-scale: height or plane, not " + name);
}

// true: the prior's corner blobs at the filtered corners (the default).
bool parsePriorCorners(const std::string& name) {
  if (name == "filtered") return true;
  if (name == "reprojected") return false;
  throw std::runtime_error("--prior-corners: filtered or reprojected, not " + name);
}

// "A,B,C,D" with (A, B, C) normalised (D scaled with it).
Eigen::Vector4d parsePlane(const std::string& text) {
  const std::vector<std::string> items = splitList(text);
  if (items.size() != 4) throw std::runtime_error("--ground-plane: four numbers A,B,C,D");
  Eigen::Vector4d plane;
  for (int i = 0; i < 4; ++i) plane[i] = std::stod(items[i]);
  const double norm = plane.head<3>().norm();
  if (!(norm > 0.0)) throw std::runtime_error("--ground-plane: the normal (A, B, C) is zero");
  return plane / norm;
}

// "S,D,F,H,B" -> ConfidenceWeights; throws std::invalid_argument otherwise.
ConfidenceWeights confidenceWeightsFrom(const std::string& text) {
  std::vector<double> v;
  for (const std::string& item : splitList(text)) v.push_back(std::stod(item));
  if (v.size() != 5) throw std::invalid_argument("--confidence-weights takes 5 numbers: score,shape,fit,hits,bias");
  return {v[0], v[1], v[2], v[3], v[4]};
}

bool contains(const std::vector<std::string>& list, const std::string& s) {
  return std::find(list.begin(), list.end(), s) != list.end();
}

struct Options {
  std::string sequences, out_dir, csv, json;
  std::vector<std::string> tables{"1", "2"}, rows;
  int max_sequences = -1;
  EvaluationOptions run;
};

bool parseArgs(int argc, char** argv, Options* o) {
  EvaluationOptions& r = o->run;
  r.bootstrap.resamples = 1000;  // the tool's default (the library's is off)
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error("missing value after " + a);
      return argv[++i];
    };
    if (a == "--sequences") o->sequences = value();
    else if (a == "--network") r.network = value();
    else if (a == "--model") r.model_path = value(), r.network = "onnx";
    else if (a == "--description") r.description_path = value();
    else if (a == "--threads") r.num_threads = std::stoi(value());
    else if (a == "--flip-test") r.flip_test = flipTestFromName(value());
    else if (a == "--sparse-heads") r.sparse_heads = std::stoi(value()) != 0;
    else if (a == "--tables") o->tables = splitList(value());
    else if (a == "--rows") o->rows = splitList(value());
    else if (a == "--out-dir") o->out_dir = value();
    else if (a == "--csv") o->csv = value();
    else if (a == "--json") o->json = value();
    else if (a == "--symmetric") r.eval.symmetric = true;
    else if (a == "--any-labelling") r.eval.any_labelling = true;
    else if (a == "--metric-scale") r.eval.metric_scale = parseMetricScale(value());
    else if (a == "--ground-plane") r.eval.ground_plane_world = parsePlane(value());
    else if (a == "--min-visible") r.min_visible = std::stod(value());
    else if (a == "--max-frames") r.max_frames = std::stoi(value());
    else if (a == "--max-sequences") o->max_sequences = std::stoi(value());
    else if (a == "--bootstrap") r.bootstrap.resamples = std::stoi(value());
    else if (a == "--noisy-scale") r.noisy_init.sigma_scale = std::stod(value());
    else if (a == "--noisy-rot-deg") r.noisy_init.sigma_rot_deg = std::stod(value());
    else if (a == "--noisy-trans-m") r.noisy_init.sigma_trans_m = std::stod(value());
    else if (a == "--noisy-seed") r.noisy_init.seed = uint32_t(std::stoul(value()));
    else if (a == "--sim-seed") r.sim_seed = uint32_t(std::stoul(value()));
    else if (a == "--sim-input-size") r.sim_input_size = std::stoi(value());
    else if (a == "--sim-disp-sigma") r.sim.displacement_sigma_px = std::stod(value());
    else if (a == "--sim-hm-sigma") r.sim.heatmap_sigma_px = std::stod(value());
    else if (a == "--sim-dim-sigma") r.sim.dimension_sigma = std::stod(value());
    else if (a == "--sim-laplace") r.sim.distribution = NoiseDistribution::kLaplace;
    else if (a == "--sim-miss") r.sim.miss_probability = std::stod(value());
    else if (a == "--sim-corner-miss") r.sim.heatmap_corner_miss_probability = std::stod(value());
    else if (a == "--sim-false-peak") r.sim.false_peak_probability = std::stod(value());
    else if (a == "--process-noise") {
      r.core.process_noise_px2 = std::stod(value());
      r.core.from_model.process_noise = false;  // over the model description's tuned value
    }
    else if (a == "--relabel") r.core.relabel_half_turn = std::stoi(value()) != 0;
    else if (a == "--relabel-quarter") {
      r.core.relabel_quarter_turn = std::stoi(value()) != 0;
      r.core.from_model.relabel_quarter_turn = false;  // over the model description's corner labels
    }
    else if (a == "--half-turn-track-after") {
      r.core.half_turn_track_after = std::stoi(value());
      r.core.from_model.half_turn_track_after = false;
    }
    else if (a == "--refine-dims") r.core.pnp_refine_dimensions = std::stoi(value()) != 0;
    else if (a == "--prior-corners") r.core.prior_at_filtered_corners = parsePriorCorners(value());
    else if (a == "--prior-every") r.core.prior_every_n_frames = std::stoi(value());
    else if (a == "--prior-corner-peak") {
      r.core.prior_corner_peak_scale = std::stod(value());
      r.core.from_model.prior_corner_peak_scale = false;
    }
    else if (a == "--output-min-confidence") {
      r.core.output_min_mean_confidence = std::stod(value());
      r.core.from_model.output_min_mean_confidence = false;
    }
    else if (a == "--output-min-score") {
      r.core.output_min_score = std::stod(value());
      r.core.from_model.output_min_score = false;
    }
    else if (a == "--confidence-ab") {
      const std::vector<std::string> ab = splitList(value());
      if (ab.size() != 2) throw std::runtime_error("--confidence-ab A,B");
      r.core.confidence_a = std::stod(ab[0]);
      r.core.confidence_b = std::stod(ab[1]);
      r.core.from_model.confidence_ab = false;
    }
    else if (a == "--pnp-min-confidence") {
      r.core.pnp_min_confidence = std::stod(value());
      r.core.from_model.pnp_min_confidence = false;
    }
    else if (a == "--confidence-weights") {
      r.core.confidence = confidenceWeightsFrom(value());
      r.core.from_model.confidence = false;  // over the model description's own
    }
    else if (a == "--dimension-filter") r.core.use_dimension_filter = std::stoi(value()) != 0;
    else if (a == "--vis-thresh") r.core.vis_thresh = std::stod(value());
    else if (a == "--new-thresh") r.core.new_thresh = std::stod(value());
    else if (a == "--confirm-hits") r.core.confirm_hits = std::stoi(value());
    else if (a == "--hm-hp-thresh") r.core.hm_hp_thresh = std::stod(value());
    else if (a == "--association") r.core.association = value() == "hungarian" ? AssociationMethod::kHungarian : AssociationMethod::kGreedy;
    else if (a == "-h" || a == "--help") return false;
    else throw std::runtime_error("unknown option " + a);
  }
  if (o->sequences.empty()) throw std::runtime_error("--sequences is required");
  if (r.network != "simulated" && r.network != "onnx") throw std::runtime_error("--network: simulated or onnx");
  if (r.network == "onnx" && r.model_path.empty()) throw std::runtime_error("--network onnx needs --model");
  if (const char* core_error = coreParamsError(r.core)) throw std::runtime_error(core_error);
  for (const std::string& t : o->tables)
    if (t != "1" && t != "2") throw std::runtime_error("--tables: 1, 2 or 1,2");
  return true;
}

// The runs of the chosen tables, filtered by --rows.
std::vector<RunSpec> select(const std::vector<RunSpec>& runs, const std::vector<std::string>& rows) {
  if (rows.empty()) return runs;
  std::vector<RunSpec> out;
  for (const RunSpec& r : runs)
    if (contains(rows, r.key)) out.push_back(r);
  return out;
}

nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json reportJson(const Report& r) {
  auto curve = [](const ApCurve& c) { return nlohmann::json{{"thresholds", c.thresholds}, {"ap", c.ap}}; };
  return {{"num_frames", r.num_frames},
          {"num_predictions", r.num_predictions},
          {"num_ground_truths", r.num_ground_truths},
          {"num_matched", r.num_matched},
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
          {"ap_vs_iou", curve(r.ap_vs_iou)},
          {"ap_vs_azimuth", curve(r.ap_vs_azimuth)},
          {"ap_vs_elevation", curve(r.ap_vs_elevation)},
          {"ap_iou_interval", {number(r.ap_iou_interval.low), number(r.ap_iou_interval.high)}}};
}

nlohmann::json summaryJson(const EvaluationResult& result, const EvaluationOptions& options) {
  nlohmann::json j;
  j["network"] = result.network;
  j["prior_used"] = result.prior_used;
  j["num_sequences"] = result.num_sequences;
  j["num_frames"] = result.num_frames;
  j["iou_threshold"] = options.eval.iou_threshold;
  j["azimuth_threshold_deg"] = options.eval.azimuth_threshold_deg;
  j["elevation_threshold_deg"] = options.eval.elevation_threshold_deg;
  j["notes"] = result.notes;
  for (const auto* table : {&result.table1, &result.table2}) {
    const char* name = table == &result.table1 ? "table1" : "table2";
    for (const RunResult& r : *table) {
      nlohmann::json row = reportJson(r.report);
      row["label"] = r.run.label;
      j[name][r.run.key] = row;
    }
  }
  return j;
}

bool writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) std::cerr << "evaluate: cannot write " << path << "\n";
  return bool(out);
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
  std::vector<std::string> folders = listSequences(options.sequences);
  if (options.max_sequences >= 0 && int(folders.size()) > options.max_sequences) folders.resize(options.max_sequences);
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

  const std::vector<RunSpec> table1 = contains(options.tables, "1") ? select(tableOneRuns(), options.rows)
                                                                    : std::vector<RunSpec>();
  const std::vector<RunSpec> table2 = contains(options.tables, "2") ? select(tableTwoRuns(), options.rows)
                                                                    : std::vector<RunSpec>();
  EvaluationResult result;
  std::string error;
  if (!runEvaluation(sequences, folders, options.run, table1, table2, &result, &error)) {
    std::cerr << "evaluate: " << error << "\n";
    return 1;
  }

  if (!result.table1.empty())
    std::cout << formatTerminalTable(kTableOneTitle, result.table1, options.run.eval) << "\n";
  if (!result.table2.empty())
    std::cout << formatTerminalTable(kTableTwoTitle, result.table2, options.run.eval) << "\n";
  for (const std::string& note : result.notes) std::cout << note << "\n";

  bool ok = true;
  if (!options.out_dir.empty()) {
    if (!writeEvaluation(options.out_dir, result, options.run.eval, &error)) {
      std::cerr << "evaluate: " << error << "\n";
      return 1;
    }
    ok = writeText(options.out_dir + "/summary.json", summaryJson(result, options.run).dump(2) + "\n");
    std::cout << "wrote " << options.out_dir << "/{table1,table2}.{md,csv}, per_frame.csv, summary.json\n";
  }
  if (!options.csv.empty()) {
    std::string text = ObjectronEvaluator::csvHeader() + "\n";
    for (const auto* table : {&result.table1, &result.table2})
      for (const RunResult& r : *table) text += perFrameCsvRows(r);
    ok = writeText(options.csv, text) && ok;
  }
  if (!options.json.empty()) ok = writeText(options.json, summaryJson(result, options.run).dump(2) + "\n") && ok;
  return ok ? 0 : 1;
}
