// Relabelling in the tracker: detections a half or a quarter turn about up from
// their track (the same box in space, other corner labels) on simulated detections.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <utility>
#include <vector>

#include "tracker_simulation.h"

using namespace centerpose_track;
using namespace centerpose_track::tracker_simulation;

namespace {

// One box standing still 5 m ahead, and its projected corners.
SimObject stillObject(const CameraIntrinsics& cam, CornerArray* truth) {
  int a, b;
  SimObject object = crossingScene(5, &a, &b)[0];
  object.pose = [](int) { return uprightPose(Eigen::Vector3d(0.2, 0.1, 5.0), 0.5); };
  Eigen::Vector2d c;
  Eigen::Vector4d box;
  projectBox(cam, object.pose(0), object.dims_rel, truth, &c, &box);
  return object;
}

// The detection labelled as the same box turned half a turn about up.
Detection halfTurned(const Detection& d) {
  Detection t = d;
  for (int i = 0; i < kNumCorners; ++i) {
    t.corner_px[i] = d.corner_px[halfTurnAboutUpCorner(i)];
    t.tracking_hp_px[i] = d.tracking_hp_px[halfTurnAboutUpCorner(i)];
  }
  return t;
}

// The detection labelled as the same box with its labels turned a quarter about
// up (x and z dimensions swapped), as a network trained on canonical labels
// names it once the view has passed 45 degrees.
Detection quarterTurned(const Detection& d) {
  Detection t = d;
  for (int i = 0; i < kNumCorners; ++i) {
    t.corner_px[i] = d.corner_px[quarterTurnAboutUpCorner(i)];
    t.corner_sigma_px[i] = d.corner_sigma_px[quarterTurnAboutUpCorner(i)];
    t.tracking_hp_px[i] = d.tracking_hp_px[quarterTurnAboutUpCorner(i)];
  }
  std::swap(t.dimensions_rel.x(), t.dimensions_rel.z());
  return t;
}

}  // namespace

// The corner maps against the cuboid's geometry: a quarter turn's corner sits
// where the rotated box has it, with x and z dimensions swapped.
TEST(CuboidTest, QuarterTurnRelabelsTheSameCorners) {
  const CameraIntrinsics cam = testCamera();
  const Eigen::Isometry3d T = uprightPose(Eigen::Vector3d(0.1, 0.0, 4.0), 0.3);
  const Eigen::Vector3d dims(1.6, 1.0, 0.7);
  Keypoints2d old_kp, new_kp;
  projectCuboid(cam, T, dims, &old_kp);
  // R_new = R_old G, G = the quarter turn (x, y, z)_new -> (z, y, -x)_old: new axes x = -old z, z = old x.
  Eigen::Isometry3d T_new = T;
  T_new.rotate(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()));
  projectCuboid(cam, T_new, Eigen::Vector3d(dims.z(), dims.y(), dims.x()), &new_kp);
  for (int i = 0; i < kNumCorners; ++i)
    EXPECT_LT((new_kp[i + 1] - old_kp[quarterTurnAboutUpCorner(i) + 1]).norm(), 1e-9) << "corner " << i + 1;
  for (int i = 0; i < kNumCorners; ++i) EXPECT_EQ(turnAboutUpCorner(i, 2), halfTurnAboutUpCorner(i));
  // relabelledKeypoint (any of the 24 turns) agrees with the corner maps above.
  const Eigen::Matrix3d G = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d G_rounded = G.array().round().matrix();
  for (int i = 0; i < kNumCorners; ++i) {
    EXPECT_EQ(relabelledKeypoint(G_rounded, i + 1), quarterTurnAboutUpCorner(i) + 1) << "corner " << i + 1;
    EXPECT_EQ(relabelledKeypoint(G_rounded * G_rounded, i + 1), halfTurnAboutUpCorner(i) + 1);
    EXPECT_EQ(relabelledKeypoint(Eigen::Matrix3d::Identity(), i + 1), i + 1);
  }
  EXPECT_EQ(relabelledKeypoint(G_rounded, 0), 0);  // the centre stays
}

