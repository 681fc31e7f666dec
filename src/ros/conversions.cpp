// Core structs <-> ROS messages for the TrackerNodelet: intrinsics from
// image_geometry, input checks, Track -> TrackedCuboid (msg/TrackedCuboid.msg
// documents each field), metric scale (SPEC 3) and frame changes of poses.
#include "centerpose_track/ros/conversions.h"

#include <cmath>

#include <sensor_msgs/distortion_models.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_eigen/tf2_eigen.h>

namespace centerpose_track {

CameraIntrinsics intrinsicsFromCameraModel(const image_geometry::PinholeCameraModel& model,
                                           bool input_is_rectified) {
  CameraIntrinsics camera;
  const sensor_msgs::CameraInfo& info = model.cameraInfo();
  camera.width = static_cast<int>(info.width);
  camera.height = static_cast<int>(info.height);
  if (input_is_rectified) {
    const cv::Matx34d P = model.projectionMatrix();
    camera.fx = P(0, 0), camera.fy = P(1, 1), camera.cx = P(0, 2), camera.cy = P(1, 2);
  } else {
    const cv::Matx33d K = model.fullIntrinsicMatrix();
    camera.fx = K(0, 0), camera.fy = K(1, 1), camera.cx = K(0, 2), camera.cy = K(1, 2);
    const cv::Mat D = model.distortionCoeffs();
    for (int i = 0; i < static_cast<int>(D.total()); ++i) camera.distortion.push_back(D.at<double>(i));
    bool all_zero = true;
    for (double d : camera.distortion) all_zero = all_zero && d == 0.0;
    if (all_zero) camera.distortion.clear();
  }
  return camera;
}

std::string checkInput(const sensor_msgs::Image& image, const sensor_msgs::CameraInfo& info,
                       bool input_is_rectified) {
  namespace enc = sensor_msgs::image_encodings;
  const std::string& e = image.encoding;
  if (e != enc::BGR8 && e != enc::RGB8 && e != enc::MONO8 && e != enc::BGRA8 && e != enc::RGBA8)
    return "unsupported image encoding '" + e + "' (expected bgr8, rgb8, mono8, bgra8 or rgba8)";
  if (image.width == 0 || image.height == 0) return "empty image";
  if (info.width != image.width || info.height != image.height)
    return "CameraInfo size " + std::to_string(info.width) + "x" + std::to_string(info.height) +
           " differs from the image size " + std::to_string(image.width) + "x" + std::to_string(image.height);
  const double fx = input_is_rectified ? info.P[0] : info.K[0];
  const double fy = input_is_rectified ? info.P[5] : info.K[4];
  if (!(std::isfinite(fx) && std::isfinite(fy) && fx > 0.0 && fy > 0.0))
    return std::string("CameraInfo ") + (input_is_rectified ? "P" : "K") +
           " has a zero or invalid focal length (uncalibrated camera?)";
  // Read every frame: the boost arrays as they are, no copy.
  const double* K = input_is_rectified ? info.P.data() : info.K.data();
  const size_t n = input_is_rectified ? info.P.size() : info.K.size();
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(K[i])) return std::string("CameraInfo ") + (input_is_rectified ? "P" : "K") + " is not finite";
  return input_is_rectified ? "" : checkDistortion(info);
}

std::string checkDistortion(const sensor_msgs::CameraInfo& info) {
  const std::string problem = distortionProblem(info.distortion_model, info.D,
                                                "rectify the image (image_proc) and set input_is_rectified: true");
  return problem.empty() ? problem : "CameraInfo: " + problem;
}

geometry_msgs::Pose toPoseMsg(const Eigen::Isometry3d& T) { return tf2::toMsg(T); }

Eigen::Isometry3d fromPoseMsg(const geometry_msgs::Pose& pose) {
  Eigen::Isometry3d T;
  tf2::fromMsg(pose, T);
  return T;
}

namespace {
geometry_msgs::Vector3 toVector3(const Eigen::Vector3d& v) {
  geometry_msgs::Vector3 m;
  m.x = v.x(), m.y = v.y(), m.z = v.z();
  return m;
}
}  // namespace

TrackedCuboid toMsg(const Track& track, const std_msgs::Header& header, const std::string& class_name,
                    double scale_m) {
  TrackScale scale;
  scale.scale_m = scale_m > 0.0 ? scale_m : 0.0;
  scale.source = scale_m > 0.0 ? ScaleSource::kObjectHeight : ScaleSource::kNone;
  return toMsg(track, header, class_name, scale);
}

