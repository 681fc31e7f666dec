// The Objectron metrics (SPEC section 7): 2D error, viewpoint, AP, symmetric
// search, matching, consistency, and the frame-by-frame evaluator.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>

#include "centerpose_track/eval/metrics.h"

using namespace centerpose_track;

namespace {

Eigen::Isometry3d pose(const Eigen::Vector3d& t, double angle_rad = 0.0,
                       const Eigen::Vector3d& axis = Eigen::Vector3d::UnitY()) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

CameraIntrinsics testCamera() { return CameraIntrinsics::pinhole(640, 480, 500, 320, 240); }

// A perfect prediction of a ground truth: relative units, same keypoints.
EvalPrediction perfectPrediction(const EvalGroundTruth& gt, int track_id, double score) {
  EvalPrediction p;
  p.track_id = track_id;
  p.score = score;
  const double h = gt.dimensions_m.y();
  p.T_camera_object = gt.T_camera_object;
  p.T_camera_object.translation() /= h;
  p.dimensions_rel = gt.dimensions_m / h;
  p.keypoints_px = gt.keypoints_px;
  return p;
}

// A static object seen from a camera circling it; frame k.
struct Scene {
  CameraIntrinsics camera = testCamera();
  Eigen::Vector3d dimensions_m{0.3, 0.5, 0.2};
  Eigen::Isometry3d T_world_object = pose({0.2, 0.0, 0.1}, 0.3);

  Eigen::Isometry3d worldCamera(int k) const {
    // Camera on a circle of radius 2 m at height 0.6 m, looking at the origin.
    const double a = 0.05 * k;
    const Eigen::Vector3d eye(2.0 * std::sin(a), 0.6, 2.0 * std::cos(a));
    const Eigen::Vector3d forward = (-eye).normalized();
    const Eigen::Vector3d down = Eigen::Vector3d(0, -1, 0);
    const Eigen::Vector3d right = down.cross(forward).normalized();
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear().col(0) = right;
    T.linear().col(1) = forward.cross(right);
    T.linear().col(2) = forward;
    T.translation() = eye;
    return T;
  }
  EvalGroundTruth truth(int k) const {
    EvalGroundTruth gt;
    gt.id = 4;
    gt.T_camera_object = worldCamera(k).inverse() * T_world_object;
    gt.dimensions_m = dimensions_m;
    projectCuboid(camera, gt.T_camera_object, dimensions_m, &gt.keypoints_px);
    return gt;
  }
};

}  // namespace

TEST(CornerErrorTest, NormalisesByImageSizeAndIgnoresCentre) {
  Keypoints2d truth, pred;
  for (int k = 0; k < kNumKeypoints; ++k) truth[k] = Eigen::Vector2d(100 + 10 * k, 200 - 5 * k);
  pred = truth;
  pred[0] += Eigen::Vector2d(300, 300);  // the centre is not a corner
  for (int k = 1; k <= 4; ++k) pred[k] += Eigen::Vector2d(6.4, 0.0);  // 0.01 of the width
  for (int k = 5; k <= 8; ++k) pred[k] += Eigen::Vector2d(0.0, -9.6);  // 0.02 of the height
  EXPECT_NEAR(meanCornerErrorNormalised(pred, truth, 640, 480), 0.015, 1e-12);
  pred[1] = truth[1] + Eigen::Vector2d(19.2, 14.4);  // (0.03, 0.03) -> 0.03 sqrt(2)
  EXPECT_NEAR(meanCornerErrorNormalised(pred, truth, 640, 480), (0.03 * std::sqrt(2.0) + 0.01 * 3 + 0.02 * 4) / 8, 1e-12);
}

