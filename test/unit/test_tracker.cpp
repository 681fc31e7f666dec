// The Tracker (SPEC 4) on simulated detections: projected ground-truth
// cuboids plus noise, no network. Association alone: test_association.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "tracker_simulation.h"

using namespace centerpose_track;
using namespace centerpose_track::tracker_simulation;



// ---------------------------------------------------------------------------
// Tracker
// ---------------------------------------------------------------------------

class TrackerSequenceTest : public ::testing::TestWithParam<std::tuple<AssociationMethod, bool>> {};

TEST_P(TrackerSequenceTest, IdsNeverSwapAndReturningObjectGetsNewId) {
  CoreParams params;
  params.association = std::get<0>(GetParam());
  const bool with_tracking = std::get<1>(GetParam());
  const CameraIntrinsics cam = testCamera();
  int gap_start = 0, gap_end = 0;
  const std::vector<SimObject> objects = crossingScene(params.max_age, &gap_start, &gap_end);
  Tracker tracker(params);
  std::mt19937 rng(99);
  std::map<int, int> object_of_id;  // track id -> simulated object
  std::map<int, std::set<int>> ids_of_object;
  int max_id_seen = 0;
  double sq_translation_error = 0.0;
  int n_pose = 0;
  bool overlapped = false;
  for (int frame = 1; frame <= 300; ++frame) {
    std::vector<Detection> detections;
    std::vector<int> source;
    for (size_t k = 0; k < objects.size(); ++k)
      if (objects[k].visible(frame)) {
        detections.push_back(simulateDetection(cam, objects[k], frame, Noise(), with_tracking, rng));
        source.push_back(int(k));
      }
    // The crossing really happens: A's and B's boxes overlap at some frame.
    const Eigen::Vector4d& ba = detections[0].box_px;
    const Eigen::Vector4d& bb = detections[1].box_px;
    overlapped |= ba[0] < bb[2] && bb[0] < ba[2] && ba[1] < bb[3] && bb[1] < ba[3] &&
                  (detections[0].center_px - detections[1].center_px).norm() < 40.0;
    const std::vector<Track>& tracks = tracker.step(detections, cam, kLetterbox);
    for (const Track& t : tracks) {
      ASSERT_TRUE(trackIsFinite(t)) << "frame " << frame << " id " << t.id;
      if (t.consecutive_misses > 0) continue;
      // The object this matched track sits on: nearest true centre.
      int nearest = -1;
      double nearest_d = 1e18;
      for (size_t k = 0; k < detections.size(); ++k) {
        const double dist = (detections[k].center_px - t.center_px).norm();
        if (dist < nearest_d) {
          nearest_d = dist;
          nearest = source[k];
        }
      }
      ASSERT_GE(nearest, 0);
      auto it = object_of_id.find(t.id);
      if (it == object_of_id.end()) {
        EXPECT_GT(t.id, max_id_seen) << "ids must strictly increase";
        max_id_seen = std::max(max_id_seen, t.id);
        object_of_id[t.id] = nearest;
        ids_of_object[nearest].insert(t.id);
      } else {
        EXPECT_EQ(it->second, nearest) << "id " << t.id << " swapped at frame " << frame;
      }
      if (t.output && frame > 10) {
        sq_translation_error +=
            (t.pose.T_camera_object.translation() - objects[nearest].pose(frame).translation()).squaredNorm();
        ++n_pose;
      }
    }
  }
  EXPECT_TRUE(overlapped);
  EXPECT_EQ(ids_of_object[0].size(), 1u);
  EXPECT_EQ(ids_of_object[1].size(), 1u);
  // C: same id over the 3-frame gap, a new one after the long gap.
  EXPECT_EQ(ids_of_object[2].size(), 2u);
  ASSERT_GT(n_pose, 600);
  EXPECT_LT(std::sqrt(sq_translation_error / n_pose), 0.1);  // height units, at 5-7 units away
}

INSTANTIATE_TEST_SUITE_P(Association, TrackerSequenceTest,
                         ::testing::Values(std::make_tuple(AssociationMethod::kGreedy, true),
                                           std::make_tuple(AssociationMethod::kHungarian, true),
                                           std::make_tuple(AssociationMethod::kGreedy, false)));

