// HeadEncoder targets (docs/head_targets.md), the CornerNet radius and Gaussian
// blobs, and the SimulatedNetwork's noise model.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "centerpose_track/core/camera.h"
#include "centerpose_track/core/decoder.h"
#include "centerpose_track/core/head_encoder.h"
#include "centerpose_track/core/heatmap_drawing.h"
#include "centerpose_track/core/simulated_network.h"

using namespace centerpose_track;

namespace {

// An axis-aligned "cuboid" whose 8 corners project onto a given image box:
// front corners (odd) on the box, back corners (even) shrunk towards the centre.
EncoderObject boxObject(int id, double x0, double y0, double x1, double y1) {
  EncoderObject o;
  o.id = id;
  o.dimensions_m = Eigen::Vector3d(0.3, 0.6, 0.9);
  const Eigen::Vector2d c(0.5 * (x0 + x1), 0.5 * (y0 + y1));
  for (int i = 1; i <= 8; ++i) {
    const auto& s = kKeypointSigns[i];
    Eigen::Vector2d p(s[0] < 0 ? x0 : x1, s[1] < 0 ? y1 : y0);
    if (s[2] < 0) p = c + 0.6 * (p - c);
    o.keypoints_px[i] = p;
  }
  o.keypoints_px[0] = c;
  return o;
}

}  // namespace

TEST(HeatmapDrawingTest, GaussianRadiusMatchesHandComputedValue) {
  // h = 10, w = 20, m = 0.7: r1 = 28.7734, r2 = 55.6905, r3 = (-42 + sqrt(2436)) / 2 = 3.67793.
  EXPECT_NEAR(gaussianRadius(10, 20, 0.7), 3.6779253585, 1e-9);
  // h = 40, w = 30: r3 = (-98 + sqrt(98^2 + 16 * 0.7 * 0.3 * 1200)) / 2 = 9.38664.
  EXPECT_NEAR(gaussianRadius(40, 30, 0.7), 9.3866423080, 1e-9);
  // Integer radius takes the ceil of the box first: (9.2, 19.1) -> (10, 20) -> 3.
  EXPECT_EQ(heatmapRadius(9.2, 19.1, 0.7), 3);
  EXPECT_EQ(heatmapRadius(100, 60, 0.7), 20);
  EXPECT_EQ(heatmapRadius(0.0, 0.0, 0.7), 0);
}

TEST(HeatmapDrawingTest, BlobHasPeakSigmaAndSupportOfTheRadius) {
  const int W = 32, H = 24, r = 3;
  std::vector<float> plane(W * H, 0.0f);
  drawGaussian(plane.data(), W, H, 10, 12, r, 0.8f);
  const double s = (2 * r + 1) / 6.0;
  EXPECT_FLOAT_EQ(plane[12 * W + 10], 0.8f);
  EXPECT_NEAR(plane[12 * W + 12], 0.8 * std::exp(-4.0 / (2 * s * s)), 1e-6);
  EXPECT_NEAR(plane[14 * W + 11], 0.8 * std::exp(-5.0 / (2 * s * s)), 1e-6);
  EXPECT_GT(plane[15 * W + 13], 0.0f);   // |dx| = |dy| = r: inside the square grid
  EXPECT_EQ(plane[12 * W + 14], 0.0f);   // |dx| = r + 1
  EXPECT_EQ(plane[8 * W + 10], 0.0f);    // |dy| = r + 1
  // Per-pixel max: a weaker blob on top changes nothing at the peak, and
  // clipping at the border does not crash.
  drawGaussian(plane.data(), W, H, 10, 12, r, 0.5f);
  EXPECT_FLOAT_EQ(plane[12 * W + 10], 0.8f);
  drawGaussian(plane.data(), W, H, 0, 0, 5, 1.0f);
  drawGaussian(plane.data(), W, H, -100, 5, 5, 1.0f);
  EXPECT_FLOAT_EQ(plane[0], 1.0f);
}