TrackedCuboid toMsg(const Track& track, const std_msgs::Header& header, const std::string& class_name,
                    const TrackScale& scale) {
  const double scale_m = scale.scale_m;
  TrackedCuboid m;
  m.header = header;
  m.track_id = track.id;
  m.class_name = class_name;
  m.score = static_cast<float>(track.score);
  m.confidence = static_cast<float>(track.confidence);
  m.state = track.state == TrackState::kConfirmed  ? TrackedCuboid::CONFIRMED
            : track.state == TrackState::kCoasting ? TrackedCuboid::COASTING
                                                   : TrackedCuboid::TENTATIVE;
  m.age = static_cast<uint32_t>(std::max(track.age, 0));
  m.consecutive_misses = static_cast<uint32_t>(std::max(track.consecutive_misses, 0));

  const bool metric = scale_m > 0.0;
  const double s = metric ? scale_m : 1.0;
  Eigen::Isometry3d T = track.pose.T_camera_object;
  T.translation() *= s;
  m.pose.pose = toPoseMsg(T);
  const Eigen::Matrix<double, 6, 6> cov =
      metricCovariance(track.pose.covariance, track.pose.T_camera_object.translation(), s,
                       metric ? scale.scale_std_m : 0.0);
  Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(m.pose.covariance.data()) = cov;
  m.is_metric = metric;
  m.scale_m = metric ? scale_m : 0.0;
  m.scale_std_m = metric ? scale.scale_std_m : 0.0;
  m.scale_source = !metric                                       ? TrackedCuboid::SCALE_NONE
                   : scale.source == ScaleSource::kSupportPlane ? TrackedCuboid::SCALE_SUPPORT_PLANE
                                                                 : TrackedCuboid::SCALE_OBJECT_HEIGHT;

  m.dimensions = toVector3(track.dimensions_rel);
  m.dimensions_std = toVector3(track.dimensions_sigma);
  m.metric_dimensions = toVector3(metric ? Eigen::Vector3d(track.dimensions_rel * scale_m) : Eigen::Vector3d::Zero());

  // Keypoint 0 is the 2D box centre: the tracker filters only the corners, so its
  // std is not estimated (0) and its confidence is 1 (message definition).
  m.keypoints_px[0] = static_cast<float>(track.center_px.x());
  m.keypoints_px[1] = static_cast<float>(track.center_px.y());
  m.keypoint_confidence[0] = 1.0f;
  for (int i = 0; i < kNumCorners; ++i) {
    m.keypoints_px[2 * (i + 1)] = static_cast<float>(track.corner_px[i].x());
    m.keypoints_px[2 * (i + 1) + 1] = static_cast<float>(track.corner_px[i].y());
    m.keypoints_std_px[2 * (i + 1)] = static_cast<float>(track.corner_sigma_px[i].x());
    m.keypoints_std_px[2 * (i + 1) + 1] = static_cast<float>(track.corner_sigma_px[i].y());
    m.keypoint_confidence[i + 1] = static_cast<float>(track.corner_confidence[i]);
  }
  for (int k = 0; k < kNumKeypoints; ++k) {
    m.reprojected_keypoints_px[2 * k] = static_cast<float>(track.reprojected_px[k].x());
    m.reprojected_keypoints_px[2 * k + 1] = static_cast<float>(track.reprojected_px[k].y());
  }
  m.reprojection_error_px = static_cast<float>(track.pose.reprojection_error_px);
  for (int i = 0; i < 4; ++i) m.box_px[i] = static_cast<float>(track.box_px[i]);
  return m;
}

TrackedCuboid transformCuboid(const TrackedCuboid& cuboid, const geometry_msgs::TransformStamped& T_target_source) {
  TrackedCuboid out = cuboid;
  const Eigen::Isometry3d T = tf2::transformToEigen(T_target_source);
  out.header.frame_id = T_target_source.header.frame_id;
  out.pose.pose = toPoseMsg(T * fromPoseMsg(cuboid.pose.pose));
  // Position and rotation perturbations both turn with R (rotation about the
  // fixed axes of the new frame); the translation of T adds no uncertainty.
  Eigen::Matrix<double, 6, 6> R6 = Eigen::Matrix<double, 6, 6>::Zero();
  R6.topLeftCorner<3, 3>() = T.linear();
  R6.bottomRightCorner<3, 3>() = T.linear();
  Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>> cov(cuboid.pose.covariance.data());
  Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(out.pose.covariance.data()) = R6 * cov * R6.transpose();
  return out;
}

std::string trackFrameId(const std::string& prefix, const std::string& class_name, int track_id) {
  return prefix + class_name + "_" + std::to_string(track_id);
}

}  // namespace centerpose_track