// Every 3rd detection is labelled a quarter turn on (the same box in space).
// With relabelling the track keeps its labels, corners and dimensions; without,
// corners are averaged with their neighbours and width with depth.
TEST(TrackerTest, QuarterTurnLabelledDetectionsAreRelabelledBeforeTheUpdate) {
  const CameraIntrinsics cam = testCamera();
  CornerArray truth;
  SimObject object = stillObject(cam, &truth);
  object.dims_rel = Eigen::Vector3d(1.6, 1.0, 0.7);
  Eigen::Vector2d c;
  Eigen::Vector4d box;
  projectBox(cam, object.pose(0), object.dims_rel, &truth, &c, &box);
  double rms_by_mode[2], width_by_mode[2];
  for (bool relabel : {false, true}) {
    CoreParams params;
    params.relabel_quarter_turn = relabel;
    Tracker tracker(params);
    std::mt19937 rng(4);
    double sq = 0.0;
    int n = 0;
    for (int f = 1; f <= 60; ++f) {
      Detection d = simulateDetection(cam, object, f, Noise(), true, rng);
      if (f % 3 == 0) d = quarterTurned(d);
      const std::vector<Track>& tracks = tracker.step({d}, cam, kLetterbox);
      ASSERT_EQ(tracks.size(), 1u);
      if (f > 10)
        for (int i = 0; i < kNumCorners; ++i, ++n) sq += (tracks[0].corner_px[i] - truth[i]).squaredNorm();
      width_by_mode[relabel] = tracks[0].dimensions_rel.x();
    }
    rms_by_mode[relabel] = std::sqrt(sq / n);
  }
  EXPECT_LT(rms_by_mode[1], 1.5 * Noise().corner_px);
  EXPECT_GT(rms_by_mode[0], 5.0 * rms_by_mode[1]);
  EXPECT_NEAR(width_by_mode[1], 1.6, 0.05);
  EXPECT_GT(std::abs(width_by_mode[0] - 1.6), 0.1);
}

// Every 4th detection names front and back the other way round (the same box
// in space). With relabelling the track keeps its labels and its corners stay
// on the box; without it each corner is pulled towards its opposite one.
TEST(TrackerTest, HalfTurnLabelledDetectionsAreRelabelledBeforeTheUpdate) {
  EXPECT_EQ(halfTurnAboutUpCorner(0), 5);  // corner 1 (---) <-> corner 6 (+-+)
  EXPECT_EQ(halfTurnAboutUpCorner(2), 7);  // corner 3 (-+-) <-> corner 8 (+++)
  const CameraIntrinsics cam = testCamera();
  CornerArray truth;
  const SimObject object = stillObject(cam, &truth);
  double rms_by_mode[2];
  for (bool relabel : {false, true}) {
    CoreParams params;
    params.relabel_half_turn = relabel;
    Tracker tracker(params);
    std::mt19937 rng(3);
    double sq = 0.0;
    int n = 0;
    for (int f = 1; f <= 60; ++f) {
      Detection d = simulateDetection(cam, object, f, Noise(), true, rng);
      if (f % 4 == 0) d = halfTurned(d);
      const std::vector<Track>& tracks = tracker.step({d}, cam, kLetterbox);
      ASSERT_EQ(tracks.size(), 1u);
      if (f > 10)
        for (int i = 0; i < kNumCorners; ++i, ++n) sq += (tracks[0].corner_px[i] - truth[i]).squaredNorm();
    }
    rms_by_mode[relabel] = std::sqrt(sq / n);
  }
  EXPECT_LT(rms_by_mode[1], 1.5 * Noise().corner_px);
  EXPECT_GT(rms_by_mode[0], 5.0 * rms_by_mode[1]);
}

