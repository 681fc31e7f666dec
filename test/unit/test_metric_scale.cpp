// Metric scale (core/metric_scale.h): the support-plane scale of one box, its
// refusals (above the horizon, edge-on, camera below the plane), and the
// per-track filter: steady under noise, deaf to one wrong frame, restarting
// on a lasting change, falling back when a frame has no plane.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "centerpose_track/core/metric_scale.h"

using namespace centerpose_track;

namespace {

// A camera 1.2 m above the floor (world z up), looking down 30 deg, and a box
// of metric size dims_m standing on the floor 2 m ahead: its relative pose
// (height 1) and the floor in the camera frame.
struct FloorScene {
  Eigen::Vector3d dims_m{0.4, 0.3, 0.2};
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_camera_object_m = Eigen::Isometry3d::Identity();
  explicit FloorScene(double pitch_down_deg = 30.0, double camera_height_m = 1.2, double yaw = 0.4) {
    const double p = pitch_down_deg * M_PI / 180.0;
    // Camera optical axes in the world: x right, y down, z forward.
    const Eigen::Vector3d forward(0, std::cos(p), -std::sin(p)), right(1, 0, 0);
    T_world_camera.linear().col(0) = right;
    T_world_camera.linear().col(1) = forward.cross(right);
    T_world_camera.linear().col(2) = forward;
    T_world_camera.translation() = Eigen::Vector3d(0, 0, camera_height_m);
    Eigen::Isometry3d T_world_object = Eigen::Isometry3d::Identity();
    const Eigen::Vector3d x_axis(std::cos(yaw), std::sin(yaw), 0), y_axis(0, 0, 1);
    T_world_object.linear().col(0) = x_axis;
    T_world_object.linear().col(1) = y_axis;
    T_world_object.linear().col(2) = x_axis.cross(y_axis);
    T_world_object.translation() = Eigen::Vector3d(0.1, 2.0, 0.5 * dims_m.y());
    T_camera_object_m = T_world_camera.inverse() * T_world_object;
  }
  Eigen::Vector4d floorInCamera() const { return planeInCamera(T_world_camera.inverse(), 0.0); }
  Track track(int id, double scale_error = 1.0) const {
    Track t;
    t.id = id;
    t.pose.valid = true;
    t.pose.T_camera_object = T_camera_object_m;
    t.pose.T_camera_object.translation() /= dims_m.y() * scale_error;  // relative units, maybe off
    t.dimensions_rel = dims_m / dims_m.y();
    return t;
  }
};

}  // namespace

TEST(SupportPlaneScaleTest, PutsTheBottomFaceOnThePlane) {
  const FloorScene scene;
  const PlaneScale s = supportPlaneScale(scene.track(0).pose.T_camera_object, scene.track(0).dimensions_rel,
                                         scene.floorInCamera(), 3.0 * M_PI / 180.0);
  ASSERT_EQ(s.status, PlaneScaleStatus::kOk);
  EXPECT_NEAR(s.scale, scene.dims_m.y(), 1e-9);  // metres per unit of height: the height
  EXPECT_NEAR(s.spread_rel, 0.0, 1e-9);
  // The evaluation's form gives the same.
  EXPECT_NEAR(groundPlaneScale(scene.track(0).pose.T_camera_object, scene.track(0).dimensions_rel,
                               scene.floorInCamera()),
              scene.dims_m.y(), 1e-9);
}

TEST(SupportPlaneScaleTest, PlaneOfAFrameAtAnOffset) {
  // A table frame 0.5 m below the camera's origin... seen from a camera
  // whose frame is the table frame turned: the plane z = 0.75 in that frame.
  Eigen::Isometry3d T_camera_table = Eigen::Isometry3d::Identity();
  T_camera_table.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 0.2, 0).normalized()).toRotationMatrix();
  T_camera_table.translation() = Eigen::Vector3d(0.1, -0.2, 1.5);
  const Eigen::Vector4d plane = planeInCamera(T_camera_table, 0.75);
  EXPECT_NEAR(plane.head<3>().norm(), 1.0, 1e-12);
  for (const Eigen::Vector2d xy : {Eigen::Vector2d(0, 0), Eigen::Vector2d(1.5, -2.0)}) {
    const Eigen::Vector3d p = T_camera_table * Eigen::Vector3d(xy.x(), xy.y(), 0.75);
    EXPECT_NEAR(plane.head<3>().dot(p) + plane.w(), 0.0, 1e-12);
  }
  // The table's own origin (z = 0) is 0.75 m below the plane along its normal.
  EXPECT_NEAR(plane.head<3>().dot(T_camera_table.translation()) + plane.w(), -0.75, 1e-12);
}

TEST(SupportPlaneScaleTest, RefusesWhatItCannotScale) {
  const FloorScene scene;
  const Track t = scene.track(0);
  // The plane above the camera (a ceiling seen as support): boxes would be below it.
  Eigen::Isometry3d T_world_ceiling = Eigen::Isometry3d::Identity();
  T_world_ceiling.translation() = Eigen::Vector3d(0, 0, 2.5);
  const Eigen::Vector4d ceiling = planeInCamera(scene.T_world_camera.inverse() * T_world_ceiling, 0.0);
  EXPECT_EQ(supportPlaneScale(t.pose.T_camera_object, t.dimensions_rel, ceiling).status,
            PlaneScaleStatus::kCameraBelowPlane);
  // A box predicted above the horizon: its bottom corners' rays never meet the floor.
  Track high = t;
  high.pose.T_camera_object.translation() += Eigen::Vector3d(0, -20.0, 0);  // far up in the image
  EXPECT_EQ(supportPlaneScale(high.pose.T_camera_object, high.dimensions_rel, scene.floorInCamera()).status,
            PlaneScaleStatus::kAboveHorizon);
  // The floor seen edge-on: a camera 2 cm above it, the box 2 m away.
  const FloorScene low(0.0, 0.02);
  const Track grazing = low.track(1);
  EXPECT_EQ(supportPlaneScale(grazing.pose.T_camera_object, grazing.dimensions_rel, low.floorInCamera(),
                              3.0 * M_PI / 180.0)
                .status,
            PlaneScaleStatus::kGrazing);
  EXPECT_EQ(supportPlaneScale(grazing.pose.T_camera_object, grazing.dimensions_rel, low.floorInCamera(), 0.0).status,
            PlaneScaleStatus::kOk);
}

