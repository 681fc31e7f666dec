// benchmark_pipeline: the whole per-frame path (ARCHITECTURE "data path", SPEC 4
// steps 1-8) on one annotated sequence, timed per stage: preprocess, network,
// decode, track, PnP, render; frames per second, median and spread over runs.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "centerpose_track/eval/evaluation_runner.h"

using namespace centerpose_track;

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

void usage() {
  std::cerr << "usage: benchmark_pipeline --sequence DIR (--model X.onnx [--description X.yaml] | --network simulated)\n"
               "  --runs N           passes over the sequence (default 5)\n"
               "  --threads T        OpenCV threads (default 1)\n"
               "  --flip-test MODE   ONNX: off, average or alternate (default off)\n"
               "  --sparse-heads 0|1 ONNX with a front graph: sparse heads (default 1) or the whole graph\n"
               "  --max-frames F     frames per pass (default all)\n"
               "  --warmup F         untimed frames before the first pass (default 3)\n"
               "  --mode M           full (prior heatmaps + tracker, default) or frame_by_frame\n"
               "                     (PnP per detection, no tracker)\n"
               "  --sim-input-size PX  simulated network input side (default 512)\n"
               "Stages (ms per frame): preprocess = letterbox + normalise (ONNX only); network =\n"
               "forward + output copy (ONNX) or the simulated heads; decode; track = Tracker::step\n"
               "(association, filters and its PnP); pnp = frame_by_frame: PnP per detection; full:\n"
               "the tracker's PnP solved again on the output tracks (already inside track, not added\n"
               "to the total); render = prior heatmaps. Images are read before timing.\n";
}

// Per-frame stage means of one pass.
struct Pass {
  std::map<std::string, double> ms;
};

const std::vector<std::string> kStages = {"preprocess", "network", "decode", "track", "pnp", "render", "total"};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double at = q * double(v.size() - 1);
  const size_t lo = size_t(at), hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (at - double(lo)) * (v[hi] - v[lo]);
}

}  // namespace

