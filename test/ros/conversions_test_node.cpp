// gtests of the ROS layer's pure functions (run as a rostest node): Track ->
// TrackedCuboid, metric scale, frame change of a pose with covariance, input
// checks, intrinsics from image_geometry, markers, the demo evaluation.
#include <gtest/gtest.h>

#include <limits>

#include <ros/ros.h>
#include <tf2_eigen/tf2_eigen.h>

#include "centerpose_track/core/cuboid_pnp.h"
#include "centerpose_track/ros/conversions.h"
#include "centerpose_track/ros/demo_evaluation.h"
#include "centerpose_track/ros/visualization.h"

namespace centerpose_track {
namespace {

Track makeTrack() {
  Track t;
  t.id = 7;
  t.score = 0.8;
  t.confidence = 0.7;
  t.state = TrackState::kCoasting;
  t.age = 12;
  t.consecutive_misses = 2;
  t.center_px = {100, 80};
  t.box_px = {60, 40, 140, 120};
  for (int i = 0; i < kNumCorners; ++i) {
    t.corner_px[i] = {60.0 + 10 * i, 40.0 + 5 * i};
    t.corner_sigma_px[i] = {1.0 + i, 2.0 + i};
    t.corner_confidence[i] = 0.1 * i;
  }
  t.dimensions_rel = {0.5, 1.0, 2.0};
  t.dimensions_sigma = {0.01, 0.0, 0.02};
  t.pose.valid = true;
  t.pose.T_camera_object = Eigen::Translation3d(0.2, -0.1, 3.0) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY());
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Random();
  t.pose.covariance = A * A.transpose();
  t.pose.reprojection_error_px = 1.5;
  for (int k = 0; k < kNumKeypoints; ++k) t.reprojected_px[k] = {1.0 * k, 2.0 * k};
  t.output = true;
  return t;
}

sensor_msgs::CameraInfo makeInfo() {
  sensor_msgs::CameraInfo info;
  info.width = 320, info.height = 240;
  info.distortion_model = "plumb_bob";
  info.D = {0.1, -0.05, 0, 0, 0};
  info.K = {300, 0, 160, 0, 310, 120, 0, 0, 1};
  info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  info.P = {280, 0, 158, 0, 0, 290, 118, 0, 0, 0, 1, 0};
  return info;
}

TEST(ConversionsTest, UpToScaleTrackFillsEveryField) {
  const Track t = makeTrack();
  std_msgs::Header h;
  h.stamp = ros::Time(5, 6);
  h.frame_id = "cam";
  const TrackedCuboid m = toMsg(t, h, "box", 0.0);
  EXPECT_EQ(m.header.stamp, h.stamp);
  EXPECT_EQ(m.header.frame_id, "cam");
  EXPECT_EQ(m.track_id, 7);
  EXPECT_EQ(m.class_name, "box");
  EXPECT_FLOAT_EQ(m.score, 0.8f);
  EXPECT_FLOAT_EQ(m.confidence, 0.7f);
  EXPECT_EQ(m.state, TrackedCuboid::COASTING);
  EXPECT_EQ(m.age, 12u);
  EXPECT_EQ(m.consecutive_misses, 2u);
  EXPECT_FALSE(m.is_metric);
  EXPECT_EQ(m.scale_m, 0.0);
  EXPECT_DOUBLE_EQ(m.pose.pose.position.z, 3.0);
  EXPECT_TRUE(fromPoseMsg(m.pose.pose).isApprox(t.pose.T_camera_object, 1e-9));
  EXPECT_DOUBLE_EQ(m.pose.covariance[0 * 6 + 1], t.pose.covariance(0, 1));
  EXPECT_DOUBLE_EQ(m.pose.covariance[4 * 6 + 2], t.pose.covariance(4, 2));
  EXPECT_DOUBLE_EQ(m.dimensions.z, 2.0);
  EXPECT_DOUBLE_EQ(m.dimensions_std.z, 0.02);
  EXPECT_DOUBLE_EQ(m.metric_dimensions.y, 0.0);
  EXPECT_FLOAT_EQ(m.keypoints_px[0], 100.0f);
  EXPECT_FLOAT_EQ(m.keypoints_px[2 * 3], 80.0f);  // corner index 2 = keypoint 3
  EXPECT_FLOAT_EQ(m.keypoints_std_px[2 * 3 + 1], 4.0f);
  EXPECT_FLOAT_EQ(m.keypoint_confidence[0], 1.0f);
  EXPECT_FLOAT_EQ(m.keypoint_confidence[8], 0.7f);
  EXPECT_FLOAT_EQ(m.reprojected_keypoints_px[2 * 4 + 1], 8.0f);
  EXPECT_FLOAT_EQ(m.reprojection_error_px, 1.5f);
  EXPECT_FLOAT_EQ(m.box_px[2], 140.0f);
}

TEST(ConversionsTest, ObjectHeightMakesPoseAndCovarianceMetric) {
  const Track t = makeTrack();
  const double h = 0.25;
  const TrackedCuboid m = toMsg(t, std_msgs::Header(), "box", h);
  EXPECT_TRUE(m.is_metric);
  EXPECT_DOUBLE_EQ(m.scale_m, h);
  EXPECT_DOUBLE_EQ(m.pose.pose.position.z, 3.0 * h);
  EXPECT_DOUBLE_EQ(m.metric_dimensions.z, 2.0 * h);
  EXPECT_NEAR(m.pose.covariance[0], t.pose.covariance(0, 0) * h * h, 1e-12);    // translation block
  EXPECT_NEAR(m.pose.covariance[2 * 6 + 4], t.pose.covariance(2, 4) * h, 1e-12);  // cross block
  EXPECT_NEAR(m.pose.covariance[5 * 6 + 5], t.pose.covariance(5, 5), 1e-12);    // rotation block
}

TEST(ConversionsTest, SupportPlaneScaleSaysItsSourceAndCarriesItsStd) {
  const Track t = makeTrack();
  EXPECT_EQ(toMsg(t, std_msgs::Header(), "box", 0.25).scale_source, TrackedCuboid::SCALE_OBJECT_HEIGHT);
  const TrackedCuboid none = toMsg(t, std_msgs::Header(), "box", 0.0);
  EXPECT_EQ(none.scale_source, TrackedCuboid::SCALE_NONE);
  EXPECT_FALSE(none.is_metric);
  TrackScale plane;
  plane.scale_m = 0.3;
  plane.scale_std_m = 0.01;
  plane.source = ScaleSource::kSupportPlane;
  const TrackedCuboid m = toMsg(t, std_msgs::Header(), "box", plane);
  EXPECT_TRUE(m.is_metric);
  EXPECT_EQ(m.scale_source, TrackedCuboid::SCALE_SUPPORT_PLANE);
  EXPECT_DOUBLE_EQ(m.scale_m, 0.3);
  EXPECT_DOUBLE_EQ(m.scale_std_m, 0.01);
  EXPECT_DOUBLE_EQ(m.metric_dimensions.z, 2.0 * 0.3);
  // The scale's std widens the position along the viewing ray (z here).
  const double z_rel = t.pose.T_camera_object.translation().z();
  EXPECT_NEAR(m.pose.covariance[2 * 6 + 2], t.pose.covariance(2, 2) * 0.09 + 0.01 * 0.01 * z_rel * z_rel, 1e-12);
}

TEST(ConversionsTest, TransformCuboidMovesPoseAndRotatesCovariance) {
  TrackedCuboid c = toMsg(makeTrack(), std_msgs::Header(), "box", 0.0);
  const Eigen::Isometry3d T_world_cam = Eigen::Translation3d(1, 2, 3) * Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX());
  geometry_msgs::TransformStamped T = tf2::eigenToTransform(T_world_cam);
  T.header.frame_id = "world";
  const TrackedCuboid w = transformCuboid(c, T);
  EXPECT_EQ(w.header.frame_id, "world");
  EXPECT_TRUE(fromPoseMsg(w.pose.pose).isApprox(T_world_cam * fromPoseMsg(c.pose.pose), 1e-9));
  // x stays x; camera z becomes world -y under +90 deg about x.
  EXPECT_NEAR(w.pose.covariance[0], c.pose.covariance[0], 1e-12);
  EXPECT_NEAR(w.pose.covariance[1 * 6 + 1], c.pose.covariance[2 * 6 + 2], 1e-12);
  EXPECT_NEAR(w.pose.covariance[4 * 6 + 4], c.pose.covariance[5 * 6 + 5], 1e-12);
}