TEST(MetricScalerTest, NoisyFramesConvergeAndOneWrongFrameDoesNotMoveIt) {
  const FloorScene scene;
  MetricScaler scaler;
  const Eigen::Vector4d floor = scene.floorInCamera();
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.04);  // 4 % per-frame scale error
  double first_std = 0.0;
  TrackScale s;
  for (int f = 0; f < 40; ++f) {
    s = scaler.update({scene.track(7, std::exp(noise(rng)))}, &floor).at(0);
    ASSERT_EQ(s.source, ScaleSource::kSupportPlane);
    ASSERT_TRUE(s.plane_measured);
    if (f == 0) first_std = s.scale_std_m;
  }
  EXPECT_NEAR(s.scale_m, 0.3, 0.3 * 0.03);
  EXPECT_LT(s.scale_std_m, 0.5 * first_std);
  // One frame whose box is 60 % too near (its bottom corners off): not fused, the scale stays.
  const double before = s.scale_m;
  s = scaler.update({scene.track(7, 1.6)}, &floor).at(0);
  EXPECT_FALSE(s.plane_measured);
  EXPECT_NEAR(s.scale_m, before, 1e-12);
  // A lasting change (restart_after_outliers frames in a row): it follows.
  for (int f = 0; f < scaler.params().restart_after_outliers; ++f) s = scaler.update({scene.track(7, 1.6)}, &floor).at(0);
  const Track moved = scene.track(7, 1.6);
  const double moved_scale = supportPlaneScale(moved.pose.T_camera_object, moved.dimensions_rel, floor).scale;
  EXPECT_GT(moved_scale, 1.3 * 0.3);  // the box seen nearer: a larger scale puts it on the floor
  EXPECT_NEAR(s.scale_m, moved_scale, 0.01 * moved_scale);
}

TEST(MetricScalerTest, FramesWithoutAPlaneKeepTheScaleOrFallBack) {
  const FloorScene scene;
  const Eigen::Vector4d floor = scene.floorInCamera();
  MetricScaleParams with_height;
  with_height.object_height_m = 0.28;
  MetricScaler scaler(with_height);
  scaler.update({scene.track(1)}, &floor);
  // No plane this frame (tf lookup failed): track 1 keeps its plane scale,
  // a new track 2 takes the category's height.
  const std::vector<TrackScale> s = scaler.update({scene.track(1), scene.track(2)}, nullptr);
  EXPECT_EQ(s[0].source, ScaleSource::kSupportPlane);
  EXPECT_NEAR(s[0].scale_m, 0.3, 1e-9);
  EXPECT_EQ(s[1].source, ScaleSource::kObjectHeight);
  EXPECT_DOUBLE_EQ(s[1].scale_m, 0.28);
  EXPECT_DOUBLE_EQ(s[1].scale_std_m, 0.0);
  // Without a height: up to scale.
  MetricScaler none;
  const TrackScale n = none.update({scene.track(3)}, nullptr).at(0);
  EXPECT_EQ(n.source, ScaleSource::kNone);
  EXPECT_DOUBLE_EQ(n.scale_m, 0.0);
  // A box above the horizon in a frame with a plane: the status says why.
  Track high = scene.track(4);
  high.pose.T_camera_object.translation() += Eigen::Vector3d(0, -20.0, 0);
  const TrackScale h = none.update({high}, &floor).at(0);
  EXPECT_EQ(h.plane_status, PlaneScaleStatus::kAboveHorizon);
  EXPECT_EQ(h.source, ScaleSource::kNone);
  // After a reset (time jump) the scales are gone.
  scaler.reset();
  EXPECT_EQ(scaler.update({scene.track(1)}, nullptr).at(0).source, ScaleSource::kObjectHeight);
}

TEST(MetricScalerTest, CovarianceCarriesTheScaleUncertaintyAlongTheRay) {
  Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Identity() * 1e-4;
  const Eigen::Vector3d t_rel(0.5, 0.2, 6.0);
  const Eigen::Matrix<double, 6, 6> m = metricCovariance(cov, t_rel, 0.3, 0.015);
  // Along the ray: 0.3^2 1e-4 + 0.015^2 |t|^2; across it only the PnP's.
  const Eigen::Vector3d ray = t_rel.normalized();
  const double along = ray.transpose() * m.topLeftCorner<3, 3>() * ray;
  EXPECT_NEAR(along, 0.09e-4 + 0.015 * 0.015 * t_rel.squaredNorm(), 1e-12);
  const Eigen::Vector3d across = ray.cross(Eigen::Vector3d::UnitX()).normalized();
  const double sideways = across.transpose() * m.topLeftCorner<3, 3>() * across;
  EXPECT_NEAR(sideways, 0.09e-4, 1e-12);
  EXPECT_NEAR(m(3, 3), 1e-4, 1e-15);  // rotation unchanged
}