TEST(HeadEncoderTest, WritesTargetsAtTheCentreCell) {
  const Letterbox L(512, 512, 512);  // 4 image px per cell
  const EncoderObject o = boxObject(7, 100.0, 60.0, 221.0, 181.0);
  const Heads heads = HeadEncoder().encode({o}, L);
  // Box in cells: (25, 15) - (55.25, 45.25); centre (40.125, 30.125).
  const int cx = 40, cy = 30;
  EXPECT_FLOAT_EQ(heads.get(head::kHm).at(0, cy, cx), 1.0f);
  EXPECT_NEAR(heads.get(head::kReg).at(0, cy, cx), 0.125, 1e-6);
  EXPECT_NEAR(heads.get(head::kReg).at(1, cy, cx), 0.125, 1e-6);
  EXPECT_NEAR(heads.get(head::kWh).at(0, cy, cx), 30.25, 1e-5);
  EXPECT_NEAR(heads.get(head::kWh).at(1, cy, cx), 30.25, 1e-5);
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector2d q = o.keypoints_px[i + 1] / 4.0;
    EXPECT_NEAR(heads.get(head::kHps).at(2 * i, cy, cx), q.x() - cx, 1e-5);
    EXPECT_NEAR(heads.get(head::kHps).at(2 * i + 1, cy, cx), q.y() - cy, 1e-5);
    const int kx = int(std::floor(q.x())), ky = int(std::floor(q.y()));
    EXPECT_FLOAT_EQ(heads.get(head::kHmHp).at(i, ky, kx), 1.0f) << "corner " << i + 1;
    EXPECT_NEAR(heads.get(head::kHpOffset).at(0, ky, kx), q.x() - kx, 1e-6);
    EXPECT_NEAR(heads.get(head::kHpOffset).at(1, ky, kx), q.y() - ky, 1e-6);
    EXPECT_EQ(heads.get(maskName(head::kHpOffset)).at(0, ky, kx), 1.0f);
  }
  EXPECT_NEAR(heads.get(head::kScale).at(0, cy, cx), 0.5, 1e-6);
  EXPECT_NEAR(heads.get(head::kScale).at(1, cy, cx), 1.0, 1e-6);
  EXPECT_NEAR(heads.get(head::kScale).at(2, cy, cx), 1.5, 1e-6);
  // Radius of the (ceil'd) 31 x 31 box; the blob's edge is exactly r cells away.
  const int r = heatmapRadius(30.25, 30.25, 0.7);
  ASSERT_GT(r, 0);
  EXPECT_GT(heads.get(head::kHm).at(0, cy, cx + r), 0.0f);
  EXPECT_EQ(heads.get(head::kHm).at(0, cy, cx + r + 1), 0.0f);
  // Masks only at the centre cell; uncertainty heads decodable.
  for (const char* name : {head::kWh, head::kReg, head::kHps, head::kScale}) {
    const HeadTensor& m = heads.get(maskName(name));
    double total = 0;
    for (float v : m.data) total += v;
    EXPECT_EQ(total, 1.0) << name;
    EXPECT_EQ(m.at(0, cy, cx), 1.0f) << name;
  }
  const HeadEncoderOptions opt;
  EXPECT_NEAR(heads.get(head::kHpsUncertainty).at(5, cy, cx),
              std::log(kUncertaintyLambda * opt.hps_sigma_cells * opt.hps_sigma_cells), 1e-5);
  EXPECT_NEAR(heads.get(head::kScaleUncertainty).at(1, cy, cx),
              std::log(kUncertaintyLambda * opt.scale_sigma * opt.scale_sigma), 1e-5);
}

TEST(HeadEncoderTest, SkipsBarelyVisibleObjectsEntirely) {
  const Letterbox L(640, 480, 512);
  EncoderObject o = boxObject(1, 100, 100, 300, 250);
  o.visible_fraction = 0.05;
  const Heads heads = HeadEncoder().encode({o}, L);
  for (const auto& kv : heads.tensors)
    for (float v : kv.second.data) ASSERT_EQ(v, 0.0f) << kv.first;
}