// A track born from a detection with front and back swapped keeps that
// labelling while single detections disagree, but turns once
// half_turn_track_after detections in a row do; without the rule it stays
// turned for good.
TEST(TrackerTest, TrackBornHalfTurnedIsTurnedBackWhenDetectionsAgreeAgainstIt) {
  const CameraIntrinsics cam = testCamera();
  CornerArray truth;
  const SimObject object = stillObject(cam, &truth);
  auto labelledAsTruth = [&](const Track& track) {
    double straight = 0.0, swapped = 0.0;
    for (int i = 0; i < kNumCorners; ++i) {
      straight += (track.corner_px[i] - truth[i]).squaredNorm();
      swapped += (track.corner_px[i] - truth[halfTurnAboutUpCorner(i)]).squaredNorm();
    }
    return straight < swapped;
  };
  for (int after : {0, 3}) {
    CoreParams params;
    params.half_turn_track_after = after;
    Tracker tracker(params);
    std::mt19937 rng(5);
    int id = -1;
    for (int f = 1; f <= 12; ++f) {
      Detection d = simulateDetection(cam, object, f, Noise(), true, rng);
      // Frames 1 (the birth), 3 and 9 come turned; the others not.
      if (f == 1 || f == 3 || f == 9) d = halfTurned(d);
      const std::vector<Track>& tracks = tracker.step({d}, cam, kLetterbox);
      ASSERT_EQ(tracks.size(), 1u);
      if (f == 1) id = tracks[0].id;
      EXPECT_EQ(tracks[0].id, id);
      // Frames 4, 5 and 6 disagree with the track in a row (frame 2 alone
      // does not count): with after = 3 the track turns at frame 6 and keeps
      // to the truth from then on, frame 9 being relabelled.
      const bool expect_truth = after == 3 && f >= 6;
      EXPECT_EQ(labelledAsTruth(tracks[0]), expect_truth) << "after " << after << " frame " << f;
    }
  }
}

// A network on canonical labels that moves its corner labels a quarter turn
// about up a little at a time (over 20 frames, so that no single detection is
// relabelled) ends with corners labelled a quarter turn from the track's fused
// width and depth. When its detections' width and depth have turned with
// them, the track swaps its fused width and depth and fits its corners again,
// instead of keeping the old history against them; when only the corners
// moved, it keeps its history.
TEST(TrackerTest, CornerLabelsThatSlideAQuarterTurnSwapTheFusedWidthAndDepth) {
  const CameraIntrinsics cam = testCamera();
  CornerArray truth;
  SimObject object = stillObject(cam, &truth);
  object.dims_rel = Eigen::Vector3d(1.6, 1.0, 0.7);
  // The track's width and its PnP fit at frame 80.
  auto run = [&](bool quarter_turns, bool dimensions_turn, double* rms_px) {
    CoreParams params;
    params.relabel_quarter_turn = quarter_turns;
    Tracker tracker(params);
    std::mt19937 rng(5);
    double width = 0.0;
    for (int f = 1; f <= 80; ++f) {
      Detection d = simulateDetection(cam, object, f, Noise(), true, rng);
      const Detection turned = quarterTurned(d);
      const double t = std::clamp((f - 40) / 20.0, 0.0, 1.0);  // 0 up to frame 40, 1 from frame 60
      for (int i = 0; i < kNumCorners; ++i) d.corner_px[i] = (1.0 - t) * d.corner_px[i] + t * turned.corner_px[i];
      if (dimensions_turn) d.dimensions_rel = (1.0 - t) * d.dimensions_rel + t * turned.dimensions_rel;
      const std::vector<Track>& tracks = tracker.step({d}, cam, kLetterbox);
      EXPECT_EQ(tracks.size(), 1u);
      if (tracks.empty()) return 0.0;
      width = tracks[0].dimensions_rel.x();
      *rms_px = tracks[0].pose.reprojection_error_px;
    }
    return width;
  };
  double rms_off = 0.0, rms_on = 0.0, rms_corners_only = 0.0;
  const double width_off = run(false, true, &rms_off);
  const double width_on = run(true, true, &rms_on);
  const double width_corners_only = run(true, false, &rms_corners_only);
  std::printf("width %.3f / %.3f / %.3f, rms %.2f / %.2f / %.2f px (quarter turns off / on / on, corners only)\n",
              width_off, width_on, width_corners_only, rms_off, rms_on, rms_corners_only);
  // The same box labelled a quarter turn on: width 0.7 (the old depth; the
  // history keeps the slide's in-between shapes, 0.8 here).
  EXPECT_NEAR(width_on, 0.7, 0.15);
  EXPECT_LT(rms_on, 2.5 * Noise().corner_px);
  // Without the swap (quarter turns off), 20 frames on, still the old width and a poor fit.
  EXPECT_GT(width_off, 1.2);
  EXPECT_GT(rms_off, 3.0 * rms_on);
  // Detections that keep their width and depth: no swap.
  EXPECT_GT(width_corners_only, 1.4);
}
