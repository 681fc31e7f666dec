// Speed of the Objectron 3D IoU (SPEC section 7): one oriented-box pair, the
// symmetric search (100 rotations) and the convex-hull cross-check.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "centerpose_track/eval/box_iou.h"
#include "centerpose_track/eval/metrics.h"

using namespace centerpose_track;

namespace {

// Overlapping pairs with random rotations, fixed seed.
std::vector<std::pair<OrientedBox, OrientedBox>> pairs(int n) {
  std::mt19937 rng(1);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> dim(0.5, 1.5), off(-0.4, 0.4);
  auto box = [&](double spread) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
    T.translation() = spread * Eigen::Vector3d(off(rng), off(rng), off(rng));
    return OrientedBox(T, Eigen::Vector3d(dim(rng), dim(rng), dim(rng)));
  };
  std::vector<std::pair<OrientedBox, OrientedBox>> out;
  for (int i = 0; i < n; ++i) out.emplace_back(box(0.0), box(1.0));
  return out;
}

void BM_Iou3d(benchmark::State& state) {
  const auto p = pairs(64);
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(iou3d(p[i].first, p[i].second));
    i = (i + 1) % p.size();
  }
}
BENCHMARK(BM_Iou3d);

void BM_SymmetricSearch100(benchmark::State& state) {
  const auto p = pairs(16);
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(bestIouAboutUpAxis(p[i].first, p[i].second, 100).iou);
    i = (i + 1) % p.size();
  }
}
BENCHMARK(BM_SymmetricSearch100)->Unit(benchmark::kMicrosecond);

void BM_ConvexHullOfIntersectionPoints(benchmark::State& state) {
  const auto p = pairs(16);
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(convexHullVolume(intersectionPoints(p[i].first, p[i].second), 1e-9));
    i = (i + 1) % p.size();
  }
}
BENCHMARK(BM_ConvexHullOfIntersectionPoints)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
