// Publishing side of the TrackerNodelet: messages, tf, markers, debug image and
// the optional fixed-frame copy of the poses, for one frame at a time.
#include "centerpose_track/ros/tracker_outputs.h"

#include <cstdarg>
#include <cstdio>

#include <cv_bridge/cv_bridge.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_eigen/tf2_eigen.h>
#include <visualization_msgs/MarkerArray.h>

#include "centerpose_track/ros/conversions.h"
#include "centerpose_track/ros/visualization.h"

namespace centerpose_track {

TrackerOutputs::TrackerOutputs(ros::NodeHandle& pnh, const NodeParams& params,
                               const std::function<void()>& connect_cb)
    : params_(params) {
  MetricScaleParams scale_params;
  scale_params.object_height_m = params_.object_height_m;
  scale_params.min_grazing_angle_deg = params_.support_min_angle_deg;
  scaler_ = MetricScaler(scale_params);
  auto cb = [connect_cb](const ros::SingleSubscriberPublisher&) { connect_cb(); };
  auto image_cb = [connect_cb](const image_transport::SingleSubscriberPublisher&) { connect_cb(); };
  it_ = std::make_shared<image_transport::ImageTransport>(pnh);
  pub_cuboids_ = pnh.advertise<TrackedCuboidArray>("cuboids", 1, cb, cb);
  pub_markers_ = pnh.advertise<visualization_msgs::MarkerArray>("markers", 1, cb, cb);
  pub_debug_ = it_->advertise("debug_image", 1, image_cb, image_cb);
  if (!params_.output_frame.empty())
    pub_cuboids_output_ = pnh.advertise<TrackedCuboidArray>("cuboids_output_frame", 1, cb, cb);
  if (!params_.output_frame.empty() || !params_.support_frame.empty()) {
    tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_);
  }
}

bool TrackerOutputs::anyoneListening() const {
  return params_.publish_tf || pub_cuboids_.getNumSubscribers() > 0 || pub_markers_.getNumSubscribers() > 0 ||
         pub_debug_.getNumSubscribers() > 0 || (pub_cuboids_output_ && pub_cuboids_output_.getNumSubscribers() > 0);
}

void TrackerOutputs::onTimeJump() {
  if (tf_buffer_) tf_buffer_->clear();
  scaler_.reset();
}

void TrackerOutputs::warnThrottled(const std::string& key, const char* format, ...) {
  // Per instance (ROS_WARN_THROTTLE is per call site: two trackers in one
  // manager would share it and one of them would never say why).
  const ros::WallTime now = ros::WallTime::now();
  auto it = last_warned_.find(key);
  if (it != last_warned_.end() && (now - it->second).toSec() < 5.0) return;
  last_warned_[key] = now;
  char text[1024];
  va_list args;
  va_start(args, format);
  std::vsnprintf(text, sizeof text, format, args);
  va_end(args);
  ROS_WARN("%s", text);
}

bool TrackerOutputs::lookUpSupportPlane(const std_msgs::Header& header, Eigen::Vector4d* plane_camera) {
  try {
    const geometry_msgs::TransformStamped T = tf_buffer_->lookupTransform(
        header.frame_id, params_.support_frame, header.stamp, ros::Duration(params_.tf_timeout_s));
    *plane_camera = planeInCamera(tf2::transformToEigen(T), params_.support_offset_m);
    return true;
  } catch (const tf2::TransformException& e) {
    warnThrottled("support_lookup",
                  "centerpose_track: support_frame '%s' not in tf for '%s' at %.3f (%s): tracks keep their last "
                      "scale, else %s",
                      params_.support_frame.c_str(), header.frame_id.c_str(), header.stamp.toSec(), e.what(),
                      params_.object_height_m > 0 ? "object_height_m" : "stay up to scale");
    return false;
  }
}

