// Every output of the TrackerNodelet for one processed frame: ~cuboids (made
// metric by the MetricScaler: support_frame's plane looked up in tf at the image
// stamp, or object_height_m), ~cuboids_output_frame (tf2 lookup at the image
// stamp), tf frames per track, ~markers and ~debug_image (drawn only while
// someone subscribes).
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <image_transport/image_transport.h>
#include <opencv2/core.hpp>
#include <ros/ros.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>

#include "centerpose_track/TrackedCuboidArray.h"
#include "centerpose_track/core/camera.h"
#include "centerpose_track/core/metric_scale.h"
#include "centerpose_track/core/track.h"
#include "centerpose_track/ros/node_params.h"

namespace centerpose_track {

class TrackerOutputs {
 public:
  // Advertises the topics on `pnh`; connect_cb runs whenever a subscriber of any
  // of them comes or goes (the nodelet's lazy subscription).
  TrackerOutputs(ros::NodeHandle& pnh, const NodeParams& params, const std::function<void()>& connect_cb);

  // Someone needs inference: a subscriber on any output, or publish_tf.
  bool anyoneListening() const;

  // Publishes one frame's results, everything stamped with header.stamp.
  // `bgr` is the input frame, drawn on (copied) only for ~debug_image.
  void publish(const std_msgs::Header& header, const std::vector<Track>& tracks,
               const CameraIntrinsics& camera, const cv::Mat& bgr, const std::string& model_name);

  // Time went back (bag loop): forget the buffered tf history and the scales.
  void onTimeJump();

 private:
  void publishOutputFrame(const TrackedCuboidArray& cuboids);
  // support_frame's plane in the image's frame at its stamp; false (and a
  // throttled warning) when tf has no such transform in time.
  bool lookUpSupportPlane(const std_msgs::Header& header, Eigen::Vector4d* plane_camera);
  // A warning at most every 5 s per key, per instance (printf format).
  void warnThrottled(const std::string& key, const char* format, ...) __attribute__((format(printf, 3, 4)));
  // One throttled warning per kind of missing plane scale.
  void warnPlaneScale(const std::vector<Track>& tracks, const std::vector<TrackScale>& scales);

  NodeParams params_;
  ros::Publisher pub_cuboids_, pub_cuboids_output_, pub_markers_;
  image_transport::Publisher pub_debug_;
  std::shared_ptr<image_transport::ImageTransport> it_;
  tf2_ros::TransformBroadcaster tf_broadcaster_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  bool warned_empty_frame_ = false;
  MetricScaler scaler_;
  std::map<std::string, ros::WallTime> last_warned_;
};

}  // namespace centerpose_track
