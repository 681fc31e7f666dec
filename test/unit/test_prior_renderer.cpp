// PriorRenderer (SPEC section 5): blob peaks carry the track score and corner
// confidence, blob radii follow the CornerNet radius of the box in input pixels.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "centerpose_track/core/prior_renderer.h"

using namespace centerpose_track;

namespace {

// SPEC section 5 / docs/head_targets.md step 4, written out independently.
int specRadius(double h, double w) {
  h = std::ceil(h);
  w = std::ceil(w);
  const double m = 0.7;
  const double r1 = ((h + w) + std::sqrt((h + w) * (h + w) - 4 * w * h * (1 - m) / (1 + m))) / 2;
  const double r2 = (2 * (h + w) + std::sqrt(4 * (h + w) * (h + w) - 16 * (1 - m) * w * h)) / 2;
  const double r3 = (-2 * m * (h + w) + std::sqrt(4 * m * m * (h + w) * (h + w) - 16 * m * (m - 1) * w * h)) / 2;
  return std::max(0, int(std::floor(std::min({r1, r2, r3}))));
}

Track makeTrack(double score, const Eigen::Vector4d& box_px) {
  Track t;
  t.score = score;
  t.box_px = box_px;
  t.center_px = 0.5 * (box_px.head<2>() + box_px.tail<2>());
  for (int i = 0; i < kNumCorners; ++i) {
    const auto& s = kKeypointSigns[i + 1];
    t.corner_px[i] = Eigen::Vector2d(s[0] < 0 ? box_px[0] : box_px[2], s[1] < 0 ? box_px[3] : box_px[1]);
    if (s[2] < 0) t.corner_px[i] = t.center_px + 0.5 * (t.corner_px[i] - t.center_px);
    t.corner_confidence[i] = 0.3 + 0.08 * i;
  }
  return t;
}

float at(const HeadTensor& t, int c, const Eigen::Vector2d& input_px) {
  return t.at(c, int(std::floor(input_px.y())), int(std::floor(input_px.x())));
}

// One track drawn at the letterbox L: planes of the input's size, the centre
// blob peaks at the score, each corner blob at its confidence.
void expectPeaksAreScoreAndConfidence(const Letterbox& L, const Track& t) {
  const PriorHeatmaps prior = PriorRenderer(CoreParams()).render({t}, L);
  ASSERT_EQ(prior.pre_hm.channels, 1);
  ASSERT_EQ(prior.pre_hm_hp.channels, 8);
  for (const HeadTensor* plane : {&prior.pre_hm, &prior.pre_hm_hp}) {
    ASSERT_EQ(plane->height, L.inputHeight());
    ASSERT_EQ(plane->width, L.inputWidth());
  }
  EXPECT_FLOAT_EQ(at(prior.pre_hm, 0, L.imageToInput(t.center_px)), float(t.score));
  EXPECT_FLOAT_EQ(*std::max_element(prior.pre_hm.data.begin(), prior.pre_hm.data.end()), float(t.score));
  const int area = L.inputWidth() * L.inputHeight();
  for (int j = 0; j < kNumCorners; ++j) {
    // The pose is not valid: corners come from corner_px.
    EXPECT_FLOAT_EQ(at(prior.pre_hm_hp, j, L.imageToInput(t.corner_px[j])), float(t.corner_confidence[j]));
    const float* plane = prior.pre_hm_hp.channel(j);
    EXPECT_FLOAT_EQ(*std::max_element(plane, plane + area), float(t.corner_confidence[j])) << "corner " << j + 1;
  }
}

}  // namespace

TEST(PriorRendererTest, PeaksAreTrackScoreAndCornerConfidence) {
  expectPeaksAreScoreAndConfidence(Letterbox(640, 480, 512), makeTrack(0.83, Eigen::Vector4d(100, 120, 300, 280)));
}

// A non-square input (H x W planes); the box reaches the image's bottom edge,
// so its lower corners land in the last input rows, not off the plane.
TEST(PriorRendererTest, RendersAtANonSquareInput) {
  const Letterbox L(640, 480, cv::Size(256, 192));
  const Track t = makeTrack(0.9, Eigen::Vector4d(200, 300, 400, 470));
  double lowest_row = 0.0;
  for (const Eigen::Vector2d& c : t.corner_px) lowest_row = std::max(lowest_row, L.imageToInput(c).y());
  EXPECT_GT(lowest_row, 185.0);
  EXPECT_LT(lowest_row, 192.0);
  expectPeaksAreScoreAndConfidence(L, t);
}

TEST(PriorRendererTest, RadiusIsTheCornerNetRadiusOfTheBoxInInputPixels) {
  for (int input : {512, 256}) {
    const Letterbox L(640, 480, input);
    const Track t = makeTrack(1.0, Eigen::Vector4d(200, 100, 380, 340));
    const PriorHeatmaps prior = PriorRenderer(CoreParams()).render({t}, L);
    const double scale = L.inputPerImagePx();
    const int r = specRadius(240 * scale, 180 * scale);
    ASSERT_GT(r, 2);
    const Eigen::Vector2d c = L.imageToInput(t.center_px);
    const int cx = int(std::floor(c.x())), cy = int(std::floor(c.y()));
    const double s = (2 * r + 1) / 6.0;
    EXPECT_NEAR(prior.pre_hm.at(0, cy, cx + r), std::exp(-r * r / (2 * s * s)), 1e-6) << input;
    EXPECT_NEAR(prior.pre_hm.at(0, cy - 1, cx - 2), std::exp(-5.0 / (2 * s * s)), 1e-6) << input;
    EXPECT_EQ(prior.pre_hm.at(0, cy, cx + r + 1), 0.0f) << input;
    EXPECT_EQ(prior.pre_hm.at(0, cy - r - 1, cx), 0.0f) << input;
  }
}

