// Speed of the tracking step (SPEC 4): Tracker::step for 1 and 5 objects and
// young vs old tracks (must be flat in age), CuboidPnP alone, and the whole
// per-frame path without the network: decode + fuse + track + PnP + render.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "centerpose_track/core/cuboid_pnp.h"
#include "centerpose_track/core/decoder.h"
#include "centerpose_track/core/prior_renderer.h"
#include "centerpose_track/core/simulated_network.h"
#include "centerpose_track/core/tracker.h"

using namespace centerpose_track;

namespace {

constexpr int kCycle = 64;  // frames of precomputed input, a closed motion loop

CameraIntrinsics camera() { return CameraIntrinsics::pinhole(640, 480, 500, 320, 240); }
const Letterbox kLetterbox(640, 480, 512);  // 0.8 input px per image px

const Eigen::Vector3d kDims(0.8, 1.0, 0.6);

// Object k of n at frame f: spread across the image, circling slowly.
Eigen::Isometry3d objectPose(int k, int n, int f) {
  const double phase = 2.0 * M_PI * f / kCycle;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(0.5 + 0.3 * k + 0.1 * std::sin(phase), Eigen::Vector3d::UnitY()))
                   .toRotationMatrix();
  const double x = n == 1 ? 0.0 : -2.4 + 4.8 * k / (n - 1);
  T.translation() = Eigen::Vector3d(x + 0.2 * std::cos(phase), 0.3 * (k % 2) + 0.2 * std::sin(phase), 6.0);
  return T;
}

Keypoints2d project(const Eigen::Isometry3d& T) {
  Keypoints2d kp;
  projectCuboid(camera(), T, kDims, &kp);
  return kp;
}

// Noisy detections of n objects for each frame of the cycle.
std::vector<std::vector<Detection>> detectionCycle(int n) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 1.5);
  std::vector<std::vector<Detection>> frames(kCycle);
  for (int f = 0; f < kCycle; ++f)
    for (int k = 0; k < n; ++k) {
      const Keypoints2d now = project(objectPose(k, n, f)), before = project(objectPose(k, n, f - 1));
      Detection d;
      d.score = 0.9;
      Eigen::Vector2d lo = now[1], hi = now[1], lo_before = before[1], hi_before = before[1];
      for (int i = 0; i < kNumCorners; ++i) {
        d.corner_px[i] = now[i + 1] + Eigen::Vector2d(noise(rng), noise(rng));
        d.corner_sigma_px[i] = Eigen::Vector2d(1.5, 1.5);
        d.tracking_hp_px[i] = before[i + 1] - now[i + 1];
        lo = lo.cwiseMin(now[i + 1]);
        hi = hi.cwiseMax(now[i + 1]);
        lo_before = lo_before.cwiseMin(before[i + 1]);
        hi_before = hi_before.cwiseMax(before[i + 1]);
      }
      d.box_px << lo.x(), lo.y(), hi.x(), hi.y();
      d.center_px = 0.5 * (lo + hi);
      d.has_tracking = true;
      d.tracking_px = 0.5 * (lo_before + hi_before) - d.center_px;
      d.dimensions_rel = kDims;
      d.dimensions_sigma = Eigen::Vector3d::Constant(0.03);
      frames[f].push_back(d);
    }
  return frames;
}

// args: number of objects, track age (frames run before timing starts).
void BM_TrackerStep(benchmark::State& state) {
  const int n = int(state.range(0)), age = int(state.range(1));
  const auto frames = detectionCycle(n);
  const CameraIntrinsics cam = camera();
  Tracker tracker{CoreParams()};
  int f = 0;
  for (; f < age; ++f) tracker.step(frames[f % kCycle], cam, kLetterbox);
  for (auto _ : state) {
    const auto& tracks = tracker.step(frames[f++ % kCycle], cam, kLetterbox);
    benchmark::DoNotOptimize(tracks.data());
  }
  state.counters["tracks"] = double(tracker.tracks().size());
  state.counters["track_age"] = tracker.tracks().empty() ? 0.0 : double(tracker.tracks()[0].age);
}
BENCHMARK(BM_TrackerStep)->Args({1, 10})->Args({5, 10})->Args({1, 1000})->Args({5, 1000})->Unit(benchmark::kMicrosecond);

// arg: 0 = cold start, 1 = warm start from a nearby pose (tracking).
void BM_CuboidPnP(benchmark::State& state) {
  const bool warm = state.range(0) != 0;
  const CameraIntrinsics cam = camera();
  const auto frames = detectionCycle(1);
  CuboidPose guess;
  guess.valid = true;
  guess.T_camera_object = objectPose(0, 1, -1);
  CornerMask use;
  use.fill(true);
  const CuboidPnP pnp;
  int f = 0;
  for (auto _ : state) {
    const Detection& d = frames[f++ % kCycle][0];
    const CuboidPose pose = pnp.solve(d.corner_px, d.corner_sigma_px, use, d.dimensions_rel, cam, warm ? &guess : nullptr);
    benchmark::DoNotOptimize(pose.T_camera_object.data());
  }
}
BENCHMARK(BM_CuboidPnP)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// The frame without the network: decode + fuse (Decoder), track + PnP (Tracker),
// prior heatmaps for the next frame (PriorRenderer). arg: objects.
void BM_PipelineWithoutNetwork(benchmark::State& state) {
  const int n = int(state.range(0));
  const CameraIntrinsics cam = camera();
  const Letterbox letterbox(cam.width, cam.height, 512);
  SimulatedNetworkOptions options;
  options.seed = 9;
  SimulatedNetwork network(options);
  auto objects_at = [&](int f) {
    std::vector<EncoderObject> objects;
    for (int k = 0; k < n; ++k) {
      EncoderObject o;
      o.id = k;
      o.keypoints_px = project(objectPose(k, n, f));
      o.dimensions_m = kDims;
      objects.push_back(o);
    }
    return objects;
  };
  std::vector<Heads> heads(kCycle);
  for (int f = 0; f < kCycle; ++f) {
    const auto before = objects_at(f - 1);
    heads[f] = network.infer(objects_at(f), letterbox, &before);
  }
  const CoreParams params;
  const Decoder decoder(params);
  Tracker tracker(params);
  const PriorRenderer renderer(params);
  PriorHeatmaps prior;
  int f = 0;
  for (; f < 10; ++f) tracker.step(decoder.decode(heads[f % kCycle], letterbox), cam, kLetterbox);
  for (auto _ : state) {
    const std::vector<Detection> detections = decoder.decode(heads[f++ % kCycle], letterbox);
    const std::vector<Track>& tracks = tracker.step(detections, cam, kLetterbox);
    renderer.render(tracks, letterbox, &prior);
    benchmark::DoNotOptimize(prior.pre_hm.data.data());
  }
  state.counters["tracks"] = double(tracker.tracks().size());
}
BENCHMARK(BM_PipelineWithoutNetwork)->Arg(1)->Arg(5)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