int main(int argc, char** argv) {
  std::string sequence_dir, mode = "full";
  EvaluationOptions options;
  options.network = "";
  options.preload_images = true;
  options.num_threads = 1;
  int runs = 5, warmup = 3;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::runtime_error("missing value after " + a);
        return argv[++i];
      };
      if (a == "--sequence") sequence_dir = value();
      else if (a == "--model") options.model_path = value(), options.network = "onnx";
      else if (a == "--description") options.description_path = value();
      else if (a == "--network") options.network = value();
      else if (a == "--runs") runs = std::max(1, std::stoi(value()));
      else if (a == "--threads") options.num_threads = std::stoi(value());
      else if (a == "--flip-test") options.flip_test = flipTestFromName(value());
      else if (a == "--sparse-heads") options.sparse_heads = std::stoi(value()) != 0;
      else if (a == "--max-frames") options.max_frames = std::stoi(value());
      else if (a == "--warmup") warmup = std::max(0, std::stoi(value()));
      else if (a == "--mode") mode = value();
      else if (a == "--sim-input-size") options.sim_input_size = std::stoi(value());
      else if (a == "-h" || a == "--help") return usage(), 0;
      else throw std::runtime_error("unknown option " + a);
    }
    if (sequence_dir.empty()) throw std::runtime_error("--sequence is required");
    if (options.network.empty()) throw std::runtime_error("give --model X.onnx or --network simulated");
    if (options.network == "onnx" && options.model_path.empty()) throw std::runtime_error("onnx needs --model");
    if (mode != "full" && mode != "frame_by_frame") throw std::runtime_error("--mode: full or frame_by_frame");
  } catch (const std::exception& e) {
    std::cerr << "benchmark_pipeline: " << e.what() << "\n";
    usage();
    return 2;
  }
  if (options.num_threads > 0) cv::setNumThreads(options.num_threads);

  Sequence sequence;
  std::string error;
  if (!loadSequence(sequence_dir, &sequence, &error)) {
    std::cerr << "benchmark_pipeline: " << error << "\n";
    return 1;
  }
  std::unique_ptr<EvalNetwork> network = makeEvalNetwork(options, &error);
  if (!network || !network->beginSequence(sequence, sequence_dir, options.sim_seed, &error)) {
    std::cerr << "benchmark_pipeline: " << error << "\n";
    return 1;
  }
  const int num_frames = options.max_frames >= 0 ? std::min<int>(options.max_frames, sequence.frames.size())
                                                 : int(sequence.frames.size());
  if (num_frames == 0) {
    std::cerr << "benchmark_pipeline: no frames\n";
    return 1;
  }
  const bool onnx = options.network == "onnx";
  const bool full = mode == "full";
  const CameraIntrinsics& camera = sequence.camera;
  const Letterbox letterbox = network->letterbox();
  const Decoder decoder(options.core);
  const PriorRenderer renderer(options.core);
  const CuboidPnP pnp(inImagePx(options.core, 1.0 / letterbox.inputPerImagePx()));

  // One pass: a fresh tracker and network state, frames in order.
  auto pass = [&](int frames, Pass* out) -> bool {
    if (!network->beginSequence(sequence, sequence_dir, options.sim_seed, &error)) return false;
    Tracker tracker(network->paramsFor(options.core));
    PriorHeatmaps prior;
    bool has_prior = false;
    Heads heads;
    std::map<int, CuboidPose> previous_pose;  // by track id: the tracker's warm start
    std::map<std::string, double> sum;
    for (int k = 0; k < frames; ++k) {
      const Clock::time_point t_net = Clock::now();
      if (!network->infer(k, full && has_prior ? &prior : nullptr, &heads, &error)) return false;
      const double infer_ms = msSince(t_net);
      const InferenceStats stats = network->lastStats();
      const double preprocess_ms = onnx ? stats.preprocess_ms : 0.0;
      const double network_ms = onnx ? stats.forward_ms + stats.copy_ms : infer_ms;

      const Clock::time_point t_decode = Clock::now();
      const std::vector<Detection> detections = decoder.decode(heads, letterbox);
      const double decode_ms = msSince(t_decode);

      double track_ms = 0.0, pnp_ms = 0.0, render_ms = 0.0;
      if (full) {
        const Clock::time_point t_track = Clock::now();
        const std::vector<Track>& tracks = tracker.step(detections, camera, letterbox);
        track_ms = msSince(t_track);
        // The PnP share of track: the same solves again, warm-started as the tracker does.
        const Clock::time_point t_pnp = Clock::now();
        for (const Track& t : tracks) {
          CornerMask use;
          for (int i = 0; i < kNumCorners; ++i) use[i] = t.corner_confidence[i] >= options.core.pnp_min_confidence;
          const auto it = previous_pose.find(t.id);
          const CuboidPose* guess = it != previous_pose.end() && it->second.valid ? &it->second : nullptr;
          pnp.solve(t.corner_px, t.corner_sigma_px, use, t.dimensions_rel, camera, guess);
        }
        pnp_ms = msSince(t_pnp);
        previous_pose.clear();
        for (const Track& t : tracks) previous_pose[t.id] = t.pose;
        const Clock::time_point t_render = Clock::now();
        renderer.render(tracks, letterbox, &prior);
        has_prior = true;
        render_ms = msSince(t_render);
      } else {
        const Clock::time_point t_pnp = Clock::now();
        for (const Detection& d : detections) solveDetection(d, camera, letterbox, options.core);
        pnp_ms = msSince(t_pnp);
      }
      sum["preprocess"] += preprocess_ms;
      sum["network"] += network_ms;
      sum["decode"] += decode_ms;
      sum["track"] += track_ms;
      sum["pnp"] += pnp_ms;
      sum["render"] += render_ms;
      // PnP is inside track for the full tracker.
      sum["total"] += preprocess_ms + network_ms + decode_ms + track_ms + render_ms + (full ? 0.0 : pnp_ms);
    }
    if (out)
      for (const std::string& s : kStages) out->ms[s] = sum[s] / frames;
    return true;
  };

  if (warmup > 0 && !pass(std::min(warmup, num_frames), nullptr)) {
    std::cerr << "benchmark_pipeline: " << error << "\n";
    return 1;
  }
  std::vector<Pass> passes(runs);
  for (int r = 0; r < runs; ++r) {
    if (!pass(num_frames, &passes[r])) {
      std::cerr << "benchmark_pipeline: " << error << "\n";
      return 1;
    }
  }

  std::printf("benchmark_pipeline: %s, mode %s, %d frames %dx%d, input %dx%d, %d runs, %d OpenCV threads\n",
              network->describe().c_str(), mode.c_str(), num_frames, camera.width, camera.height,
              letterbox.inputWidth(), letterbox.inputHeight(), runs, cv::getNumThreads());
  std::printf("%-11s %9s %9s %9s %9s %9s  (ms per frame; per-run means over the frames)\n", "stage", "median",
              "IQR", "min", "max", "p25-p75");
  for (const std::string& s : kStages) {
    std::vector<double> v;
    for (const Pass& p : passes) v.push_back(p.ms.at(s));
    const double q25 = quantile(v, 0.25), q75 = quantile(v, 0.75);
    std::printf("%-11s %9.3f %9.3f %9.3f %9.3f  %.3f-%.3f\n", s.c_str(), quantile(v, 0.5), q75 - q25,
                *std::min_element(v.begin(), v.end()), *std::max_element(v.begin(), v.end()), q25, q75);
  }
  std::vector<double> fps;
  for (const Pass& p : passes) fps.push_back(p.ms.at("total") > 0 ? 1000.0 / p.ms.at("total") : 0.0);
  std::printf("fps         median %.1f  (min %.1f, max %.1f) over %d runs\n", quantile(fps, 0.5),
              *std::min_element(fps.begin(), fps.end()), *std::max_element(fps.begin(), fps.end()), runs);
  return 0;
}