TEST(PriorRendererTest, DrawsOnlyTracksAboveTheMinimumScore) {
  const Letterbox L(640, 480, 256);
  const PriorHeatmaps prior =
      PriorRenderer(CoreParams()).render({makeTrack(0.09, Eigen::Vector4d(100, 100, 200, 200))}, L);
  EXPECT_EQ(*std::max_element(prior.pre_hm.data.begin(), prior.pre_hm.data.end()), 0.0f);
  EXPECT_EQ(*std::max_element(prior.pre_hm_hp.data.begin(), prior.pre_hm_hp.data.end()), 0.0f);
}

// By default the corner blobs sit at the filtered corners even with a valid
// pose (the reprojection would feed the filtered dimensions back); SPEC 5's
// reprojected corners with prior_at_filtered_corners off.
TEST(PriorRendererTest, CornersAtTheFilteredCornersOrReprojectedFromThePose) {
  const Letterbox L(640, 480, 512);
  Track t = makeTrack(0.9, Eigen::Vector4d(100, 100, 300, 300));
  t.pose.valid = true;
  for (int i = 1; i <= 8; ++i) t.reprojected_px[i] = t.corner_px[i - 1] + Eigen::Vector2d(20, -15);
  CoreParams reprojected_params;
  reprojected_params.prior_at_filtered_corners = false;
  const PriorHeatmaps filtered = PriorRenderer(CoreParams()).render({t}, L);
  const PriorHeatmaps reprojected = PriorRenderer(reprojected_params).render({t}, L);
  for (int j = 0; j < kNumCorners; ++j) {
    const float k = float(t.corner_confidence[j]);
    EXPECT_FLOAT_EQ(at(filtered.pre_hm_hp, j, L.imageToInput(t.corner_px[j])), k);
    EXPECT_LT(at(filtered.pre_hm_hp, j, L.imageToInput(t.reprojected_px[j + 1])), k);
    EXPECT_FLOAT_EQ(at(reprojected.pre_hm_hp, j, L.imageToInput(t.reprojected_px[j + 1])), k);
    EXPECT_LT(at(reprojected.pre_hm_hp, j, L.imageToInput(t.corner_px[j])), k);
  }
  EXPECT_EQ(filtered.pre_hm.data, reprojected.pre_hm.data);  // the centre blob does not change
}

// prior_corner_peak_scale weakens the corner blobs alone: peaks s x k at the
// same places with the same radius; the centre blob stays at the score.
TEST(PriorRendererTest, CornerPeakScaleScalesTheCornerBlobsOnly) {
  const Letterbox L(640, 480, cv::Size(256, 192));
  const Track t = makeTrack(0.8, Eigen::Vector4d(150, 120, 380, 330));
  CoreParams half;
  half.prior_corner_peak_scale = 0.5;
  const PriorHeatmaps full = PriorRenderer(CoreParams()).render({t}, L);
  const PriorHeatmaps weak = PriorRenderer(half).render({t}, L);
  EXPECT_EQ(full.pre_hm.data, weak.pre_hm.data);
  ASSERT_EQ(full.pre_hm_hp.data.size(), weak.pre_hm_hp.data.size());
  size_t drawn = 0;
  for (size_t i = 0; i < full.pre_hm_hp.data.size(); ++i) {
    EXPECT_NEAR(weak.pre_hm_hp.data[i], 0.5f * full.pre_hm_hp.data[i], 1e-6f) << i;
    drawn += full.pre_hm_hp.data[i] > 0.0f;
  }
  EXPECT_GT(drawn, size_t(8 * 9));  // every corner drew a blob, not a point
  for (int j = 0; j < kNumCorners; ++j)
    EXPECT_FLOAT_EQ(at(weak.pre_hm_hp, j, L.imageToInput(t.corner_px[j])), 0.5f * float(t.corner_confidence[j]));
}

TEST(PriorRendererTest, OverlappingTracksCombineByMaxAndBuffersAreReused) {
  const Letterbox L(640, 480, 512);
  const Track a = makeTrack(0.5, Eigen::Vector4d(100, 100, 300, 300));
  Track b = makeTrack(1.7, Eigen::Vector4d(110, 100, 310, 300));  // score clamped to 1
  const PriorRenderer renderer{CoreParams()};
  PriorHeatmaps prior;
  renderer.render({a, b}, L, &prior);
  const float* data_before = prior.pre_hm.data.data();
  EXPECT_FLOAT_EQ(*std::max_element(prior.pre_hm.data.begin(), prior.pre_hm.data.end()), 1.0f);
  EXPECT_FLOAT_EQ(at(prior.pre_hm, 0, L.imageToInput(a.center_px)),
                  std::max(0.5f, at(renderer.render({b}, L).pre_hm, 0, L.imageToInput(a.center_px))));
  // Rendering nothing into the same buffers clears them, without reallocating.
  renderer.render({}, L, &prior);
  EXPECT_EQ(prior.pre_hm.data.data(), data_before);
  EXPECT_EQ(*std::max_element(prior.pre_hm.data.begin(), prior.pre_hm.data.end()), 0.0f);
  // Non-finite positions draw nothing and do not crash.
  b.box_px[0] = NAN;
  b.corner_px[2] = Eigen::Vector2d(INFINITY, 3.0);
  renderer.render({b}, L, &prior);
  for (float v : prior.pre_hm_hp.data) ASSERT_TRUE(std::isfinite(v) && v >= 0.0f && v <= 1.0f);
}