TEST(TrackerTest, DeadTrackIsRemovedAfterMaxAgeMisses) {
  CoreParams params;
  const CameraIntrinsics cam = testCamera();
  int a, b;
  const SimObject object = crossingScene(params.max_age, &a, &b)[2];
  Tracker tracker(params);
  std::mt19937 rng(1);
  for (int f = 1; f <= 5; ++f) tracker.step({simulateDetection(cam, object, f, Noise(), true, rng)}, cam, kLetterbox);
  ASSERT_EQ(tracker.tracks().size(), 1u);
  EXPECT_EQ(tracker.tracks()[0].state, TrackState::kConfirmed);
  for (int miss = 1; miss <= params.max_age; ++miss) {
    tracker.step({}, cam, kLetterbox);
    ASSERT_EQ(tracker.tracks().size(), 1u) << "miss " << miss;
    EXPECT_EQ(tracker.tracks()[0].state, TrackState::kCoasting);
    EXPECT_EQ(tracker.tracks()[0].consecutive_misses, miss);
  }
  tracker.step({}, cam, kLetterbox);
  EXPECT_TRUE(tracker.tracks().empty());
}

TEST(TrackerTest, FilteringReducesCornerJitterOnStaticObject) {
  const CameraIntrinsics cam = testCamera();
  int a, b;
  SimObject object = crossingScene(5, &a, &b)[0];
  object.pose = [](int) { return uprightPose(Eigen::Vector3d(0.2, 0.1, 5.0), 0.5); };
  for (bool filtered : {true, false}) {
    CoreParams params;
    params.use_kalman_filter = params.use_dimension_filter = filtered;
    // Q = I (the reference) follows 1.5 px noise closely (jitter only x0.77);
    // a static object wants a small process noise.
    params.process_noise_px2 = 0.0032;  // [input px^2]: 0.005 image px^2 at kLetterbox's 0.8
    Tracker tracker(params);
    std::mt19937 rng(8);
    CornerArray truth;
    Eigen::Vector2d c;
    Eigen::Vector4d box;
    projectBox(cam, object.pose(0), object.dims_rel, &truth, &c, &box);
    double sq = 0.0;
    int n = 0;
    for (int f = 1; f <= 120; ++f) {
      const Detection d = simulateDetection(cam, object, f, Noise(), true, rng);
      const std::vector<Track>& tracks = tracker.step({d}, cam, kLetterbox);
      ASSERT_EQ(tracks.size(), 1u);
      if (!filtered) {
        for (int i = 0; i < kNumCorners; ++i) EXPECT_EQ(tracks[0].corner_px[i], d.corner_px[i]);
        EXPECT_EQ(tracks[0].dimensions_rel, d.dimensions_rel);
      }
      if (f > 20)
        for (int i = 0; i < kNumCorners; ++i, ++n) sq += (tracks[0].corner_px[i] - truth[i]).squaredNorm();
    }
    const double rms = std::sqrt(sq / n);
    const double raw_rms = std::sqrt(2.0) * Noise().corner_px;
    if (filtered) EXPECT_LT(rms, 0.5 * raw_rms);
    else EXPECT_NEAR(rms, raw_rms, 0.2 * raw_rms);
  }
}