TEST(HeadEncoderTest, CornersOutsideTheHeadMapGetNoHeatmapButKeepDisplacement) {
  const Letterbox L(512, 512, 512);
  const EncoderObject o = boxObject(1, -40.0, 100.0, 80.0, 200.0);  // left corners off-image
  const Heads heads = HeadEncoder().encode({o}, L);
  // Box clipped to x >= 0: (0, 25) - (20, 50), centre (10, 37.5).
  EXPECT_FLOAT_EQ(heads.get(head::kHm).at(0, 37, 10), 1.0f);
  EXPECT_NEAR(heads.get(head::kWh).at(0, 37, 10), 20.0, 1e-5);
  // Corner 2 (front, on the box) at x = -10 cells; corner 1 (back) at x = -4 cells.
  EXPECT_NEAR(heads.get(head::kHps).at(2, 37, 10), -10.0 - 10.0, 1e-5);
  EXPECT_NEAR(heads.get(head::kHps).at(0, 37, 10), -4.0 - 10.0, 1e-5);
  for (int j : {0, 1, 2, 3}) {  // corners 1-4 have x < 0: no blob at all
    const float* plane = heads.get(head::kHmHp).channel(j);
    EXPECT_EQ(*std::max_element(plane, plane + 128 * 128), 0.0f) << "corner " << j + 1;
  }
  EXPECT_FLOAT_EQ(heads.get(head::kHmHp).at(5, 50, 20), 1.0f);  // corner 6 at (80, 200) px
}

TEST(HeadEncoderTest, TrackingTargetsPointToThePreviousFrame) {
  const Letterbox L(512, 512, 512);
  const EncoderObject now = boxObject(3, 100, 100, 200, 180);
  const EncoderObject before = boxObject(3, 92, 108, 192, 188);
  const EncoderObject other = boxObject(4, 300, 300, 400, 400);
  const std::vector<EncoderObject> previous = {before};
  const Heads heads = HeadEncoder().encode({now, other}, L, &previous);
  // Current centre (37.5, 35) -> cell (37, 35); previous centre (35.5, 37).
  EXPECT_NEAR(heads.get(head::kTracking).at(0, 35, 37), 35.5 - 37, 1e-6);
  EXPECT_NEAR(heads.get(head::kTracking).at(1, 35, 37), 37.0 - 35, 1e-6);
  for (int i = 0; i < 8; ++i) {
    EXPECT_NEAR(heads.get(head::kTrackingHp).at(2 * i, 35, 37), -2.0, 1e-5);
    EXPECT_NEAR(heads.get(head::kTrackingHp).at(2 * i + 1, 35, 37), 2.0, 1e-5);
  }
  EXPECT_EQ(heads.get(maskName(head::kTracking)).at(0, 35, 37), 1.0f);
  // Object 4 is new: tracking mask 0, tracking 0.
  EXPECT_EQ(heads.get(maskName(head::kTracking)).at(0, 87, 87), 0.0f);
  EXPECT_EQ(heads.get(head::kTracking).at(0, 87, 87), 0.0f);
  EXPECT_EQ(heads.get(head::kHm).at(0, 87, 87), 1.0f);
}