TEST(ConversionsTest, CheckInputNamesTheProblem) {
  sensor_msgs::Image image;
  image.width = 320, image.height = 240, image.encoding = "bgr8";
  const sensor_msgs::CameraInfo info = makeInfo();
  EXPECT_EQ(checkInput(image, info, false), "");
  image.encoding = "16UC1";
  EXPECT_NE(checkInput(image, info, false).find("16UC1"), std::string::npos);
  image.encoding = "mono8";
  sensor_msgs::CameraInfo zero = info;
  zero.K.fill(0.0);
  EXPECT_NE(checkInput(image, zero, false).find("focal length"), std::string::npos);
  EXPECT_EQ(checkInput(image, zero, true), "");  // rectified input reads P
  sensor_msgs::CameraInfo other = info;
  other.width = 640;
  EXPECT_NE(checkInput(image, other, false).find("differs"), std::string::npos);
}

TEST(ConversionsTest, CheckDistortionTakesTheRadialTangentialModelsAndRejectsTheRest) {
  sensor_msgs::Image image;
  image.width = 320, image.height = 240, image.encoding = "bgr8";
  auto with = [](const std::string& model, std::vector<double> D) {
    sensor_msgs::CameraInfo info = makeInfo();
    info.distortion_model = model;
    info.D = std::move(D);
    return info;
  };
  EXPECT_EQ(checkInput(image, with("plumb_bob", {0.1, -0.05, 0.001, 0.002, 0.01}), false), "");
  EXPECT_EQ(checkInput(image, with("plumb_bob", {0.1, -0.05, 0.001, 0.002}), false), "");
  EXPECT_EQ(checkInput(image, with("rational_polynomial", {0.1, -0.05, 0, 0, 0.01, 0.1, -0.02, 0.003}), false), "");
  EXPECT_EQ(checkInput(image, with("", {}), false), "");
  EXPECT_EQ(checkInput(image, with("", {0, 0, 0, 0, 0}), false), "");
  const std::string fisheye = checkInput(image, with("equidistant", {0.1, 0.01, -0.002, 0.0005}), false);
  EXPECT_NE(fisheye.find("equidistant"), std::string::npos) << fisheye;
  EXPECT_NE(fisheye.find("input_is_rectified"), std::string::npos) << fisheye;
  EXPECT_EQ(checkInput(image, with("equidistant", {0.1, 0.01, -0.002, 0.0005}), true), "");  // D unused
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(checkInput(image, with("plumb_bob", {0.1, nan, 0, 0, 0}), false).find("non-finite"), std::string::npos);
  EXPECT_NE(checkInput(image, with("rational_polynomial", {0.1, 0, 0, 0, 0}), false).find("8 coefficients"),
            std::string::npos);
  EXPECT_NE(checkInput(image, with("plumb_bob", {0.1, 0, 0}), false).find("4 or 5"), std::string::npos);
  EXPECT_NE(checkInput(image, with("kannala", {0.1, 0, 0, 0}), false).find("unsupported distortion_model 'kannala'"),
            std::string::npos);
  sensor_msgs::CameraInfo bad_k = makeInfo();
  bad_k.K[2] = nan;
  EXPECT_NE(checkInput(image, bad_k, false).find("K is not finite"), std::string::npos);
}

