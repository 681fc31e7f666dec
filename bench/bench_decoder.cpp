// Speed of the per-frame detection path: Decoder::decode on simulated heads
// (SPEC section 2) and PriorRenderer::render (SPEC section 5).
#include <benchmark/benchmark.h>

#include <vector>

#include "centerpose_track/core/decoder.h"
#include "centerpose_track/core/prior_renderer.h"
#include "centerpose_track/core/simulated_network.h"

using namespace centerpose_track;

namespace {

constexpr int kImageWidth = 640, kImageHeight = 480;

// n objects on a grid across a 640x480 image, each a box-shaped cuboid.
std::vector<EncoderObject> objects(int n) {
  std::vector<EncoderObject> out;
  for (int k = 0; k < n; ++k) {
    const double x0 = 30 + 120 * k, y0 = 60 + 50 * (k % 3), x1 = x0 + 100, y1 = y0 + 140;
    EncoderObject o;
    o.id = k;
    o.dimensions_m = Eigen::Vector3d(0.2, 0.3, 0.25);
    const Eigen::Vector2d c(0.5 * (x0 + x1), 0.5 * (y0 + y1));
    for (int i = 1; i <= 8; ++i) {
      const auto& s = kKeypointSigns[i];
      Eigen::Vector2d p(s[0] < 0 ? x0 : x1, s[1] < 0 ? y1 : y0);
      if (s[2] < 0) p = c + 0.7 * (p - c) + Eigen::Vector2d(8, -6);
      o.keypoints_px[i] = p;
    }
    out.push_back(o);
  }
  return out;
}

// args: number of objects, network input size (heads = input / 4).
void BM_Decode(benchmark::State& state) {
  const int n = int(state.range(0)), input = int(state.range(1));
  const Letterbox L(kImageWidth, kImageHeight, input);
  SimulatedNetworkOptions opt;
  opt.seed = 3;
  SimulatedNetwork net(opt);
  const auto now = objects(n);
  const Heads heads = net.infer(now, L, &now);
  const Decoder decoder{CoreParams()};
  size_t found = 0;
  for (auto _ : state) {
    auto dets = decoder.decode(heads, L);
    found = dets.size();
    benchmark::DoNotOptimize(dets.data());
  }
  state.counters["detections"] = double(found);
  state.counters["head_side"] = L.outputWidth();
}
BENCHMARK(BM_Decode)->Args({1, 512})->Args({5, 512})->Args({1, 256})->Args({5, 256})->Unit(benchmark::kMicrosecond);

// args: number of tracks, network input size.
void BM_PriorRender(benchmark::State& state) {
  const int n = int(state.range(0)), input = int(state.range(1));
  const Letterbox L(kImageWidth, kImageHeight, input);
  std::vector<Track> tracks;
  for (const EncoderObject& o : objects(n)) {
    Track t;
    t.id = o.id;
    t.score = 0.8;
    Eigen::Vector2d lo = o.keypoints_px[1], hi = o.keypoints_px[1];
    for (int i = 1; i <= 8; ++i) {
      lo = lo.cwiseMin(o.keypoints_px[i]);
      hi = hi.cwiseMax(o.keypoints_px[i]);
      t.corner_px[i - 1] = o.keypoints_px[i];
      t.corner_confidence[i - 1] = 0.7;
    }
    t.box_px << lo, hi;
    t.center_px = 0.5 * (lo + hi);
    tracks.push_back(t);
  }
  const PriorRenderer renderer{CoreParams()};
  PriorHeatmaps prior;
  for (auto _ : state) {
    renderer.render(tracks, L, &prior);  // buffers reused, as the tracker does
    benchmark::DoNotOptimize(prior.pre_hm.data.data());
  }
}
BENCHMARK(BM_PriorRender)->Args({5, 512})->Args({5, 256})->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
