// Speed of the synthetic sequence renderer (issue 3): frames per second at
// 320x240 and 640x480 on one OpenCV thread, and the per-sequence scene setup.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "centerpose_track/render/photo_library.h"

#include "centerpose_track/render/scene_renderer.h"

using namespace centerpose_track::render;

namespace {

RenderOptions optionsFor(int width, int height, bool effects) {
  RenderOptions o;
  o.width = width;
  o.height = height;
  o.num_objects = 2;
  o.motion_blur = effects;
  o.sensor_noise = effects;
  return o;
}

void BM_RenderFrame(benchmark::State& state) {
  cv::setNumThreads(1);
  const SequenceRenderer renderer(optionsFor(int(state.range(0)), int(state.range(1)), state.range(2) != 0), 7);
  int index = 0;
  for (auto _ : state) {
    RenderedFrame frame = renderer.render(index++ % 300);
    benchmark::DoNotOptimize(frame.image_bgr.data);
  }
  state.counters["frames_per_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderFrame)->Args({320, 240, 0})->Args({320, 240, 1})->Args({640, 480, 0})->Unit(benchmark::kMillisecond);

// Domain randomisation: photos from $CPT_PHOTOS or data/photos (procedural
// stand-ins without them); eight seeds in turn, as scenes differ a lot in cost.
// range(2) = 0: the same eight seeds without domain randomisation.
std::shared_ptr<const PhotoLibrary> benchPhotos() {
  const char* env = std::getenv("CPT_PHOTOS");
  std::string error;
  return PhotoLibrary::load(env ? env : "data/photos", &error);
}

RenderOptions randomisedFor(int width, int height, bool randomised) {
  RenderOptions o = optionsFor(width, height, false);
  o.domain.enabled = randomised;
  if (randomised) o.domain.photos = benchPhotos();
  return o;
}

void BM_RenderFrameEightSeeds(benchmark::State& state) {
  cv::setNumThreads(1);
  const RenderOptions o = randomisedFor(int(state.range(0)), int(state.range(1)), state.range(2) != 0);
  std::vector<std::unique_ptr<SequenceRenderer>> renderers;
  for (uint64_t seed = 0; seed < 8; ++seed) renderers.push_back(std::make_unique<SequenceRenderer>(o, seed));
  int index = 0;
  for (auto _ : state) {
    RenderedFrame frame = renderers[index % 8]->render(index / 8 % 300);
    ++index;
    benchmark::DoNotOptimize(frame.image_bgr.data);
  }
  state.counters["frames_per_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderFrameEightSeeds)->Args({320, 240, 0})->Args({320, 240, 1})->Unit(benchmark::kMillisecond);

void BM_SceneSetupRandomised(benchmark::State& state) {
  cv::setNumThreads(1);
  const RenderOptions o = randomisedFor(320, 240, true);
  uint64_t seed = 0;
  for (auto _ : state) {
    const SequenceRenderer renderer(o, seed++);
    benchmark::DoNotOptimize(renderer.scene().objects.data());
  }
}
BENCHMARK(BM_SceneSetupRandomised)->Unit(benchmark::kMillisecond);

void BM_SceneSetup(benchmark::State& state) {
  cv::setNumThreads(1);
  uint64_t seed = 0;
  for (auto _ : state) {
    const SequenceRenderer renderer(optionsFor(320, 240, false), seed++);
    benchmark::DoNotOptimize(renderer.scene().objects.data());
  }
}
BENCHMARK(BM_SceneSetup)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
