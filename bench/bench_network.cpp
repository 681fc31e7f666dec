// Speed of the network stage (SPEC section 1): preprocessing a 640x480 frame to
// 256 and 512, frames of 320 x 240 to 1920 x 1080 to 256 (anti-aliased or not),
// the rgb8 -> bgr8 conversion at those sizes, the forward pass of the test fixtures, and of every shipped
// models/*.onnx (with its .yaml) at 1 and 2 threads.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "centerpose_track/core/onnx_network.h"
#include "centerpose_track/core/preprocess.h"

#ifndef CPT_SOURCE_DIR
#define CPT_SOURCE_DIR "."
#endif

namespace centerpose_track {
namespace {

namespace fs = std::filesystem;

// The repository root: $CPT_SOURCE_DIR, else the build's CPT_SOURCE_DIR, else the
// current directory (run it from the repository root).
fs::path sourceDir() {
  const char* env = std::getenv("CPT_SOURCE_DIR");
  return env ? fs::path(env) : fs::path(CPT_SOURCE_DIR);
}

cv::Mat frame640x480() {
  cv::Mat image(480, 640, CV_8UC3);
  cv::RNG(1).fill(image, cv::RNG::UNIFORM, 0, 256);
  return image;
}

// args: network input width, height.
void BM_Preprocess640x480(benchmark::State& state) {
  const cv::Size input_px(int(state.range(0)), int(state.range(1)));
  Preprocessor pre(input_px, 4, {{0.408, 0.447, 0.470}}, {{0.289, 0.274, 0.278}});
  const cv::Mat image = frame640x480();
  for (auto _ : state) benchmark::DoNotOptimize(pre.run(image).data);
}
BENCHMARK(BM_Preprocess640x480)->Args({256, 256})->Args({256, 192})->Args({512, 512})->Unit(benchmark::kMillisecond);

// The camera's image size, into the 256 input: the anti-aliased letterbox
// (pyrDown halvings, then the warp; arg 2 = 1) against the plain warp alone
// (0, which aliases above 512 px). args: image width, height, anti-aliased.
void BM_PreprocessImageSize(benchmark::State& state) {
  const cv::Size size(int(state.range(0)), int(state.range(1)));
  cv::Mat image(size, CV_8UC3);
  cv::RNG(1).fill(image, cv::RNG::UNIFORM, 0, 256);
  Preprocessor pre(cv::Size(256, 256), 4, {{0.408, 0.447, 0.470}}, {{0.289, 0.274, 0.278}});
  const Letterbox letterbox(size.width, size.height, 256);
  cv::Mat warped;
  for (auto _ : state) {
    if (state.range(2)) {
      benchmark::DoNotOptimize(pre.run(image).data);
    } else {
      cv::warpAffine(image, warped, letterbox.imageToInputAffine(), cv::Size(256, 256), cv::INTER_LINEAR);
      benchmark::DoNotOptimize(warped.data);
    }
  }
}
BENCHMARK(BM_PreprocessImageSize)
    ->Args({320, 240, 1})
    ->Args({640, 480, 0})
    ->Args({640, 480, 1})
    ->Args({1280, 720, 0})
    ->Args({1280, 720, 1})
    ->Args({1920, 1080, 0})
    ->Args({1920, 1080, 1})
    ->Unit(benchmark::kMillisecond);

// What the nodelet's cv_bridge step costs at the camera's size: an rgb8 frame
// converted to bgr8 (a bgr8 frame is shared, not copied), the work that a
// downscale before cv_bridge would save. args: image width, height.
void BM_Rgb8ToBgr8(benchmark::State& state) {
  cv::Mat rgb(int(state.range(1)), int(state.range(0)), CV_8UC3), bgr;
  cv::RNG(2).fill(rgb, cv::RNG::UNIFORM, 0, 256);
  for (auto _ : state) {
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    benchmark::DoNotOptimize(bgr.data);
  }
}
BENCHMARK(BM_Rgb8ToBgr8)->Args({640, 480})->Args({1280, 720})->Args({1920, 1080})->Unit(benchmark::kMillisecond);

// infer() on a 640x480 frame (preprocess + forward + copy) with a zero prior.
void runInfer(benchmark::State& state, const std::string& onnx, int threads) {
  OnnxNetworkOptions options;
  options.num_threads = threads;
  std::string error;
  auto net = OnnxNetwork::load(onnx, OnnxNetwork::descriptionPathFor(onnx), &error, options);
  if (!net) {
    state.SkipWithError(error.c_str());
    return;
  }
  const cv::Size s = net->inputPx();
  PriorHeatmaps prior{HeadTensor(1, s.height, s.width), HeadTensor(8, s.height, s.width)};
  const cv::Mat image = frame640x480();
  double forward_ms = 0.0, preprocess_ms = 0.0;
  for (auto _ : state) {
    InferenceStats stats;
    benchmark::DoNotOptimize(net->infer(image, &prior, &stats));
    forward_ms += stats.forward_ms;
    preprocess_ms += stats.preprocess_ms;
  }
  state.counters["forward_ms"] = forward_ms / double(state.iterations());
  state.counters["preprocess_ms"] = preprocess_ms / double(state.iterations());
  state.counters["input_width"] = s.width;
  state.counters["input_height"] = s.height;
}

void registerModelBenchmarks() {
  const fs::path root = sourceDir();
  for (const char* fixture : {"tiny_cpt", "tiny_cp"}) {
    const std::string onnx = (root / "test" / "data" / (std::string(fixture) + ".onnx")).string();
    benchmark::RegisterBenchmark(("BM_InferFixture/" + std::string(fixture)).c_str(),
                                 [onnx](benchmark::State& s) { runInfer(s, onnx, 1); })
        ->Unit(benchmark::kMillisecond);
  }
  const fs::path models = root / "models";
  if (!fs::is_directory(models)) return;
  for (const auto& entry : fs::directory_iterator(models)) {
    if (entry.path().extension() != ".onnx") continue;
    const std::string onnx = entry.path().string();
    for (int threads : {1, 2}) {
      benchmark::RegisterBenchmark(
          ("BM_InferShipped/" + entry.path().stem().string() + "/threads:" + std::to_string(threads)).c_str(),
          [onnx, threads](benchmark::State& s) { runInfer(s, onnx, threads); })
          ->Unit(benchmark::kMillisecond)
          ->MinTime(2.0);
    }
  }
}

}  // namespace
}  // namespace centerpose_track

int main(int argc, char** argv) {
  centerpose_track::registerModelBenchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