TEST(ViewpointTest, AzimuthAndElevationOfKnownCameraPositions) {
  // T_camera_object = inverse of the camera placed at p in the object frame.
  auto from_camera_at = [](const Eigen::Vector3d& p, double roll) {
    return pose(p, roll, Eigen::Vector3d(0.2, 1.0, -0.4)).inverse();
  };
  Viewpoint v = viewpointOf(from_camera_at({1, 1, 1}, 0.7));
  EXPECT_NEAR(v.azimuth_deg, 45.0, 1e-9);
  EXPECT_NEAR(v.elevation_deg, std::atan2(1.0, std::sqrt(2.0)) * 180 / M_PI, 1e-9);
  v = viewpointOf(from_camera_at({-2, 0, 0}, 1.2));
  EXPECT_NEAR(v.azimuth_deg, 180.0, 1e-9);
  EXPECT_NEAR(v.elevation_deg, 0.0, 1e-9);
  v = viewpointOf(from_camera_at({0, -3, 3}, -0.4));
  EXPECT_NEAR(v.azimuth_deg, 90.0, 1e-9);
  EXPECT_NEAR(v.elevation_deg, -45.0, 1e-9);
  // A camera straight in front on the optical axis: object at z = 5, identity.
  v = viewpointOf(pose({0, 0, 5}));
  EXPECT_NEAR(v.azimuth_deg, -90.0, 1e-9);
}

TEST(ViewpointTest, AngleErrorsWrapTo180) {
  EXPECT_NEAR(wrappedAngleErrorDeg(170, -170), 20.0, 1e-12);
  EXPECT_NEAR(wrappedAngleErrorDeg(10, 350), 20.0, 1e-12);
  EXPECT_NEAR(wrappedAngleErrorDeg(0, 180), 180.0, 1e-12);
  EXPECT_NEAR(wrappedAngleErrorDeg(45, 30), 15.0, 1e-12);
  EXPECT_NEAR(wrappedAngleErrorDeg(725, 0), 5.0, 1e-12);
}

TEST(AveragePrecisionTest, HandBuiltListMatchesHandComputedValue) {
  // Sorted: TP FP TP FP TP with 3 ground truths. Precision 1, 1/2, 2/3, 1/2, 3/5
  // at recall 1/3, 1/3, 2/3, 2/3, 1; monotone: 1, 2/3, 2/3, 0.6, 0.6.
  // AP = 1/3 * 1 + 1/3 * 2/3 + 1/3 * 0.6.
  AveragePrecision ap;
  ap.addGroundTruths(3);
  ap.addPrediction(0.6, false);  // added out of order on purpose
  ap.addPrediction(0.9, true);
  ap.addPrediction(0.5, true);
  ap.addPrediction(0.8, false);
  ap.addPrediction(0.7, true);
  EXPECT_NEAR(ap.compute(), (1.0 + 2.0 / 3.0 + 0.6) / 3.0, 1e-12);
}

TEST(AveragePrecisionTest, PerfectMissedAndEmptyCases) {
  AveragePrecision perfect;
  perfect.addGroundTruths(4);
  for (int i = 0; i < 4; ++i) perfect.addPrediction(0.5 + 0.1 * i, true);
  perfect.addPrediction(0.1, false);  // a low FP after full recall costs nothing
  EXPECT_NEAR(perfect.compute(), 1.0, 1e-12);

  AveragePrecision half;
  half.addGroundTruths(4);
  half.addPrediction(0.9, true);
  half.addPrediction(0.8, true);
  EXPECT_NEAR(half.compute(), 0.5, 1e-12);

  AveragePrecision none;
  EXPECT_DOUBLE_EQ(none.compute(), 0.0);
}

TEST(MetricScaleTest, RescalesTranslationAndDimensionsWithHeight) {
  const OrientedBox box = metricBox(pose({0.1, 0.2, 3.0}, 0.4), {0.5, 1.0, 0.7}, 0.4);
  EXPECT_TRUE(box.pose.translation().isApprox(Eigen::Vector3d(0.04, 0.08, 1.2)));
  EXPECT_TRUE(box.dimensions.isApprox(Eigen::Vector3d(0.2, 0.4, 0.28)));
  EXPECT_TRUE(box.pose.linear().isApprox(pose({0, 0, 0}, 0.4).linear()));
}

