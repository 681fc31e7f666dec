// Synthetic calibrated frames for the rostest nodes: a flat grey image and the
// CameraInfo of an ideal pinhole camera (principal point at the image centre).
#pragma once

#include <string>

#include <image_transport/publisher.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

namespace centerpose_track_test {

inline sensor_msgs::Image makeTestImage(const std::string& frame_id, int width, int height,
                                        const std::string& encoding = "bgr8", int channels = 3,
                                        int bytes_per_channel = 1) {
  sensor_msgs::Image image;
  image.header.frame_id = frame_id;
  image.width = width;
  image.height = height;
  image.encoding = encoding;
  image.step = image.width * channels * bytes_per_channel;
  image.data.assign(image.step * image.height, 100);
  return image;
}

inline sensor_msgs::CameraInfo makeTestInfo(const sensor_msgs::Image& image, double focal_px) {
  const double cx = 0.5 * image.width, cy = 0.5 * image.height;
  sensor_msgs::CameraInfo info;
  info.header = image.header;
  info.width = image.width;
  info.height = image.height;
  info.distortion_model = "plumb_bob";
  info.D = {0, 0, 0, 0, 0};
  info.K = {focal_px, 0, cx, 0, focal_px, cy, 0, 0, 1};
  info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  info.P = {focal_px, 0, cx, 0, 0, focal_px, cy, 0, 0, 0, 1, 0};
  return info;
}

// Spins until the tracker is connected both ways (it subscribes lazily: only
// once someone listens to an output) or timeout_s has passed. Image and
// camera_info on their own publishers, so that a test can wait until the
// tracker is connected to both (a CameraPublisher counts the larger of the two,
// and a frame whose CameraInfo went out before that link is never paired).
inline void waitUntilConnected(const ros::Subscriber& output, const image_transport::Publisher& image,
                               const ros::Publisher& info, double timeout_s = 30.0) {
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while ((output.getNumPublishers() == 0 || image.getNumSubscribers() == 0 || info.getNumSubscribers() == 0) &&
         ros::WallTime::now() < deadline) {
    ros::spinOnce();
    ros::WallDuration(0.05).sleep();
  }
}

}  // namespace centerpose_track_test
