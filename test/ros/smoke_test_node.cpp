// rostest node: publishes one calibrated Image + CameraInfo pair at a time and
// checks that the tracker answers each with an array stamped like the image.
#include <gtest/gtest.h>

#include <image_transport/camera_common.h>
#include <image_transport/image_transport.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include "centerpose_track/TrackedCuboidArray.h"
#include "test_frames.h"

namespace {

sensor_msgs::Image makeImage(const ros::Time& stamp) {
  sensor_msgs::Image image = centerpose_track_test::makeTestImage("smoke_optical_frame", 320, 240);
  image.header.stamp = stamp;
  return image;
}

sensor_msgs::CameraInfo makeInfo(const sensor_msgs::Image& image) {
  return centerpose_track_test::makeTestInfo(image, 300.0);
}

}  // namespace

TEST(SmokeTest, OutputCarriesImageStampAndFrame) {
  ros::NodeHandle nh, pnh("~");
  std::string image_topic, output_topic;
  pnh.param<std::string>("image_topic", image_topic, "/camera/image_raw");
  pnh.param<std::string>("output_topic", output_topic, "/centerpose_tracker/cuboids");

  std::vector<centerpose_track::TrackedCuboidArray> received;
  ros::Subscriber sub = nh.subscribe<centerpose_track::TrackedCuboidArray>(
      output_topic, 10, [&](const centerpose_track::TrackedCuboidArray::ConstPtr& m) { received.push_back(*m); });
  // Image and CameraInfo on their own publishers, so that the test waits for
  // both links: a CameraPublisher counts the larger of the two, and a first
  // CameraInfo sent before its link was up left that frame unpaired (4 of 5).
  image_transport::ImageTransport it(nh);
  image_transport::Publisher image_pub = it.advertise(image_topic, 1);
  ros::Publisher info_pub = nh.advertise<sensor_msgs::CameraInfo>(image_transport::getCameraInfoTopic(image_topic), 1);

  centerpose_track_test::waitUntilConnected(sub, image_pub, info_pub);
  ASSERT_GT(sub.getNumPublishers(), 0u) << "tracker does not publish " << output_topic;
  ASSERT_GT(image_pub.getNumSubscribers(), 0u) << "tracker does not subscribe " << image_topic;
  ASSERT_GT(info_pub.getNumSubscribers(), 0u) << "tracker does not subscribe its camera_info";

  std::vector<ros::Time> sent;
  for (int i = 0; i < 5; ++i) {
    const ros::Time stamp(1700000000 + i, 250000000);
    const sensor_msgs::Image image = makeImage(stamp);
    info_pub.publish(makeInfo(image));
    image_pub.publish(image);
    sent.push_back(stamp);
    // One frame at a time: the tracker keeps only the newest frame (queue 1).
    const ros::WallTime wait_until = ros::WallTime::now() + ros::WallDuration(10.0);
    while (received.size() < sent.size() && ros::WallTime::now() < wait_until) {
      ros::spinOnce();
      ros::WallDuration(0.01).sleep();
    }
  }
  ASSERT_EQ(received.size(), sent.size());
  for (size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(received[i].header.stamp, sent[i]);
    EXPECT_EQ(received[i].header.frame_id, "smoke_optical_frame");
  }
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "smoke_test_node");
  return RUN_ALL_TESTS();
}