TEST(SymmetricSearchTest, FindsTheRotationAboutTheUpAxis) {
  const OrientedBox truth(pose({0.1, 0.0, 2.0}, 0.2), {0.2, 0.5, 0.4});
  // The prediction is the truth turned by -36 deg (10 of 100 steps) about its y.
  OrientedBox predicted = truth;
  predicted.pose = truth.pose * Eigen::AngleAxisd(-36.0 * M_PI / 180.0, Eigen::Vector3d::UnitY());
  EXPECT_LT(iou3d(predicted, truth), 0.9);
  const SymmetricIou best = bestIouAboutUpAxis(predicted, truth, 100);
  EXPECT_NEAR(best.iou, 1.0, 1e-9);
  // The box looks the same after a half turn, so 36 or 216 deg.
  const double angle_deg = best.angle_rad * 180.0 / M_PI;
  EXPECT_TRUE(std::abs(angle_deg - 36.0) < 1e-9 || std::abs(angle_deg - 216.0) < 1e-9) << angle_deg;
  EXPECT_NEAR(iou3d(OrientedBox(best.best_pose, predicted.dimensions), truth), 1.0, 1e-9);
}

TEST(MatchingTest, GreedyByConfidenceTakesHighestIou) {
  const std::vector<double> scores{0.5, 0.9};
  const std::vector<std::vector<double>> iou{{0.1, 0.8}, {0.6, 0.7}};
  // Prediction 1 goes first and takes truth 1; prediction 0 gets truth 0.
  EXPECT_EQ(matchGreedy(scores, iou), (std::vector<int>{0, 1}));
  EXPECT_EQ(matchGreedy(scores, iou, 0.2), (std::vector<int>{-1, 1}));
  EXPECT_EQ(matchGreedy({0.3}, {{0.0, 0.0}}), (std::vector<int>{-1}));
}

TEST(ConsistencyTest, StaticPredictionsScoreOne) {
  std::vector<TimedBox> boxes;
  for (int k = 0; k < 12; ++k) boxes.push_back({k, OrientedBox(pose({1, 2, 3}, 0.5), {0.3, 0.5, 0.2})});
  EXPECT_NEAR(consistencyOfTrack(boxes), 1.0, 1e-9);
  EXPECT_TRUE(std::isnan(consistencyOfTrack({boxes[0]})));
  // Frames 10 apart form no pair.
  EXPECT_TRUE(std::isnan(consistencyOfTrack({boxes[0], {10, boxes[1].box}})));
}

TEST(ConsistencyTest, DecreasesMonotonicallyWithPoseJitter) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Eigen::Matrix<double, 6, 1>> noise(20);
  for (auto& v : noise) for (int i = 0; i < 6; ++i) v[i] = n(rng);
  double previous = 2.0;
  for (double sigma : {0.0, 0.005, 0.01, 0.02, 0.04, 0.08}) {
    std::vector<TimedBox> boxes;
    for (int k = 0; k < 20; ++k) {
      const Eigen::Vector3d t = Eigen::Vector3d(1, 2, 3) + sigma * noise[k].head<3>();
      const Eigen::Vector3d w = 2.0 * sigma * noise[k].tail<3>();  // rad
      Eigen::Isometry3d T = pose(t, 0.5);
      if (w.norm() > 0) T.linear() = T.linear() * Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
      boxes.push_back({k, OrientedBox(T, {0.3, 0.5, 0.2})});
    }
    const double c = consistencyOfTrack(boxes);
    EXPECT_LT(c, previous) << "sigma " << sigma;
    previous = c;
  }
  EXPECT_LT(previous, 0.8);
}

