// Conversions between the ROS-free core structs (Track, CameraIntrinsics) and
// ROS messages: TrackedCuboid (every field), intrinsics from CameraInfo through
// image_geometry, metric scaling (SPEC 3 "relative cuboid") and frame changes.
#pragma once

#include <string>

#include <Eigen/Geometry>
#include <geometry_msgs/PoseWithCovariance.h>
#include <geometry_msgs/TransformStamped.h>
#include <image_geometry/pinhole_camera_model.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include "centerpose_track/TrackedCuboid.h"
#include "centerpose_track/TrackedCuboidArray.h"
#include "centerpose_track/core/camera.h"
#include "centerpose_track/core/metric_scale.h"
#include "centerpose_track/core/track.h"

namespace centerpose_track {

// Intrinsics of a camera model: P (no distortion) for rectified input, else K
// and D. The size is the CameraInfo's (binning and ROI are not supported).
CameraIntrinsics intrinsicsFromCameraModel(const image_geometry::PinholeCameraModel& model,
                                           bool input_is_rectified);

// Why an Image + CameraInfo pair cannot be processed ("" if it can):
// unsupported encoding, zero or non-finite focal length or K (P when
// rectified), size mismatch, and for unrectified input checkDistortion.
std::string checkInput(const sensor_msgs::Image& image, const sensor_msgs::CameraInfo& info,
                       bool input_is_rectified);
// Why D cannot be used ("" if it can): a non-finite coefficient, a model the
// core does not project with (equidistant, unknown), or the wrong count
// (plumb_bob 4 or 5, rational_polynomial 8). All-zero D of any length with
// plumb_bob, rational_polynomial or no model name is no distortion.
std::string checkDistortion(const sensor_msgs::CameraInfo& info);

// One track as a message. scale.scale_m > 0 makes the pose, its covariance
// (metricCovariance: the scale's std included) and metric_dimensions metric
// (is_metric true, scale_source from scale.source); 0 leaves them in units of
// the object's height (SCALE_NONE).
TrackedCuboid toMsg(const Track& track, const std_msgs::Header& header, const std::string& class_name,
                    const TrackScale& scale);
// The same with a known object height (scale_m > 0: SCALE_OBJECT_HEIGHT) or none (0).
TrackedCuboid toMsg(const Track& track, const std_msgs::Header& header, const std::string& class_name,
                    double scale_m);

geometry_msgs::Pose toPoseMsg(const Eigen::Isometry3d& T);
Eigen::Isometry3d fromPoseMsg(const geometry_msgs::Pose& pose);

// The pose of `cuboid` re-expressed in the frame of T_target_source (its
// covariance rotated with it); the header's frame_id becomes target_frame.
TrackedCuboid transformCuboid(const TrackedCuboid& cuboid, const geometry_msgs::TransformStamped& T_target_source);

// tf child frame of one track: <prefix><class>_<id>.
std::string trackFrameId(const std::string& prefix, const std::string& class_name, int track_id);

}  // namespace centerpose_track