// Per accepted model: a box's corners projected by the core with the
// intrinsics from image_geometry land where image_geometry's own model puts
// them (unrectifyPoint of the pinhole projection), and PnP on the distorted
// corners finds the pose again.
TEST(ConversionsTest, EveryAcceptedModelProjectsAsImageGeometryAndPnPInvertsIt) {
  const std::vector<std::pair<std::string, std::vector<double>>> models = {
      {"plumb_bob", {-0.21, 0.06, 0.0012, -0.0008, -0.01}},
      {"rational_polynomial", {0.35, -0.12, 0.0009, 0.0011, 0.02, 0.62, -0.2, 0.05}}};
  for (const auto& [name, D] : models) {
    SCOPED_TRACE(name);
    sensor_msgs::CameraInfo info = makeInfo();
    info.width = 640, info.height = 480;
    info.distortion_model = name;
    info.D = D;
    info.K = {480, 0, 322, 0, 478, 236, 0, 0, 1};
    info.P = {480, 0, 322, 0, 0, 478, 236, 0, 0, 0, 1, 0};  // rectified = the pinhole of K
    sensor_msgs::Image image;
    image.width = 640, image.height = 480, image.encoding = "bgr8";
    ASSERT_EQ(checkInput(image, info, false), "");
    image_geometry::PinholeCameraModel model;
    ASSERT_TRUE(model.fromCameraInfo(info));
    const CameraIntrinsics camera = intrinsicsFromCameraModel(model, false);
    ASSERT_EQ(camera.distortion.size(), D.size());
    CameraIntrinsics pinhole = camera;
    pinhole.distortion.clear();

    const Eigen::Vector3d dims(0.8, 1.0, 0.6);
    const Eigen::Isometry3d T = Eigen::Translation3d(0.9, 0.5, 4.0) *
                                Eigen::AngleAxisd(0.6, Eigen::Vector3d(0.2, 1.0, 0.1).normalized());
    Keypoints2d distorted_px, ideal_px;
    ASSERT_TRUE(projectCuboid(camera, T, dims, &distorted_px));
    ASSERT_TRUE(projectCuboid(pinhole, T, dims, &ideal_px));
    CornerArray corner_px, sigma_px;
    double max_shift_px = 0.0;
    for (int i = 0; i < kNumCorners; ++i) {
      // unrectifyPoint distorts by the model in closed form (rectifyPoint
      // iterates and stops short under strong rational distortion).
      const cv::Point2d raw = model.unrectifyPoint(cv::Point2d(ideal_px[i + 1].x(), ideal_px[i + 1].y()));
      EXPECT_NEAR(raw.x, distorted_px[i + 1].x(), 1e-3) << "corner " << i;
      EXPECT_NEAR(raw.y, distorted_px[i + 1].y(), 1e-3) << "corner " << i;
      max_shift_px = std::max(max_shift_px, (distorted_px[i + 1] - ideal_px[i + 1]).norm());
      corner_px[i] = distorted_px[i + 1];
      sigma_px[i] = Eigen::Vector2d(1.0, 1.0);
    }
    EXPECT_GT(max_shift_px, 5.0);  // the distortion matters at these corners
    CornerMask use;
    use.fill(true);
    const CuboidPose pose = CuboidPnP(CoreParams()).solve(corner_px, sigma_px, use, dims, camera);
    ASSERT_TRUE(pose.valid);
    EXPECT_LT((pose.T_camera_object.translation() - T.translation()).norm(), 1e-4);
    EXPECT_LT(Eigen::AngleAxisd(pose.T_camera_object.linear().transpose() * T.linear()).angle(), 1e-5);
  }
}