TEST(ObjectronEvaluatorTest, PerfectPredictionsScoreFullMarks) {
  const Scene scene;
  ObjectronEvaluator evaluator;
  for (int k = 0; k < 8; ++k) {
    const EvalGroundTruth gt = scene.truth(k);
    evaluator.addFrame({perfectPrediction(gt, 7, 0.8)}, {gt}, scene.camera, scene.worldCamera(k));
  }
  const Report r = evaluator.report();
  EXPECT_EQ(r.num_frames, 8);
  EXPECT_EQ(r.num_matched, 8);
  EXPECT_NEAR(r.ap_iou, 1.0, 1e-9);
  EXPECT_NEAR(r.ap_azimuth, 1.0, 1e-9);
  EXPECT_NEAR(r.ap_elevation, 1.0, 1e-9);
  EXPECT_NEAR(r.mean_iou, 1.0, 1e-9);
  EXPECT_NEAR(r.mean_corner_error_norm, 0.0, 1e-12);
  EXPECT_NEAR(r.mean_azimuth_error_deg, 0.0, 1e-6);
  EXPECT_NEAR(r.consistency, 1.0, 1e-9);
  EXPECT_EQ(r.num_consistency_tracks, 1);
  EXPECT_NEAR(r.mean_translation_jitter_m, 0.0, 1e-9);
  EXPECT_NEAR(r.mean_rotation_jitter_deg, 0.0, 1e-6);
  ASSERT_EQ(r.ap_vs_iou.ap.size(), 21u);
  EXPECT_NEAR(r.ap_vs_iou.thresholds[19], 0.95, 1e-12);
  EXPECT_NEAR(r.ap_vs_iou.ap[19], 1.0, 1e-9);
  for (size_t i = 1; i < r.ap_vs_iou.ap.size(); ++i) EXPECT_LE(r.ap_vs_iou.ap[i], r.ap_vs_iou.ap[i - 1] + 1e-12);
}

TEST(ObjectronEvaluatorTest, ConfidentFalsePositiveLowersApAsComputedByHand) {
  const Scene scene;
  ObjectronEvaluator evaluator;
  const int n = 4;
  for (int k = 0; k < n; ++k) {
    const EvalGroundTruth gt = scene.truth(k);
    std::vector<EvalPrediction> predictions{perfectPrediction(gt, 1, 0.5)};
    if (k == 2) {
      EvalPrediction fp = perfectPrediction(gt, 2, 0.9);
      fp.T_camera_object.translation() += Eigen::Vector3d(5.0, 0, 0);  // nowhere near
      predictions.push_back(fp);
    }
    evaluator.addFrame(predictions, {gt}, scene.camera, scene.worldCamera(k));
  }
  // Sorted: FP, then n TPs: precision k/(k+1) at recall k/n, monotone n/(n+1).
  const Report r = evaluator.report();
  EXPECT_EQ(r.num_predictions, n + 1);
  EXPECT_EQ(r.num_matched, n);
  EXPECT_NEAR(r.ap_iou, double(n) / (n + 1), 1e-9);
}

TEST(ObjectronEvaluatorTest, ViewpointErrorGatesAzimuthAp) {
  const Scene scene;
  ObjectronEvaluator evaluator;
  for (int k = 0; k < 5; ++k) {
    const EvalGroundTruth gt = scene.truth(k);
    EvalPrediction p = perfectPrediction(gt, 1, 0.7);
    // Turned 20 deg about its up axis: the azimuth seen from the camera moves 20 deg.
    p.T_camera_object = p.T_camera_object * Eigen::AngleAxisd(20.0 * M_PI / 180.0, Eigen::Vector3d::UnitY());
    evaluator.addFrame({p}, {gt}, scene.camera, scene.worldCamera(k));
  }
  const Report r = evaluator.report();
  EXPECT_NEAR(r.mean_azimuth_error_deg, 20.0, 1e-6);
  EXPECT_NEAR(r.mean_elevation_error_deg, 0.0, 1e-6);
  EXPECT_NEAR(r.ap_azimuth, 0.0, 1e-12);   // 20 > 15
  EXPECT_NEAR(r.ap_elevation, 1.0, 1e-9);
  EXPECT_NEAR(r.ap_vs_azimuth.ap.back(), 1.0, 1e-9);  // 20 <= 30
  // With the symmetric search the turn is undone.
  EvaluatorParams params;
  params.symmetric = true;
  ObjectronEvaluator symmetric(params);
  const EvalGroundTruth gt = scene.truth(0);
  EvalPrediction p = perfectPrediction(gt, 1, 0.7);
  p.T_camera_object = p.T_camera_object * Eigen::AngleAxisd(-36.0 * M_PI / 180.0, Eigen::Vector3d::UnitY());
  symmetric.addFrame({p}, {gt}, scene.camera, scene.worldCamera(0));
  EXPECT_NEAR(symmetric.report().mean_iou, 1.0, 1e-9);
  EXPECT_NEAR(symmetric.report().mean_azimuth_error_deg, 0.0, 1e-6);
}