TEST(TrackerTest, NonFiniteDetectionsNeverGiveNonFiniteTracks) {
  const CameraIntrinsics cam = testCamera();
  int a, b;
  const std::vector<SimObject> objects = crossingScene(5, &a, &b);
  Tracker tracker{CoreParams()};
  std::mt19937 rng(17);
  std::uniform_int_distribution<int> pick(0, 7);
  const double nan = std::nan(""), inf = std::numeric_limits<double>::infinity();
  for (int f = 1; f <= 100; ++f) {
    std::vector<Detection> detections;
    for (const SimObject& o : objects) detections.push_back(simulateDetection(cam, o, f, Noise(), true, rng));
    Detection& d = detections[f % 3];
    switch (f % 8) {
      case 0: d.corner_px[pick(rng)].x() = nan; break;
      case 1: d.corner_sigma_px[pick(rng)].y() = inf; break;
      case 2: d.tracking_hp_px[pick(rng)] = Eigen::Vector2d(nan, inf); break;
      case 3: d.dimensions_rel.x() = nan; d.dimensions_sigma.z() = nan; break;
      case 4: d.center_px.x() = nan; break;
      case 5: for (auto& p : d.corner_px) p = Eigen::Vector2d(nan, nan); break;
      case 6: d.score = nan; break;
      default: d.tracking_px.y() = inf; d.score = nan; break;
    }
    for (const Track& t : tracker.step(detections, cam, kLetterbox)) {
      ASSERT_TRUE(trackIsFinite(t)) << "frame " << f << " id " << t.id;
      EXPECT_TRUE(!t.output || t.pose.valid);
    }
  }
  // A detection with nothing usable starts no output.
  Detection empty = simulateDetection(cam, objects[0], 1, Noise(), false, rng);
  for (auto& p : empty.corner_px) p = Eigen::Vector2d(nan, nan);
  Tracker fresh{CoreParams()};
  const std::vector<Track>& tracks = fresh.step({empty}, cam, kLetterbox);
  ASSERT_EQ(tracks.size(), 1u);
  EXPECT_FALSE(tracks[0].output);
  EXPECT_TRUE(trackIsFinite(tracks[0]));
}

// The output gate (SPEC 4.7): a box with good corners is out from its first
// frame (tentative until confirm_hits), one whose corners are uncertain (the
// wrong boxes of a confused network) stays out while they are, and the same
// holds for the same scene in pixels twice as large (the gate reads input px),
// with the tracker's defaults and with the lower gate tried for the shipped
// model (models/README.md, "Tracker constants").
TEST(TrackerTest, AGoodTrackIsOutAtOnceAndAnUncertainOneStaysOut) {
  int a, b;
  const SimObject object = crossingScene(5, &a, &b)[0];
  CoreParams lower_gate;
  lower_gate.process_noise_px2 = 0.32;
  lower_gate.pnp_min_confidence = 0.05;
  lower_gate.output_min_mean_confidence = 0.1;
  for (const CoreParams& params : {CoreParams(), lower_gate}) {
    for (int zoom : {1, 2}) {
      SCOPED_TRACE("zoom " + std::to_string(zoom) + ", gate " + std::to_string(params.output_min_mean_confidence));
      CameraIntrinsics cam = testCamera();
      cam.width *= zoom, cam.height *= zoom, cam.fx *= zoom, cam.fy *= zoom, cam.cx *= zoom, cam.cy *= zoom;
      const Letterbox letterbox(cam.width, cam.height, 512);
      for (double sigma_input_px : {1.2, 20.0}) {
        Noise noise;
        noise.corner_px = sigma_input_px / letterbox.inputPerImagePx();
        noise.tracking_px *= zoom;
        Tracker tracker{params};
        std::mt19937 rng(5);
        int first_out = -1, frames_out = 0;
        for (int f = 1; f <= 8; ++f) {
          const std::vector<Track>& tracks = tracker.step({simulateDetection(cam, object, f, noise, true, rng)}, cam,
                                                          letterbox);
          ASSERT_EQ(tracks.size(), 1u);
          if (sigma_input_px < 2.0) {
            ASSERT_TRUE(tracks[0].pose.valid) << "frame " << f;
          }
          EXPECT_EQ(tracks[0].state, f < CoreParams().confirm_hits ? TrackState::kTentative : TrackState::kConfirmed);
          if (tracks[0].output) {
            ++frames_out;
            if (first_out < 0) first_out = f;
          }
        }
        if (sigma_input_px < 2.0) {
          EXPECT_EQ(first_out, 1) << "good corners: out from the first frame";
          EXPECT_EQ(frames_out, 8);
        } else {
          EXPECT_EQ(frames_out, 0) << "uncertain corners: never out";
        }
      }
    }
  }
}