TEST(SimulatedNetworkTest, NoiseMatchesItsPredictedUncertainty) {
  const Letterbox L(640, 480, 512);
  SimulatedNetworkOptions opt;
  opt.seed = 42;
  opt.displacement_sigma_px = 3.0;
  opt.heatmap_sigma_px = 0.0;
  opt.dimension_sigma = 0.05;
  SimulatedNetwork net(opt);
  Decoder decoder{CoreParams()};
  const EncoderObject o = boxObject(1, 200, 150, 420, 330);
  double sum_sq = 0.0, sum_dim_sq = 0.0;
  int n = 0, frames = 0;
  Heads heads;  // reused: the in-place overload
  for (int f = 0; f < 200; ++f) {
    net.infer({o}, L, nullptr, &heads);
    const auto dets = decoder.decode(heads, L);
    ASSERT_EQ(dets.size(), 1u);
    ++frames;
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector2d e = dets[0].corner_disp_px[i] - o.keypoints_px[i + 1];
      sum_sq += e.squaredNorm();
      n += 2;
      EXPECT_NEAR(dets[0].corner_disp_sigma_px[i].x(), 3.0, 1e-3);
    }
    sum_dim_sq += (dets[0].dimensions_rel - Eigen::Vector3d(0.5, 1.0, 1.5)).squaredNorm();
    EXPECT_NEAR(dets[0].dimensions_sigma.z(), 0.05, 1e-5);
  }
  EXPECT_NEAR(std::sqrt(sum_sq / n), 3.0, 0.2);
  EXPECT_NEAR(std::sqrt(sum_dim_sq / (3 * frames)), 0.05, 0.006);
}

TEST(SimulatedNetworkTest, SameSeedSameHeadsAndMissesAndFalsePeaks) {
  const Letterbox L(640, 480, 256);
  const std::vector<EncoderObject> objects = {boxObject(1, 50, 50, 250, 200), boxObject(2, 350, 200, 600, 450)};
  SimulatedNetworkOptions opt;
  opt.seed = 5;
  SimulatedNetwork a(opt), b(opt);
  const Heads ha = a.infer(objects, L), hb = b.infer(objects, L);
  EXPECT_EQ(ha.get(head::kHps).data, hb.get(head::kHps).data);
  EXPECT_EQ(ha.get(head::kHmHp).data, hb.get(head::kHmHp).data);
  EXPECT_FALSE(ha.has(maskName(head::kHps)));

  Decoder decoder{CoreParams()};
  opt.miss_probability = 1.0;
  SimulatedNetwork missing(opt);
  EXPECT_TRUE(decoder.decode(missing.infer(objects, L), L).empty());

  opt.miss_probability = 0.0;
  opt.false_peak_probability = 1.0;
  opt.false_peak_min_score = 0.7;
  opt.false_peak_max_score = 0.8;
  SimulatedNetwork ghost(opt);
  const auto dets = decoder.decode(ghost.infer({}, L), L);
  ASSERT_EQ(dets.size(), 1u);
  EXPECT_GE(dets[0].score, 0.7);
  EXPECT_LE(dets[0].score, 0.8);
}

TEST(SimulatedNetworkTest, LaplaceNoiseHasTheRequestedStd) {
  const Letterbox L(512, 512, 512);
  SimulatedNetworkOptions opt;
  opt.distribution = NoiseDistribution::kLaplace;
  opt.sigma_in_cells = true;
  opt.displacement_sigma_px = 0.8;  // cells here
  SimulatedNetwork net(opt);
  const EncoderObject o = boxObject(1, 100, 100, 300, 260);
  const HeadEncoder clean_encoder;
  const Heads clean = clean_encoder.encode({o}, L);
  double sum_sq = 0.0, sum_abs = 0.0;
  int n = 0;
  Heads h;
  for (int f = 0; f < 300; ++f) {
    net.infer({o}, L, nullptr, &h);
    for (int k = 0; k < 16; ++k) {
      const double e = h.get(head::kHps).at(k, 45, 50) - clean.get(head::kHps).at(k, 45, 50);
      sum_sq += e * e;
      sum_abs += std::abs(e);
      ++n;
    }
  }
  EXPECT_NEAR(std::sqrt(sum_sq / n), 0.8, 0.05);
  // Laplace: E|e| = b = sigma / sqrt(2) (a Gaussian would give sigma sqrt(2/pi)).
  EXPECT_NEAR(sum_abs / n, 0.8 / std::sqrt(2.0), 0.02);
}
