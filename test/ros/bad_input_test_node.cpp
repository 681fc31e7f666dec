// rostest node: bad input (16UC1 encoding, CameraInfo with K = 0, CameraInfo of
// another size) gets no output and one throttled error each, and leaves the
// tracker alive; bgr8, rgb8 and mono8 frames are all answered.
#include <gtest/gtest.h>

#include <mutex>
#include <string>
#include <vector>

#include <image_transport/image_transport.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Log.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include "centerpose_track/TrackedCuboidArray.h"
#include "test_frames.h"

namespace {

sensor_msgs::Image makeImage(const std::string& encoding, int channels, int bytes_per_channel) {
  return centerpose_track_test::makeTestImage("bad_input_optical_frame", 160, 120, encoding, channels,
                                              bytes_per_channel);
}

sensor_msgs::CameraInfo makeInfo(const sensor_msgs::Image& image) {
  return centerpose_track_test::makeTestInfo(image, 150.0);
}

class BadInputTest : public testing::Test {
 protected:
  void SetUp() override {
    ros::NodeHandle pnh("~");
    pnh.param<std::string>("image_topic", image_topic_, "/bad_camera/image_raw");
    pnh.param<std::string>("output_topic", output_topic_, "/centerpose_tracker/cuboids");
    sub_ = nh_.subscribe<centerpose_track::TrackedCuboidArray>(
        output_topic_, 10, [this](const centerpose_track::TrackedCuboidArray::ConstPtr& m) {
          std::lock_guard<std::mutex> lock(mutex_);
          outputs_.push_back(m->header.stamp);
        });
    sub_log_ = nh_.subscribe<rosgraph_msgs::Log>("/rosout", 100, [this](const rosgraph_msgs::Log::ConstPtr& m) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (m->level >= rosgraph_msgs::Log::ERROR && m->msg.find("centerpose_track") != std::string::npos)
        errors_.push_back(m->msg);
    });
    it_ = std::make_unique<image_transport::ImageTransport>(nh_);
    pub_ = it_->advertiseCamera(image_topic_, 1);
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(30.0);
    while ((sub_.getNumPublishers() == 0 || pub_.getNumSubscribers() == 0) && ros::WallTime::now() < deadline)
      spinFor(0.05);
    ASSERT_GT(pub_.getNumSubscribers(), 0u) << "tracker does not subscribe " << image_topic_;
  }

  void spinFor(double seconds) {
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(seconds);
    while (ros::WallTime::now() < until) {
      ros::spinOnce();
      ros::WallDuration(0.01).sleep();
    }
  }

  // Publishes one pair; returns whether an output with its stamp came within `wait_s`.
  bool sendAndWait(sensor_msgs::Image image, sensor_msgs::CameraInfo info, double wait_s) {
    image.header.stamp = info.header.stamp = ros::Time(1700000000, 0) + ros::Duration(0.1 * ++frame_);
    pub_.publish(image, info);
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(wait_s);
    ros::WallTime resend = ros::WallTime::now() + ros::WallDuration(1.0);
    while (ros::WallTime::now() < until) {
      ros::spinOnce();
      // A pair published while the camera_info link is still connecting is lost:
      // send it again (once a second, so the bad-input error counts are unchanged).
      if (ros::WallTime::now() > resend) {
        pub_.publish(image, info);
        resend += ros::WallDuration(1.0);
      }
      {
        std::lock_guard<std::mutex> lock(mutex_);
        for (const ros::Time& t : outputs_)
          if (t == image.header.stamp) return true;
      }
      ros::WallDuration(0.01).sleep();
    }
    return false;
  }

  // Error lines received since the last call that contain `text`.
  int takeErrors(const std::string& text) {
    spinFor(1.0);  // /rosout is asynchronous
    std::lock_guard<std::mutex> lock(mutex_);
    int n = 0;
    for (const std::string& e : errors_) n += e.find(text) != std::string::npos;
    errors_.clear();
    return n;
  }

  ros::NodeHandle nh_;
  std::string image_topic_, output_topic_;
  ros::Subscriber sub_, sub_log_;
  std::unique_ptr<image_transport::ImageTransport> it_;
  image_transport::CameraPublisher pub_;
  std::mutex mutex_;
  std::vector<ros::Time> outputs_;
  std::vector<std::string> errors_;
  int frame_ = 0;
};

TEST_F(BadInputTest, BadFramesAreRejectedWithOneThrottledErrorEachAndTheTrackerLives) {
  const sensor_msgs::Image good = makeImage("bgr8", 3, 1);
  ASSERT_TRUE(sendAndWait(good, makeInfo(good), 10.0)) << "no answer to a good frame";

  const sensor_msgs::Image depth = makeImage("16UC1", 1, 2);
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(sendAndWait(depth, makeInfo(depth), 0.5));
  EXPECT_EQ(takeErrors("16UC1"), 1) << "expected exactly one (throttled) error for 3 frames";

  sensor_msgs::CameraInfo no_k = makeInfo(good);
  no_k.K.fill(0.0);
  no_k.P.fill(0.0);
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(sendAndWait(good, no_k, 0.5));
  EXPECT_EQ(takeErrors("focal length"), 1);

  sensor_msgs::CameraInfo other_size = makeInfo(good);
  other_size.width = 640, other_size.height = 480;
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(sendAndWait(good, other_size, 0.5));
  EXPECT_EQ(takeErrors("differs from the image size"), 1);

  EXPECT_TRUE(sendAndWait(good, makeInfo(good), 10.0)) << "the tracker stopped answering after bad input";
}

TEST_F(BadInputTest, Bgr8Rgb8AndMono8AreAccepted) {
  for (const auto& e : {std::make_pair("bgr8", 3), std::make_pair("rgb8", 3), std::make_pair("mono8", 1)}) {
    const sensor_msgs::Image image = makeImage(e.first, e.second, 1);
    EXPECT_TRUE(sendAndWait(image, makeInfo(image), 10.0)) << "no answer to a " << e.first << " frame";
  }
  EXPECT_EQ(takeErrors("centerpose_track"), 0);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "bad_input_test_node");
  return RUN_ALL_TESTS();
}