// The vouching rule (output_min_score, set by the shipped model's description):
// a new track whose fused corner std still keeps it below the gate (5 input px
// per axis: k about 0.05 at its first view) is out from its first frame when
// its detection scores at least output_min_score, one frame later without the
// rule or with a lower score; corners more uncertain than twice the
// confidence's zero point over the track's first views stay out whatever the
// score, and after them the gate alone decides (20 input px: never out). In
// input px: the same at twice the image size.
TEST(TrackerTest, AConfidentDetectionVouchesForItsTrackButNotForAnyCorners) {
  int a, b;
  const SimObject object = crossingScene(5, &a, &b)[0];
  // First frame out (0: never) and frames out of 8.
  auto run = [&](double min_score, double score, double sigma_input_px, int zoom, int* frames_out) {
    CoreParams params;
    params.output_min_score = min_score;
    CameraIntrinsics cam = testCamera();
    cam.width *= zoom, cam.height *= zoom, cam.fx *= zoom, cam.fy *= zoom, cam.cx *= zoom, cam.cy *= zoom;
    const Letterbox letterbox(cam.width, cam.height, 512);
    Noise noise;
    noise.corner_px = sigma_input_px / letterbox.inputPerImagePx();
    noise.tracking_px *= zoom;
    Tracker tracker{params};
    std::mt19937 rng(5);
    int first_out = 0;
    *frames_out = 0;
    for (int f = 1; f <= 8; ++f) {
      Detection d = simulateDetection(cam, object, f, noise, true, rng);
      d.score = score;
      const std::vector<Track>& tracks = tracker.step({d}, cam, letterbox);
      EXPECT_EQ(tracks.size(), 1u);
      if (tracks.empty() || !tracks[0].output) continue;
      EXPECT_TRUE(tracks[0].pose.valid);
      ++*frames_out;
      if (first_out == 0) first_out = f;
    }
    return first_out;
  };
  for (int zoom : {1, 2}) {
    SCOPED_TRACE("zoom " + std::to_string(zoom));
    int frames_out = 0;
    EXPECT_EQ(run(0.6, 0.9, 5.0, zoom, &frames_out), 1) << "vouched for from its first frame";
    EXPECT_EQ(frames_out, 8);
    const int without_rule = run(1.01, 0.9, 5.0, zoom, &frames_out);
    EXPECT_GT(without_rule, 1) << "the gate alone holds it back";
    EXPECT_EQ(run(0.6, 0.5, 5.0, zoom, &frames_out), without_rule) << "a score below the bar vouches for nothing";
    EXPECT_EQ(run(0.6, 0.99, 20.0, zoom, &frames_out), 0) << "uncertain corners: never out";
    EXPECT_EQ(frames_out, 0);
  }
}

// After its first views, a track that is out stays out while its detections
// vouch for it (score at least output_min_score, corner std within 2 a) and its
// fused corners' confidence is still under the gate: no gap of a few frames.
// Once a detection is weak, the gate alone decides again, and a track that is
// not out is not vouched for after its first views.
TEST(TrackerTest, ATrackThatIsOutStaysOutWhileItsDetectionsVouchForIt) {
  int a, b;
  const SimObject object = crossingScene(5, &a, &b)[0];
  CoreParams params;
  params.output_min_score = 0.6;
  const CameraIntrinsics cam = testCamera();
  const Letterbox letterbox(cam.width, cam.height, 512);
  Noise noise;
  noise.corner_px = 9.0 / letterbox.inputPerImagePx();  // input px per axis: 12.7 in all, k = 0 at a = 7.2, 2 a = 14.4
  // Out per frame, for detection scores given per frame.
  auto run = [&](const std::vector<double>& scores) {
    Tracker tracker{params};
    std::mt19937 rng(5);
    std::vector<bool> out;
    for (size_t f = 0; f < scores.size(); ++f) {
      Detection d = simulateDetection(cam, object, int(f) + 1, noise, true, rng);
      d.score = scores[f];
      const std::vector<Track>& tracks = tracker.step({d}, cam, letterbox);
      EXPECT_EQ(tracks.size(), 1u);
      out.push_back(!tracks.empty() && tracks[0].output);
    }
    return out;
  };
  const std::vector<bool> strong = run(std::vector<double>(10, 0.9));
  for (int f = 0; f < 10; ++f) EXPECT_TRUE(strong[f]) << "frame " << f + 1;
  // Weak from frame 4 (after the first views): out while vouched, then held back;
  // strong again at frame 7: not out before, so not vouched for (from frame 8
  // the fused corners pass the gate on their own).
  const std::vector<bool> dip = run({0.9, 0.9, 0.9, 0.5, 0.5, 0.5, 0.9, 0.9, 0.9, 0.9});
  for (int f = 0; f < 3; ++f) EXPECT_TRUE(dip[f]) << "frame " << f + 1;
  for (int f = 3; f < 7; ++f) EXPECT_FALSE(dip[f]) << "frame " << f + 1;
  EXPECT_TRUE(dip[9]);
}