TEST(ConversionsTest, RectifiedInputUsesPOtherwiseKAndD) {
  image_geometry::PinholeCameraModel model;
  model.fromCameraInfo(makeInfo());
  const CameraIntrinsics raw = intrinsicsFromCameraModel(model, false);
  EXPECT_EQ(raw.fx, 300);
  EXPECT_EQ(raw.fy, 310);
  ASSERT_EQ(raw.distortion.size(), 5u);
  EXPECT_EQ(raw.distortion[0], 0.1);
  const CameraIntrinsics rect = intrinsicsFromCameraModel(model, true);
  EXPECT_EQ(rect.fx, 280);
  EXPECT_EQ(rect.cy, 118);
  EXPECT_TRUE(rect.distortion.empty());
  EXPECT_EQ(rect.width, 320);
}

TEST(VisualizationTest, MarkersClearFirstThenEdgesAndLabelPerTrack) {
  TrackedCuboidArray array;
  array.header.frame_id = "cam";
  Track a = makeTrack(), b = makeTrack();
  b.id = 9;
  array.cuboids = {toMsg(a, array.header, "box", 0.0), toMsg(b, array.header, "box", 0.0)};
  const visualization_msgs::MarkerArray m = makeMarkers(array, 0.5);
  ASSERT_EQ(m.markers.size(), 5u);
  EXPECT_EQ(m.markers[0].action, visualization_msgs::Marker::DELETEALL);
  EXPECT_EQ(m.markers[1].type, visualization_msgs::Marker::LINE_LIST);
  EXPECT_EQ(m.markers[1].points.size(), 24u);
  EXPECT_EQ(m.markers[1].id, 7);
  EXPECT_EQ(m.markers[2].type, visualization_msgs::Marker::TEXT_VIEW_FACING);
  EXPECT_NE(m.markers[2].text.find("7"), std::string::npos);
  EXPECT_EQ(m.markers[3].id, 9);
  EXPECT_NE(m.markers[1].color.r + 10 * m.markers[1].color.g, m.markers[3].color.r + 10 * m.markers[3].color.g);
}

// Two ground-truth boxes overlap in the image and only one track is output: the
// track is matched to the closer object only, so the other does not borrow its id.
TEST(DemoEvaluation, MatchesObjectsAndTracksOneToOne) {
  auto cuboid = [](int id, double x0) {
    TrackedCuboid c;
    c.track_id = id;
    c.box_px = {float(x0), 10.0f, float(x0 + 40.0), 50.0f};
    c.pose.pose.orientation.w = 1.0;
    c.pose.pose.position.z = 2.0;
    c.is_metric = true;
    return c;
  };
  const ros::Time stamp(5.0);
  TrackedCuboidArray gt, out;
  gt.header.stamp = out.header.stamp = stamp;
  gt.cuboids = {cuboid(0, 100.0), cuboid(1, 110.0)};
  out.cuboids = {cuboid(7, 101.0)};
  DemoEvaluation evaluation;
  evaluation.addImage(stamp);
  evaluation.addGroundTruth(gt);
  evaluation.addOutput(out);
  const DemoSummary s = evaluation.summarise();
  EXPECT_EQ(s.ground_truth_objects, 2);
  EXPECT_EQ(s.matched, 1);
  ASSERT_EQ(s.ids_per_object.count(0), 1u);
  EXPECT_EQ(s.ids_per_object.at(0), std::vector<int>{7});
  EXPECT_EQ(s.ids_per_object.count(1), 0u);
}

}  // namespace
}  // namespace centerpose_track

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "conversions_test_node");
  return RUN_ALL_TESTS();
}
