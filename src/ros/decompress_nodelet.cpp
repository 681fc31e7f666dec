// DecompressNodelet: decodes sensor_msgs/CompressedImage (JPEG/PNG, as in the
// demo bag of scripts/make_demo_bag.sh) to a bgr8 sensor_msgs/Image with the same
// header. Stands in for compressed_image_transport, which Debian does not ship.
#include <mutex>

#include <cv_bridge/cv_bridge.h>
#include <nodelet/nodelet.h>
#include <opencv2/imgcodecs.hpp>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>

namespace centerpose_track {

// Topics: in/compressed (CompressedImage) -> out (Image, bgr8).
// Parameters: ~queue_size (5: a decode takes ~1 ms, so a replay loses no frame).
class DecompressNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    getPrivateNodeHandle().param("queue_size", queue_size_, 5);
    // Lazy: subscribe to the compressed stream only while `out` has subscribers.
    const ros::SubscriberStatusCallback update = [this](const ros::SingleSubscriberPublisher&) { updateSubscription(); };
    std::lock_guard<std::mutex> lock(mutex_);
    publisher_ = getNodeHandle().advertise<sensor_msgs::Image>("out", queue_size_, update, update);
  }

  void updateSubscription() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (publisher_.getNumSubscribers() == 0) {
      subscriber_.shutdown();
    } else if (!subscriber_) {
      subscriber_ = getNodeHandle().subscribe("in/compressed", queue_size_, &DecompressNodelet::decompress, this);
    }
  }

  void decompress(const sensor_msgs::CompressedImage::ConstPtr& msg) {
    cv::Mat bgr;
    if (!msg->data.empty()) {
      try {
        const cv::Mat encoded(1, int(msg->data.size()), CV_8UC1, const_cast<uint8_t*>(msg->data.data()));
        bgr = cv::imdecode(encoded, cv::IMREAD_COLOR);  // mono or colour in, 3-channel BGR out
      } catch (const cv::Exception&) {
        bgr.release();
      }
    }
    if (bgr.empty()) {
      NODELET_ERROR_THROTTLE(5.0, "cannot decode the CompressedImage on %s (format '%s', %zu bytes): dropped",
                             getNodeHandle().resolveName("in/compressed").c_str(), msg->format.c_str(),
                             msg->data.size());
      return;
    }
    // A shared pointer, so that nodelets in the same manager get it without a copy.
    publisher_.publish(cv_bridge::CvImage(msg->header, sensor_msgs::image_encodings::BGR8, bgr).toImageMsg());
  }

  std::mutex mutex_;  // guards subscriber_ against concurrent (dis)connect callbacks
  int queue_size_ = 5;
  ros::Publisher publisher_;
  ros::Subscriber subscriber_;
};

}  // namespace centerpose_track

PLUGINLIB_EXPORT_CLASS(centerpose_track::DecompressNodelet, nodelet::Nodelet)