// What every front end checks (the node's core/ parameters, evaluate and
// track_video flags): a confidence whose zero point is not above its 1 - c
// point would make k grow with the corner std.
TEST(TrackerTest, TheFrontEndsRejectConfidenceConstantsTheWrongWayRound) {
  EXPECT_EQ(coreParamsError(CoreParams()), nullptr);
  for (const auto& ab : {std::make_pair(3.0, 4.0), std::make_pair(3.0, 3.0), std::make_pair(2.0, 0.0),
                         std::make_pair(std::nan(""), 1.0)}) {
    CoreParams p;
    p.confidence_a = ab.first;
    p.confidence_b = ab.second;
    const char* error = coreParamsError(p);
    ASSERT_NE(error, nullptr) << ab.first << ", " << ab.second;
    EXPECT_NE(std::string(error).find("confidence_a > confidence_b > 0"), std::string::npos);
  }
}

// prior_every_n_frames: 1 feeds the prior on every frame (the paper), n on
// frames n - 1, 2n - 1, ... since the reset (frame 0 has no prior anyway).
TEST(TrackerTest, ThePriorGoesInOnOneFrameInN) {
  for (const int n : {1, 2, 3}) {
    CoreParams p;
    p.prior_every_n_frames = n;
    std::string pattern;
    for (int k = 0; k < 7; ++k) pattern += p.priorOnFrame(k) ? 'P' : '-';
    EXPECT_EQ(pattern, n == 1 ? "PPPPPPP" : n == 2 ? "-P-P-P-" : "--P--P-") << n;
  }
}

// Every numeric constant has its range (a node parameter or a flag set to a
// negative variance or NaN would otherwise give silent NaN corners), and the
// documented sentinels still run.
TEST(TrackerTest, TheFrontEndsRejectEveryConstantOutOfItsRange) {
  using Set = void (*)(CoreParams&);
  const std::pair<const char*, Set> bad[] = {
      {"hm_hp_thresh", [](CoreParams& p) { p.hm_hp_thresh = -0.1; }},
      {"hm_corner_max_dist", [](CoreParams& p) { p.hm_corner_max_dist = 0.0; }},
      {"soft_nms_sigma", [](CoreParams& p) { p.soft_nms_sigma = std::nan(""); }},
      {"box_nms_iou", [](CoreParams& p) { p.box_nms_iou = -1.0; }},
      {"default_scale_sigma", [](CoreParams& p) { p.default_scale_sigma = 0.0; }},
      {"half_turn_track_after", [](CoreParams& p) { p.half_turn_track_after = -1; }},
      {"process_noise_px2", [](CoreParams& p) { p.process_noise_px2 = -0.032; }},
      {"velocity_variance_px2", [](CoreParams& p) { p.velocity_variance_px2 = INFINITY; }},
      {"confidence_c", [](CoreParams& p) { p.confidence_c = 1.0; }},
      {"pnp_min_confidence", [](CoreParams& p) { p.pnp_min_confidence = 1.5; }},
      {"output_min_mean_confidence", [](CoreParams& p) { p.output_min_mean_confidence = std::nan(""); }},
      {"output_min_score", [](CoreParams& p) { p.output_min_score = -0.5; }},
      {"confidence_w_score", [](CoreParams& p) { p.confidence.hits = std::nan(""); }},
      {"pnp_retry_rms_px", [](CoreParams& p) { p.pnp_retry_rms_px = -1.0; }},
      {"prior_min_overlap", [](CoreParams& p) { p.prior_min_overlap = 0.0; }},
      {"prior_min_score", [](CoreParams& p) { p.prior_min_score = 2.0; }},
      {"prior_every_n_frames", [](CoreParams& p) { p.prior_every_n_frames = 0; }},
      {"prior_corner_peak_scale", [](CoreParams& p) { p.prior_corner_peak_scale = 0.0; }},
      {"prior_corner_peak_scale", [](CoreParams& p) { p.prior_corner_peak_scale = std::nan(""); }},
  };
  for (const auto& [name, set] : bad) {
    CoreParams p;
    set(p);
    const char* error = coreParamsError(p);
    ASSERT_NE(error, nullptr) << name;
    EXPECT_NE(std::string(error).find(name), std::string::npos) << error;
  }
  CoreParams sentinels;
  sentinels.hm_hp_thresh = 2.0;                  // displacement corners only
  sentinels.box_nms_iou = 1.5;                   // no suppression
  sentinels.output_min_score = 1.01;             // the vouching rule off
  sentinels.output_min_mean_confidence = -1.0;   // no output gate
  sentinels.pnp_min_confidence = 0.0;            // every corner in PnP
  EXPECT_EQ(coreParamsError(sentinels), nullptr);
}

