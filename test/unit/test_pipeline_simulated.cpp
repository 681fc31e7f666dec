// The whole ROS-free path without a trained model: SimulatedNetwork (HeadEncoder
// targets + noise) -> Decoder (SPEC 2) -> Tracker (SPEC 4) -> PriorRenderer
// (SPEC 5): less jitter than frame-by-frame decoding, and no NaN anywhere.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "centerpose_track/core/decoder.h"
#include "centerpose_track/core/prior_renderer.h"
#include "centerpose_track/core/simulated_network.h"
#include "centerpose_track/core/tracker.h"

using namespace centerpose_track;

namespace {

CameraIntrinsics testCamera() { return CameraIntrinsics::pinhole(640, 480, 500, 320, 240); }

const Eigen::Vector3d kDimensionsM(0.16, 0.2, 0.12);

Eigen::Isometry3d staticPose() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitY()))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.15, 0.1, 5.0);  // height units (h = 1)
  return T;
}

std::vector<EncoderObject> staticScene(const CameraIntrinsics& cam) {
  EncoderObject o;
  o.id = 0;
  o.dimensions_m = kDimensionsM;
  EXPECT_TRUE(projectCuboid(cam, staticPose(), relativeDimensions(kDimensionsM), &o.keypoints_px));
  return {o};
}

// Running mean and variance of the 16 corner coordinates over frames.
struct CornerJitter {
  int n = 0;
  Eigen::Matrix<double, 16, 1> sum = Eigen::Matrix<double, 16, 1>::Zero();
  Eigen::Matrix<double, 16, 1> sum_sq = Eigen::Matrix<double, 16, 1>::Zero();
  void add(const Keypoints2d& keypoints_px) {
    for (int i = 0; i < kNumCorners; ++i) {
      sum.segment<2>(2 * i) += keypoints_px[i + 1];
      sum_sq.segment<2>(2 * i) += keypoints_px[i + 1].cwiseAbs2();
    }
    ++n;
  }
  // RMS over coordinates of the std over frames.
  double rmsStd() const {
    const Eigen::Matrix<double, 16, 1> mean = sum / n;
    return std::sqrt(((sum_sq / n) - mean.cwiseAbs2()).mean());
  }
};

bool finiteTrack(const Track& t) {
  bool ok = t.center_px.allFinite() && t.box_px.allFinite() && t.dimensions_rel.allFinite() &&
            t.dimensions_sigma.allFinite() && std::isfinite(t.score);
  for (int i = 0; i < kNumCorners; ++i)
    ok = ok && t.corner_px[i].allFinite() && t.corner_sigma_px[i].allFinite() && std::isfinite(t.corner_confidence[i]);
  for (const auto& p : t.reprojected_px) ok = ok && p.allFinite();
  if (t.pose.valid) ok = ok && t.pose.T_camera_object.matrix().allFinite() && t.pose.covariance.allFinite();
  return ok;
}

// Frame-by-frame decoding vs the tracker on the same decoded detections of a
// static object; returns (tracker jitter, frame-by-frame jitter) in px.
std::pair<double, double> jitterRun(const CoreParams& params, int frames) {
  const CameraIntrinsics cam = testCamera();
  const Letterbox letterbox(cam.width, cam.height, 512);
  SimulatedNetworkOptions options;
  options.seed = 42;
  SimulatedNetwork network(options);
  const Decoder decoder(params);
  Tracker tracker(params);
  const PriorRenderer renderer(params);
  PriorHeatmaps prior;
  const std::vector<EncoderObject> scene = staticScene(cam);
  CornerJitter tracked, single;
  Heads heads;
  for (int f = 0; f < frames; ++f) {
    network.infer(scene, letterbox, &scene, &heads);
    const std::vector<Detection> detections = decoder.decode(heads, letterbox);
    EXPECT_EQ(detections.size(), 1u) << "frame " << f;
    const std::vector<Track>& tracks = tracker.step(detections, cam, letterbox);
    renderer.render(tracks, letterbox, &prior);
    if (f < 20 || detections.size() != 1 || tracks.size() != 1) continue;
    const CuboidPose pose = solveDetection(detections[0], cam, letterbox, params);
    Keypoints2d frame_px;
    if (!pose.valid || !tracks[0].output ||
        !projectCuboid(cam, pose.T_camera_object, detections[0].dimensions_rel, &frame_px)) {
      ADD_FAILURE() << "no pose at frame " << f;
      continue;
    }
    single.add(frame_px);
    tracked.add(tracks[0].reprojected_px);
  }
  EXPECT_EQ(tracker.tracks().size(), 1u);
  if (!tracker.tracks().empty()) {
    EXPECT_EQ(tracker.tracks()[0].id, 1);  // one track, never re-born
  }
  return {tracked.rmsStd(), single.rmsStd()};
}

}  // namespace