TEST(ObjectronEvaluatorTest, RecordsWorldFrameJitterBetweenFrames) {
  const Scene scene;
  ObjectronEvaluator evaluator;
  for (int k = 0; k < 4; ++k) {
    const EvalGroundTruth gt = scene.truth(k);
    EvalPrediction p = perfectPrediction(gt, 3, 0.7);
    // Odd frames: the prediction sits 1 cm off along the camera x (metric).
    if (k % 2) p.T_camera_object.translation().x() += 0.01 / gt.dimensions_m.y();
    evaluator.addFrame({p}, {gt}, scene.camera, scene.worldCamera(k));
  }
  const auto& records = evaluator.records();
  ASSERT_EQ(records.size(), 4u);
  EXPECT_TRUE(std::isnan(records[0].translation_jitter_m));
  for (int k = 1; k < 4; ++k) EXPECT_NEAR(records[k].translation_jitter_m, 0.01, 1e-9) << k;
  EXPECT_EQ(records[1].gt_id, 4);
  EXPECT_EQ(records[1].track_id, 3);
}

TEST(ObjectronEvaluatorTest, SequencesKeepTracksApart) {
  const Scene scene;
  ObjectronEvaluator evaluator;
  // Same track id in two sequences, the object moved between them: no pair
  // crosses the sequence boundary, so both stay perfectly consistent.
  for (int s = 0; s < 2; ++s) {
    evaluator.beginSequence();
    Scene moved = scene;
    moved.T_world_object.translation().x() += 0.5 * s;
    for (int k = 0; k < 3; ++k) {
      const EvalGroundTruth gt = moved.truth(k);
      evaluator.addFrame({perfectPrediction(gt, 0, 0.9)}, {gt}, moved.camera, moved.worldCamera(k));
    }
  }
  const Report r = evaluator.report();
  EXPECT_EQ(r.num_consistency_tracks, 2);
  EXPECT_NEAR(r.consistency, 1.0, 1e-9);
  EXPECT_EQ(evaluator.records().back().sequence, 1);
  EXPECT_EQ(evaluator.records().back().frame, 2);
}

TEST(ObjectronEvaluatorTest, CsvRowsMatchTheHeader) {
  FrameRecord record;
  record.frame = 12;
  record.track_id = 3;
  record.gt_id = -1;
  record.score = 0.25;
  record.corner_error_norm = std::numeric_limits<double>::quiet_NaN();
  record.quality.detection_score = 0.5;
  record.quality.dimension_sigma_rel = 0.125;
  record.quality.corner_sigma_rel = 0.0625;
  record.quality.hits = 4;
  record.quality.reprojection_error_rel = 0.03125;
  const std::string header = ObjectronEvaluator::csvHeader();
  const std::string row = ObjectronEvaluator::csvRow(record, "seq_a", "tracked");
  auto count = [](const std::string& s) { return std::count(s.begin(), s.end(), ','); };
  EXPECT_EQ(count(header), count(row));
  EXPECT_EQ(row.rfind("seq_a,tracked,12,3,-1,0.25,", 0), 0u) << row;
  EXPECT_NE(row.find(",nan,"), std::string::npos) << row;
  const std::string tail = ",0.5,0.125,0.0625,4,0.03125";  // the quality columns, last
  EXPECT_EQ(row.substr(row.size() - tail.size()), tail) << row;
  EXPECT_EQ(header.substr(header.rfind(",detection_score")),
            ",detection_score,dimension_sigma_rel,corner_sigma_rel,hits,reprojection_error_rel");
}