TEST(TrackerTest, InitialisedTracksKeepTheirIdsAndPoses) {
  const CameraIntrinsics cam = testCamera();
  int a, b;
  const std::vector<SimObject> objects = crossingScene(5, &a, &b);
  Tracker tracker{CoreParams()};
  std::vector<TrackInit> inits;
  for (const SimObject& o : objects) {
    TrackInit init;
    init.T_camera_object = o.pose(0);
    init.dimensions_rel = o.dims_rel;
    inits.push_back(init);
  }
  tracker.initialise(inits, cam, kLetterbox);
  ASSERT_EQ(tracker.tracks().size(), 3u);
  std::vector<int> ids;
  for (size_t k = 0; k < 3; ++k) {
    const Track& t = tracker.tracks()[k];
    ids.push_back(t.id);
    EXPECT_TRUE(t.output);
    EXPECT_LT((t.pose.T_camera_object.translation() - objects[k].pose(0).translation()).norm(), 1e-6);
  }
  std::mt19937 rng(2);
  for (int f = 1; f <= 30; ++f) {
    std::vector<Detection> detections;
    for (const SimObject& o : objects) detections.push_back(simulateDetection(cam, o, f, Noise(), true, rng));
    tracker.step(detections, cam, kLetterbox);
  }
  ASSERT_EQ(tracker.tracks().size(), 3u);
  for (size_t k = 0; k < 3; ++k) EXPECT_EQ(tracker.tracks()[k].id, ids[k]);
  // After reset, ids go on increasing.
  tracker.reset();
  tracker.step({simulateDetection(cam, objects[0], 31, Noise(), true, rng)}, cam, kLetterbox);
  ASSERT_EQ(tracker.tracks().size(), 1u);
  EXPECT_GT(tracker.tracks()[0].id, *std::max_element(ids.begin(), ids.end()));
}

TEST(TrackerTest, SolveDetectionRecoversTheDetectionsPose) {
  const CameraIntrinsics cam = testCamera();
  int a, b;
  const SimObject object = crossingScene(5, &a, &b)[1];
  std::mt19937 rng(3);
  Noise exact;
  exact.corner_px = 1e-9;
  exact.tracking_px = 0.0;
  exact.dims = 0.0;
  const Detection d = simulateDetection(cam, object, 50, exact, false, rng);
  const CuboidPose pose = solveDetection(d, cam, kLetterbox, CoreParams());
  ASSERT_TRUE(pose.valid);
  EXPECT_LT((pose.T_camera_object.translation() - object.pose(50).translation()).norm(), 1e-6);
}


