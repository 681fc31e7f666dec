// TrackerNodelet: the ROS surface over the ROS-free pipeline. Shape of
// image_proc's nodelets: onInit -> connectCb (lazy subscription) -> imageCb.
#include <mutex>

#include <image_transport/image_transport.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>

#include "centerpose_track/TrackedCuboidArray.h"

namespace centerpose_track {

class TrackerNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    it_.reset(new image_transport::ImageTransport(nh));
    pnh.param<std::string>("image_transport", transport_, "raw");
    // Lazy: the camera is subscribed only while someone listens to an output.
    std::lock_guard<std::mutex> lock(connect_mutex_);
    auto connect_cb = [this](const ros::SingleSubscriberPublisher&) { connectCb(); };
    pub_cuboids_ = pnh.advertise<TrackedCuboidArray>("cuboids", 1, connect_cb, connect_cb);
  }

  void connectCb() {
    std::lock_guard<std::mutex> lock(connect_mutex_);
    if (pub_cuboids_.getNumSubscribers() == 0) {
      sub_camera_.shutdown();
    } else if (!sub_camera_) {
      image_transport::TransportHints hints(transport_, ros::TransportHints(), getPrivateNodeHandle());
      sub_camera_ = it_->subscribeCamera("image", 1, &TrackerNodelet::imageCb, this, hints);
    }
  }

  void imageCb(const sensor_msgs::ImageConstPtr& image, const sensor_msgs::CameraInfoConstPtr& info) {
    TrackedCuboidArray out;
    out.header = image->header;
    pub_cuboids_.publish(out);
  }

  std::shared_ptr<image_transport::ImageTransport> it_;
  std::string transport_;
  std::mutex connect_mutex_;
  image_transport::CameraSubscriber sub_camera_;
  ros::Publisher pub_cuboids_;
};

}  // namespace centerpose_track

PLUGINLIB_EXPORT_CLASS(centerpose_track::TrackerNodelet, nodelet::Nodelet)