void TrackerOutputs::warnPlaneScale(const std::vector<Track>& tracks, const std::vector<TrackScale>& scales) {
  const char* fallback = params_.object_height_m > 0 ? "object_height_m" : "up to scale";
  for (size_t i = 0; i < tracks.size(); ++i) {
    const TrackScale& s = scales[i];
    if (s.plane_measured) continue;
    const char* kept = s.source == ScaleSource::kSupportPlane ? "its last scale" : fallback;
    switch (s.plane_status) {
      case PlaneScaleStatus::kOk: break;  // no pose this frame
      case PlaneScaleStatus::kAboveHorizon:
        warnThrottled("above_horizon", "centerpose_track: track %d: its bottom is above the horizon of support_frame '%s' "
                               "(not standing on it?): %s", tracks[i].id, params_.support_frame.c_str(), kept);
        break;
      case PlaneScaleStatus::kGrazing:
        warnThrottled("grazing", "centerpose_track: track %d: support_frame '%s' is seen edge-on (rays within %.1f "
                               "deg of the plane): %s", tracks[i].id, params_.support_frame.c_str(),
                          params_.support_min_angle_deg, kept);
        break;
      case PlaneScaleStatus::kCameraBelowPlane:
        warnThrottled("below_plane", "centerpose_track: the camera is not above the plane of support_frame '%s' (offset "
                               "%.3f m): boxes would be below it; %s", params_.support_frame.c_str(),
                          params_.support_offset_m, kept);
        break;
    }
  }
}

void TrackerOutputs::publish(const std_msgs::Header& header, const std::vector<Track>& tracks,
                             const CameraIntrinsics& camera, const cv::Mat& bgr, const std::string& model_name) {
  TrackedCuboidArray cuboids;
  cuboids.header = header;
  cuboids.model_name = model_name;
  // Metric scale: support_frame's plane at this stamp, else each track's last
  // scale or object_height_m (MetricScaler).
  Eigen::Vector4d plane_camera;
  const bool have_plane = !params_.support_frame.empty() && !header.frame_id.empty() && !tracks.empty() &&
                          lookUpSupportPlane(header, &plane_camera);
  const std::vector<TrackScale> scales = scaler_.update(tracks, have_plane ? &plane_camera : nullptr);
  if (have_plane) warnPlaneScale(tracks, scales);
  for (size_t i = 0; i < tracks.size(); ++i)
    cuboids.cuboids.push_back(toMsg(tracks[i], header, params_.class_name, scales[i]));
  pub_cuboids_.publish(cuboids);

  if (params_.publish_tf && !cuboids.cuboids.empty()) {
    if (header.frame_id.empty()) {
      if (!warned_empty_frame_)
        ROS_WARN("centerpose_track: the images have an empty frame_id: no tf frames are published for the tracks");
      warned_empty_frame_ = true;
    } else {
      std::vector<geometry_msgs::TransformStamped> transforms;
      for (const TrackedCuboid& c : cuboids.cuboids) {
        geometry_msgs::TransformStamped T;
        T.header = header;
        T.child_frame_id = trackFrameId(params_.tf_prefix, c.class_name, c.track_id);
        T.transform.translation.x = c.pose.pose.position.x;
        T.transform.translation.y = c.pose.pose.position.y;
        T.transform.translation.z = c.pose.pose.position.z;
        T.transform.rotation = c.pose.pose.orientation;
        transforms.push_back(T);
      }
      tf_broadcaster_.sendTransform(transforms);
    }
  }
  if (pub_markers_.getNumSubscribers() > 0) pub_markers_.publish(makeMarkers(cuboids, params_.marker_lifetime_s));
  if (pub_cuboids_output_ && pub_cuboids_output_.getNumSubscribers() > 0) publishOutputFrame(cuboids);
  if (pub_debug_.getNumSubscribers() > 0) {
    cv_bridge::CvImage debug(header, sensor_msgs::image_encodings::BGR8, bgr.clone());
    drawTracks(tracks, camera, params_.class_name, &debug.image);
    pub_debug_.publish(debug.toImageMsg());
  }
}

void TrackerOutputs::publishOutputFrame(const TrackedCuboidArray& cuboids) {
  geometry_msgs::TransformStamped T_output_camera;
  try {
    T_output_camera = tf_buffer_->lookupTransform(params_.output_frame, cuboids.header.frame_id, cuboids.header.stamp,
                                                  ros::Duration(params_.tf_timeout_s));
  } catch (const tf2::TransformException& e) {
    warnThrottled("output_frame", "centerpose_track: no ~cuboids_output_frame for this frame: tf '%s' <- '%s' at %.3f: %s",
                      params_.output_frame.c_str(), cuboids.header.frame_id.c_str(), cuboids.header.stamp.toSec(),
                      e.what());
    return;
  }
  TrackedCuboidArray out;
  out.header = cuboids.header;
  out.header.frame_id = params_.output_frame;
  out.model_name = cuboids.model_name;
  for (const TrackedCuboid& c : cuboids.cuboids) out.cuboids.push_back(transformCuboid(c, T_output_camera));
  pub_cuboids_output_.publish(out);
}

}  // namespace centerpose_track
