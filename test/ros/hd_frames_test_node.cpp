// rostest node: renders a scene at 1280 x 720, publishes its frames one at a
// time (each waits for its answer) with the renderer's CameraInfo, and checks
// that every answer from the third frame on holds a cuboid for each box of
// the scene, each near its true image position.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <cv_bridge/cv_bridge.h>
#include <image_transport/camera_common.h>
#include <image_transport/image_transport.h>
#include <ros/ros.h>

#include "centerpose_track/TrackedCuboidArray.h"
#include "centerpose_track/render/scene_renderer.h"
#include "test_frames.h"

namespace {

using centerpose_track::TrackedCuboidArray;
namespace render = centerpose_track::render;

sensor_msgs::CameraInfo cameraInfo(const centerpose_track::CameraIntrinsics& c, const std_msgs::Header& header) {
  sensor_msgs::CameraInfo info;
  info.header = header;
  info.width = c.width, info.height = c.height;
  info.distortion_model = "plumb_bob";
  info.D = {0, 0, 0, 0, 0};
  info.K = {c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1};
  info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  info.P = {c.fx, 0, c.cx, 0, 0, c.fy, c.cy, 0, 0, 0, 1, 0};
  return info;
}

TEST(HdFramesTest, CuboidsFromTheThirdFrameAt1280x720) {
  ros::NodeHandle nh, pnh("~");
  std::string image_topic, output_topic;
  pnh.param<std::string>("image_topic", image_topic, "/camera/image_raw");
  pnh.param<std::string>("output_topic", output_topic, "/centerpose_tracker/cuboids");

  render::RenderOptions o;
  o.width = 1280, o.height = 720;
  o.fov_deg = 50.0;
  o.num_frames = 8;
  o.num_objects = 2;
  o.motion_blur = o.sensor_noise = true;
  const render::SequenceRenderer renderer(o, 910008);  // test_resolution's scene
  const centerpose_track::CameraIntrinsics camera = render::SequenceRenderer::intrinsicsFor(o);

  std::vector<TrackedCuboidArray> received;
  ros::Subscriber sub = nh.subscribe<TrackedCuboidArray>(
      output_topic, 10, [&](const TrackedCuboidArray::ConstPtr& m) { received.push_back(*m); });
  image_transport::ImageTransport it(nh);
  image_transport::Publisher image_pub = it.advertise(image_topic, 1);
  ros::Publisher info_pub = nh.advertise<sensor_msgs::CameraInfo>(image_transport::getCameraInfoTopic(image_topic), 1);
  centerpose_track_test::waitUntilConnected(sub, image_pub, info_pub);
  ASSERT_GT(image_pub.getNumSubscribers(), 0u) << "tracker does not subscribe " << image_topic;
  ASSERT_GT(info_pub.getNumSubscribers(), 0u) << "tracker does not subscribe its camera_info";

  for (int k = 0; k < o.num_frames; ++k) {
    const render::RenderedFrame frame = renderer.render(k);
    std_msgs::Header header;
    header.stamp = ros::Time(1700000000.0 + k / 30.0);
    header.frame_id = "hd_optical_frame";
    info_pub.publish(cameraInfo(camera, header));
    image_pub.publish(*cv_bridge::CvImage(header, "bgr8", frame.image_bgr).toImageMsg());
    const ros::WallTime wait_until = ros::WallTime::now() + ros::WallDuration(20.0);
    while (int(received.size()) <= k && ros::WallTime::now() < wait_until) {
      ros::spinOnce();
      ros::WallDuration(0.01).sleep();
    }
    ASSERT_EQ(int(received.size()), k + 1) << "frame " << k << " not answered";
    const TrackedCuboidArray& answer = received.back();
    EXPECT_EQ(answer.header.stamp, header.stamp);
    if (k < 2) continue;  // a track is out from its confirm_hits-th (2nd) detection
    EXPECT_EQ(answer.cuboids.size(), frame.annotation.objects.size()) << "frame " << k;
    // Each cuboid's centre keypoint near a true box's (within a tenth of the width).
    for (const auto& cuboid : answer.cuboids) {
      double best = 1e9;
      for (const auto& object : frame.annotation.objects)
        best = std::min(best, std::hypot(cuboid.reprojected_keypoints_px[0] - object.keypoints_px[0].x(),
                                         cuboid.reprojected_keypoints_px[1] - object.keypoints_px[0].y()));
      EXPECT_LT(best, 0.1 * o.width) << "frame " << k << " track " << cuboid.track_id;
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "hd_frames_test_node");
  return RUN_ALL_TESTS();
}