TEST(CuboidRotationErrorTest, HalfTurnsAreTheSameBoxAndSmallTurnsCount) {
  const Eigen::Matrix3d R = pose({0, 0, 0}, 0.4, {0.2, 1.0, 0.3}).linear();
  for (int axis = 0; axis < 3; ++axis) {
    const Eigen::Matrix3d half = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
    EXPECT_NEAR(cuboidRotationErrorDeg(R * half, R), 0.0, 1e-6) << "axis " << axis;
  }
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_NEAR(cuboidRotationErrorDeg(R * tilt, R), 0.2 * 180.0 / M_PI, 1e-6);
  // A quarter turn about up is a different box (x and z swap): 90 deg.
  const Eigen::Matrix3d quarter = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_NEAR(cuboidRotationErrorDeg(R * quarter, R), 90.0, 1e-6);
}

TEST(ObjectronEvaluatorTest, RecordsWhatLimitsTheIouOfAMatch) {
  const Scene scene;
  const EvalGroundTruth gt = scene.truth(0);
  EvalPrediction p = perfectPrediction(gt, 1, 0.9);
  // 10 % too wide, centre 5 % of the range further away, turned 4 deg about up.
  p.dimensions_rel.x() *= 1.1;
  p.T_camera_object.translation() *= 1.05;
  p.T_camera_object.linear() = p.T_camera_object.linear() * pose({0, 0, 0}, 4.0 * M_PI / 180.0).linear();
  ObjectronEvaluator evaluator;
  evaluator.addFrame({p}, {gt}, scene.camera, scene.worldCamera(0));
  ASSERT_EQ(evaluator.records().size(), 1u);
  const FrameRecord& r = evaluator.records()[0];
  ASSERT_EQ(r.gt_id, gt.id);
  EXPECT_NEAR(r.dimension_error_rel, 0.1, 1e-9);
  EXPECT_NEAR(r.translation_error_rel, 0.05, 1e-9);
  EXPECT_NEAR(r.rotation_error_deg, 4.0, 1e-6);
}

// The test scene's object (centre y = 0, height 0.5) stands on the plane y = -0.25 of its world (y up).
const Eigen::Vector4d kSceneFloorWorld(0, 1, 0, 0.25);

Eigen::Vector4d planeInCamera(const Eigen::Vector4d& plane_world, const Eigen::Isometry3d& T_world_camera) {
  Eigen::Vector4d plane;
  plane << T_world_camera.linear().transpose() * plane_world.head<3>(),
      plane_world.head<3>().dot(T_world_camera.translation()) + plane_world.w();
  return plane;
}

TEST(MetricScaleTest, GroundPlaneScalePutsTheBottomFaceOnTheFloor) {
  const Scene scene;
  const EvalGroundTruth gt = scene.truth(2);
  // Any relative scale: the plane recovers the metric one.
  EvalPrediction p = perfectPrediction(gt, 1, 0.9);
  p.T_camera_object.translation() /= 3.7;
  p.dimensions_rel /= 3.7;
  const Eigen::Vector4d floor_camera = planeInCamera(kSceneFloorWorld, scene.worldCamera(2));
  EXPECT_NEAR(groundPlaneScale(p.T_camera_object, p.dimensions_rel, floor_camera), 0.5 * 3.7, 1e-9);
  // A camera under the plane cannot see a box standing on it.
  const Eigen::Vector4d ceiling_camera = planeInCamera({0, 1, 0, -1.0}, scene.worldCamera(2));
  EXPECT_TRUE(std::isnan(groundPlaneScale(p.T_camera_object, p.dimensions_rel, ceiling_camera)));
}