TEST(BoxConfidenceTest, TheLogisticModelOfItsInputs) {
  const Eigen::Vector3d dims(0.5, 1.0, 2.0);
  // Width: 0.1 / 0.5 = 0.2 relative, depth 0.1 / 2 = 0.05; the height's std is ignored.
  const Eigen::Vector3d sigma(0.1, 5.0, 0.1);
  CuboidPose pose;
  pose.valid = true;
  pose.reprojection_error_px = 2.0;
  const Eigen::Vector4d box(10, 20, 40, 60);  // diagonal 50 px
  const ConfidenceInputs in = confidenceInputs(0.8, dims, sigma, pose, box, 9);
  EXPECT_DOUBLE_EQ(in.shape_sigma_rel, 0.2);
  EXPECT_DOUBLE_EQ(in.fit_error_rel, 0.04);
  const ConfidenceWeights w{0.5, -2.0, -1.0, -0.5, -3.0};
  const double z = 0.5 * std::log(0.8 / 0.2) - 2.0 * std::log(0.2) - 1.0 * std::log(0.04) - 0.5 * std::log(9.0) - 3.0;
  EXPECT_NEAR(boxConfidence(in, w), 1.0 / (1.0 + std::exp(-z)), 1e-12);
  // Weights 1, 0, 0, 0, 0: the detection score itself.
  EXPECT_NEAR(boxConfidence(in, {1, 0, 0, 0, 0}), 0.8, 1e-12);
  // The defaults rank a surer shape, a better fit and (at one shape std) a score higher.
  const ConfidenceWeights d;
  ConfidenceInputs better = in;
  better.shape_sigma_rel = 0.1;
  EXPECT_GT(boxConfidence(better, d), boxConfidence(in, d));
  better = in;
  better.fit_error_rel = 0.02;
  EXPECT_GT(boxConfidence(better, d), boxConfidence(in, d));
  better = in;
  better.score = 0.9;
  EXPECT_GT(boxConfidence(better, d), boxConfidence(in, d));
  // A zero std or error is floored, not a log of 0; non-finite inputs give 0.
  ConfidenceInputs exact = in;
  exact.fit_error_rel = 0.0;
  EXPECT_TRUE(std::isfinite(boxConfidence(exact, d)));
  EXPECT_LT(boxConfidence(exact, d), 1.0);
  ConfidenceInputs bad = in;
  bad.score = std::nan("");
  EXPECT_EQ(boxConfidence(bad, d), 0.0);
  pose.valid = false;
  EXPECT_EQ(boxConfidence(confidenceInputs(0.8, dims, sigma, pose, box, 9), d), 0.0);
  EXPECT_EQ(boxConfidence(confidenceInputs(0.8, dims, Eigen::Vector3d(std::nan(""), 0, 0), CuboidPose{true}, box, 9), d),
            0.0);
}

TEST(TrackerTest, ConfidenceFollowsTheFilteredShapeUncertainty) {
  const CameraIntrinsics cam = testCamera();
  int a, b;
  const SimObject object = crossingScene(5, &a, &b)[0];
  for (bool score_only : {true, false}) {
    CoreParams params;
    if (score_only) params.confidence = {1, 0, 0, 0, 0};
    Tracker tracker(params);
    std::mt19937 rng(4);
    std::vector<double> confidence;
    for (int f = 1; f <= 20; ++f) {
      tracker.step({simulateDetection(cam, object, f, Noise(), true, rng)}, cam, kLetterbox);
      ASSERT_EQ(tracker.tracks().size(), 1u);
      const Track& t = tracker.tracks()[0];
      ASSERT_TRUE(t.pose.valid);
      EXPECT_NEAR(t.confidence,
                  boxConfidence(confidenceInputs(t.score, t.dimensions_rel, t.dimensions_sigma, t.pose, t.box_px, t.hits),
                                params.confidence),
                  1e-12);
      EXPECT_EQ(t.hits, f);
      confidence.push_back(t.confidence);
    }
    if (score_only) {
      EXPECT_NEAR(confidence.back(), 0.9, 1e-9);  // the detections' score
    } else {
      // The dimension filter grows surer with every view, and so does the confidence.
      EXPECT_LT(confidence.front(), confidence.back());
      EXPECT_GT(confidence.front(), 0.0);
      EXPECT_LT(confidence.back(), 1.0);
    }
  }
}
