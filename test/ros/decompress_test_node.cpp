// rostest node beside launch/decompress.launch (DecompressNodelet): a published
// CompressedImage (PNG, JPEG, mono PNG) comes back as a bgr8 Image with the same
// header and size; undecodable data is dropped; the input is subscribed lazily.
#include <gtest/gtest.h>

#include <functional>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <ros/ros.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>

namespace {

// Spins until `done` or the wall-clock timeout; returns `done()`.
bool spinUntil(const std::function<bool()>& done, double timeout_s) {
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (!done() && ros::ok() && ros::WallTime::now() < end) {
    ros::spinOnce();
    ros::WallDuration(0.01).sleep();
  }
  return done();
}

bool topicAdvertised(const std::string& topic) {
  ros::master::V_TopicInfo topics;
  ros::master::getTopics(topics);
  for (const auto& t : topics)
    if (t.name == topic) return true;
  return false;
}

// A gradient with a rectangle, so that a wrong size or channel order shows.
cv::Mat testImage(int width, int height) {
  cv::Mat bgr(height, width, CV_8UC3);
  for (int r = 0; r < height; ++r)
    for (int c = 0; c < width; ++c) bgr.at<cv::Vec3b>(r, c) = cv::Vec3b(uchar(c * 255 / width), uchar(r * 255 / height), 40);
  cv::rectangle(bgr, cv::Rect(width / 4, height / 4, width / 3, height / 3), cv::Scalar(0, 0, 255), cv::FILLED);
  return bgr;
}

sensor_msgs::CompressedImage compressed(const cv::Mat& image, const std::string& ext, double stamp_s,
                                        const std::string& format) {
  sensor_msgs::CompressedImage m;
  m.header.stamp = ros::Time(stamp_s);
  m.header.frame_id = "decompress_optical_frame";
  m.format = format;
  cv::imencode(ext, image, m.data);
  return m;
}

cv::Mat toMat(const sensor_msgs::Image& m) {
  return cv::Mat(int(m.height), int(m.width), CV_8UC3, const_cast<uint8_t*>(m.data.data()), m.step).clone();
}

TEST(DecompressTest, DecodesCompressedImagesLazilyWithTheSameHeader) {
  ros::NodeHandle nh, pnh("~");
  std::string camera;
  pnh.param<std::string>("camera", camera, "/decompress_camera");
  const std::string in_topic = camera + "/image_raw/compressed", out_topic = camera + "/image_raw";
  ros::Publisher pub = nh.advertise<sensor_msgs::CompressedImage>(in_topic, 10);

  // 1. Lazy: with nobody on the output, the nodelet does not subscribe to the input.
  ASSERT_TRUE(spinUntil([&] { return topicAdvertised(out_topic); }, 30.0)) << out_topic << " never advertised";
  spinUntil([] { return false; }, 1.0);
  EXPECT_EQ(pub.getNumSubscribers(), 0u) << "subscribed to " << in_topic << " with no output subscriber";

  std::vector<sensor_msgs::Image> received;
  ros::Subscriber sub = nh.subscribe<sensor_msgs::Image>(
      out_topic, 10, [&](const sensor_msgs::Image::ConstPtr& m) { received.push_back(*m); });
  ASSERT_TRUE(spinUntil([&] { return pub.getNumSubscribers() > 0; }, 20.0)) << "no subscription to " << in_topic;

  // 2. Garbage first (dropped), then PNG, JPEG and a mono PNG.
  const cv::Mat png_image = testImage(64, 48), jpeg_image = testImage(320, 240);
  cv::Mat mono;
  cv::cvtColor(testImage(40, 30), mono, cv::COLOR_BGR2GRAY);
  sensor_msgs::CompressedImage garbage = compressed(png_image, ".png", 100.0, "bgr8; png compressed bgr8");
  garbage.data.assign(500, 0x5A);
  pub.publish(garbage);
  pub.publish(compressed(png_image, ".png", 101.0, "bgr8; png compressed bgr8"));
  pub.publish(compressed(jpeg_image, ".jpg", 102.0, "bgr8; jpeg compressed bgr8"));
  pub.publish(compressed(mono, ".png", 103.0, "mono8; png compressed mono8"));
  ASSERT_TRUE(spinUntil([&] { return received.size() >= 3; }, 20.0)) << "received " << received.size() << " of 3";
  spinUntil([] { return false; }, 0.5);  // nothing more (the garbage) may arrive
  ASSERT_EQ(received.size(), 3u);

  const double stamps_s[3] = {101.0, 102.0, 103.0};
  const cv::Size sizes[3] = {png_image.size(), jpeg_image.size(), mono.size()};
  for (int i = 0; i < 3; ++i) {
    const sensor_msgs::Image& m = received[i];
    EXPECT_EQ(m.header.stamp, ros::Time(stamps_s[i])) << i;
    EXPECT_EQ(m.header.frame_id, "decompress_optical_frame");
    EXPECT_EQ(m.encoding, "bgr8");
    EXPECT_EQ(int(m.width), sizes[i].width) << i;
    EXPECT_EQ(int(m.height), sizes[i].height) << i;
    EXPECT_GE(m.step, m.width * 3);
    ASSERT_EQ(m.data.size(), size_t(m.step) * m.height) << i;
  }
  // PNG is lossless: the same pixels in the same channel order.
  EXPECT_EQ(cv::norm(toMat(received[0]), png_image, cv::NORM_INF), 0.0);
  // JPEG: close on average (lossy).
  EXPECT_LT(cv::norm(toMat(received[1]), jpeg_image, cv::NORM_L1) / jpeg_image.total() / 3, 4.0);
  // Mono comes out as three equal channels.
  cv::Mat mono_out;
  cv::cvtColor(toMat(received[2]), mono_out, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::norm(mono_out, mono, cv::NORM_INF), 0.0);

  // 3. Lazy again: the last output subscriber leaving drops the input subscription.
  sub.shutdown();
  EXPECT_TRUE(spinUntil([&] { return pub.getNumSubscribers() == 0; }, 20.0))
      << "still subscribed to " << in_topic << " after the output lost its subscribers";
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "decompress_test_node");
  return RUN_ALL_TESTS();
}