TEST(ObjectronEvaluatorTest, GroundPlaneScaleKeepsTheFootprintOfATooTallBox) {
  const Scene scene;
  const EvalGroundTruth gt = scene.truth(0);
  // Predicted 20 % too tall, on the true footprint, in relative units.
  const double h = scene.dimensions_m.y();
  Eigen::Isometry3d T_world_pred = scene.T_world_object;
  T_world_pred.translation().y() += 0.1 * h;
  EvalPrediction p = perfectPrediction(gt, 1, 0.9);
  p.T_camera_object = scene.worldCamera(0).inverse() * T_world_pred;
  p.T_camera_object.translation() /= 1.2 * h;
  p.dimensions_rel = Eigen::Vector3d(scene.dimensions_m.x(), 1.2 * h, scene.dimensions_m.z()) / (1.2 * h);

  EvaluatorParams plane_params;
  plane_params.metric_scale = MetricScale::kGroundPlane;
  plane_params.ground_plane_world = kSceneFloorWorld;
  ObjectronEvaluator by_plane(plane_params), by_height;
  by_plane.addFrame({p}, {gt}, scene.camera, scene.worldCamera(0));
  by_height.addFrame({p}, {gt}, scene.camera, scene.worldCamera(0));
  // The plane keeps the footprint: the prediction holds the truth, IoU = 1 / 1.2.
  EXPECT_NEAR(by_plane.records()[0].iou, 1.0 / 1.2, 1e-6);
  EXPECT_NEAR(by_plane.records()[0].translation_error_rel,
              0.1 * h / gt.T_camera_object.translation().norm(), 1e-9);
  // The truth's height shrinks the box towards the camera instead.
  EXPECT_LT(by_height.records()[0].iou, 0.75);
}

TEST(CubeSymmetryTest, TwentyFourDistinctProperRotations) {
  const auto& rotations = cubeRotations();
  ASSERT_EQ(rotations.size(), 24u);
  EXPECT_TRUE(rotations.front().isIdentity());
  for (size_t i = 0; i < rotations.size(); ++i) {
    EXPECT_NEAR(rotations[i].determinant(), 1.0, 1e-12);
    EXPECT_TRUE((rotations[i] * rotations[i].transpose()).isIdentity(1e-12));
    for (size_t j = 0; j < i; ++j) EXPECT_FALSE(rotations[i].isApprox(rotations[j])) << i << " " << j;
  }
}

// A cube's truth and a prediction of the same cube labelled from a turned frame.
struct CubeCase {
  CameraIntrinsics camera = testCamera();
  EvalGroundTruth truth;
  EvalPrediction turned;
  CubeCase(int rotation_index, ObjectSymmetry symmetry, const Eigen::Vector3d& dims_m = Eigen::Vector3d::Constant(0.1)) {
    truth.id = 0;
    truth.dimensions_m = dims_m;
    truth.T_camera_object = pose({0.05, 0.02, 0.8}, 0.5, Eigen::Vector3d(0.3, 1, 0.2));
    truth.symmetry = symmetry;
    projectCuboid(camera, truth.T_camera_object, truth.dimensions_m, &truth.keypoints_px);
    EvalGroundTruth as_labelled = relabelCuboid(truth, cubeRotations()[rotation_index]);
    turned = perfectPrediction(as_labelled, 1, 0.9);
    Keypoints2d reprojected;  // the relabelled corners are the projection of the turned pose
    projectCuboid(camera, as_labelled.T_camera_object, as_labelled.dimensions_m, &reprojected);
    for (int k = 0; k < kNumKeypoints; ++k) EXPECT_LT((reprojected[k] - as_labelled.keypoints_px[k]).norm(), 1e-9);
  }
};