TEST(PipelineSimulatedTest, TrackerHalvesCornerJitterOfFrameByFrameDecoding) {
  // Q = I (the reference's process noise) smooths little at this noise level;
  // a static scene is the case for a small process noise.
  CoreParams params;
  params.process_noise_px2 = 0.0064;  // [input px^2]: 0.01 image px^2 at the letterbox's 0.8
  const auto [tracked, single] = jitterRun(params, 200);
  RecordProperty("tracker_jitter_px", std::to_string(tracked));
  RecordProperty("frame_by_frame_jitter_px", std::to_string(single));
  EXPECT_GT(single, 0.1);  // the simulated noise is really there
  EXPECT_LE(tracked, 0.5 * single) << "tracker " << tracked << " px, frame by frame " << single << " px";
}

TEST(PipelineSimulatedTest, DefaultParametersStillReduceJitter) {
  const auto [tracked, single] = jitterRun(CoreParams(), 150);
  RecordProperty("tracker_jitter_px", std::to_string(tracked));
  RecordProperty("frame_by_frame_jitter_px", std::to_string(single));
  EXPECT_LT(tracked, single) << "tracker " << tracked << " px, frame by frame " << single << " px";
}

TEST(PipelineSimulatedTest, NonFiniteHeadsNeverGiveNonFinitePoses) {
  const CameraIntrinsics cam = testCamera();
  const Letterbox letterbox(cam.width, cam.height, 512);
  SimulatedNetworkOptions options;
  options.seed = 7;
  SimulatedNetwork network(options);
  const CoreParams params;
  const Decoder decoder(params);
  Tracker tracker(params);
  const PriorRenderer renderer(params);
  PriorHeatmaps prior;
  const std::vector<EncoderObject> scene = staticScene(cam);
  const std::vector<std::string> names = {head::kHm, head::kWh, head::kHps, head::kReg, head::kHmHp,
                                          head::kHpOffset, head::kScale, head::kTracking, head::kTrackingHp,
                                          head::kHpsUncertainty, head::kScaleUncertainty};
  const float bad[3] = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                        -std::numeric_limits<float>::infinity()};
  std::mt19937 rng(3);
  int outputs = 0;
  for (int f = 0; f < 3 * int(names.size()) * 4; ++f) {
    Heads heads = network.infer(scene, letterbox, &scene);
    // The centre cell: the hm peak of the clean heads.
    HeadTensor& hm = heads.get(head::kHm);
    int peak = 0;
    for (int i = 1; i < hm.height * hm.width; ++i)
      if (hm.data[i] > hm.data[peak]) peak = i;
    const int py = peak / hm.width, px = peak % hm.width;
    // Every 4th frame clean (the track must survive), else poison one head: all
    // its channels at the centre cell, plus random cells.
    if (f % 4 != 0) {
      const std::string& name = names[(f / 4) % names.size()];
      ASSERT_TRUE(heads.has(name)) << name;
      HeadTensor& t = heads.get(name);
      const float value = bad[(f / 4 / names.size()) % 3];
      for (int c = 0; c < t.channels; ++c) t.at(c, py, px) = value;
      std::uniform_int_distribution<size_t> cell(0, t.data.size() - 1);
      for (int k = 0; k < 20; ++k) t.data[cell(rng)] = value;
    }
    const std::vector<Detection> detections = decoder.decode(heads, letterbox);
    const std::vector<Track>& tracks = tracker.step(detections, cam, letterbox);
    for (const Track& t : tracks) {
      ASSERT_TRUE(finiteTrack(t)) << "frame " << f;
      if (t.output) ++outputs;
    }
    renderer.render(tracks, letterbox, &prior);
    for (float v : prior.pre_hm.data) ASSERT_TRUE(std::isfinite(v));
    for (float v : prior.pre_hm_hp.data) ASSERT_TRUE(std::isfinite(v));
  }
  EXPECT_GT(outputs, 0);
}