TEST(CubeSymmetryTest, AnyLabellingOfACubeScoresAsTheSameBox) {
  for (int r = 0; r < 24; ++r) {
    CubeCase c(r, ObjectSymmetry::kCube);
    ObjectronEvaluator evaluator;
    evaluator.addFrame({c.turned}, {c.truth}, c.camera, Eigen::Isometry3d::Identity());
    const FrameRecord& record = evaluator.records().at(0);
    EXPECT_NEAR(record.iou, 1.0, 1e-6) << r;
    EXPECT_NEAR(record.corner_error_norm, 0.0, 1e-9) << r;
    EXPECT_NEAR(record.azimuth_error_deg, 0.0, 1e-6) << r;
    EXPECT_NEAR(record.elevation_error_deg, 0.0, 1e-6) << r;
    EXPECT_NEAR(record.rotation_error_deg, 0.0, 1e-4) << r;
  }
}

// A box (three different sides) predicted in another of its 24 labellings, its
// dimensions permuted to match: with any_labelling it scores as the same box at
// either metric scale; without, the IoU at the truth's height and the other
// errors see a different box.
TEST(CubeSymmetryTest, AnyLabellingOfABoxScoresAsTheSameBox) {
  for (int r = 1; r < 24; ++r) {
    CubeCase c(r, ObjectSymmetry::kNone, Eigen::Vector3d(0.3, 0.2, 0.1));
    for (bool any : {false, true}) {
      EvaluatorParams params;
      params.any_labelling = any;
      ObjectronEvaluator evaluator(params);
      evaluator.addFrame({c.turned}, {c.truth}, c.camera, Eigen::Isometry3d::Identity());
      const FrameRecord& record = evaluator.records().at(0);
      const bool y_kept = std::abs(cubeRotations()[r](1, 1)) == 1.0;  // the turn leaves y (the height) as it is
      if (any) {
        EXPECT_NEAR(record.iou, 1.0, 1e-6) << r;
        EXPECT_NEAR(record.corner_error_norm, 0.0, 1e-9) << r;
        EXPECT_NEAR(record.rotation_error_deg, 0.0, 1e-4) << r;
        EXPECT_NEAR(record.dimension_error_rel, 0.0, 1e-9) << r;
      } else if (!y_kept) {
        EXPECT_LT(record.iou, 0.9) << r;  // scaled by the annotated height, not the prediction's own
        EXPECT_FALSE(record.dimension_error_rel < 0.2) << r;  // far off, or no match (NaN)
      } else {
        EXPECT_NEAR(record.iou, 1.0, 1e-6) << r;
      }
    }
  }
}

TEST(CubeSymmetryTest, WithoutTheFlagOnlyTheLabelFreeIouAgrees) {
  CubeCase c(5, ObjectSymmetry::kNone);  // a quarter turn: not a half-turn symmetry
  ObjectronEvaluator evaluator;
  evaluator.addFrame({c.turned}, {c.truth}, c.camera, Eigen::Isometry3d::Identity());
  const FrameRecord& record = evaluator.records().at(0);
  EXPECT_NEAR(record.iou, 1.0, 1e-6);
  EXPECT_GT(record.corner_error_norm, 0.01);
  EXPECT_GT(record.rotation_error_deg, 45.0);
}

TEST(CubeSymmetryTest, BestLabellingIsTheNearestAndKeepsAWrongBoxWrong) {
  CubeCase c(7, ObjectSymmetry::kCube);
  // A prediction turned 20 degrees off: the best labelling leaves the 20 degrees.
  EvalPrediction off = c.turned;
  off.T_camera_object.linear() = off.T_camera_object.linear() *
                                 Eigen::AngleAxisd(20.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  projectCuboid(c.camera, off.T_camera_object, off.dimensions_rel, &off.keypoints_px);
  ObjectronEvaluator evaluator;
  evaluator.addFrame({off}, {c.truth}, c.camera, Eigen::Isometry3d::Identity());
  const FrameRecord& record = evaluator.records().at(0);
  EXPECT_NEAR(record.rotation_error_deg, 20.0, 0.5);
  EXPECT_GT(record.corner_error_norm, 0.005);
  const EvalGroundTruth best = bestCuboidLabelling(c.turned.keypoints_px, c.truth, 640, 480);
  EXPECT_TRUE(best.T_camera_object.linear().isApprox(
      c.truth.T_camera_object.linear() * cubeRotations()[7], 1e-9));
}
