// rostest node for the tracker's product surface: lazy subscription (no camera
// subscription while nobody listens and publish_tf is false), the fixed-frame
// copy of the poses, markers, debug image and /diagnostics, the time-jump reset.
#include <gtest/gtest.h>

#include <mutex>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <image_transport/camera_common.h>
#include <image_transport/image_transport.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Log.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <visualization_msgs/MarkerArray.h>

#include "centerpose_track/TrackedCuboidArray.h"
#include "test_frames.h"

namespace {

using centerpose_track::TrackedCuboidArray;
const char* kImageTopic = "/surface_camera/image_raw";
const char* kNs = "/centerpose_tracker/";

sensor_msgs::Image makeImage(const ros::Time& stamp) {
  sensor_msgs::Image image = centerpose_track_test::makeTestImage("surface_optical_frame", 160, 120);
  image.header.stamp = stamp;
  return image;
}

sensor_msgs::CameraInfo makeInfo(const sensor_msgs::Image& image) {
  return centerpose_track_test::makeTestInfo(image, 150.0);
}

template <typename Pred>
bool spinUntil(Pred pred, double timeout_s) {
  const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (ros::WallTime::now() < until) {
    ros::spinOnce();
    if (pred()) return true;
    ros::WallDuration(0.02).sleep();
  }
  return pred();
}

TEST(SurfaceTest, SubscribesToTheCameraOnlyWhileSomeoneListens) {
  ros::NodeHandle nh;
  image_transport::ImageTransport it(nh);
  image_transport::CameraPublisher pub = it.advertiseCamera(kImageTopic, 1);
  ros::WallDuration(2.0).sleep();  // the tracker is up (it is launched before this test)
  ros::spinOnce();
  EXPECT_EQ(pub.getNumSubscribers(), 0u) << "subscribed although nobody listens (publish_tf is false)";
  {
    ros::Subscriber sub = nh.subscribe<visualization_msgs::MarkerArray>(
        std::string(kNs) + "markers", 1, [&](const visualization_msgs::MarkerArray::ConstPtr&) {});
    EXPECT_TRUE(spinUntil([&] { return pub.getNumSubscribers() > 0; }, 10.0)) << "no subscription for ~markers";
  }
  EXPECT_TRUE(spinUntil([&] { return pub.getNumSubscribers() == 0; }, 10.0)) << "still subscribed after unsubscribe";
}

TEST(SurfaceTest, PublishesEveryOutputStampedLikeTheImage) {
  ros::NodeHandle nh;
  // The fixed frame of ~cuboids_output_frame (Debian has no static_transform_publisher).
  tf2_ros::StaticTransformBroadcaster static_tf;
  geometry_msgs::TransformStamped T_world_camera;
  T_world_camera.header.stamp = ros::Time::now();
  T_world_camera.header.frame_id = "surface_world";
  T_world_camera.child_frame_id = "surface_optical_frame";
  T_world_camera.transform.translation.x = 1.0;
  T_world_camera.transform.rotation.w = 1.0;
  static_tf.sendTransform(T_world_camera);
  std::mutex m;
  std::vector<ros::Time> cuboids, world, markers, debug;
  bool diagnostics = false;
  std::vector<std::string> infos;
  auto sub_c = nh.subscribe<TrackedCuboidArray>(std::string(kNs) + "cuboids", 10, [&](const TrackedCuboidArray::ConstPtr& a) {
    cuboids.push_back(a->header.stamp);
  });
  auto sub_w = nh.subscribe<TrackedCuboidArray>(std::string(kNs) + "cuboids_output_frame", 10,
                                                [&](const TrackedCuboidArray::ConstPtr& a) {
                                                  if (a->header.frame_id == "surface_world") world.push_back(a->header.stamp);
                                                });
  auto sub_m = nh.subscribe<visualization_msgs::MarkerArray>(std::string(kNs) + "markers", 10,
                                                             [&](const visualization_msgs::MarkerArray::ConstPtr& a) {
                                                               if (!a->markers.empty()) markers.push_back(a->markers[0].header.stamp);
                                                             });
  auto sub_d = nh.subscribe<sensor_msgs::Image>(std::string(kNs) + "debug_image", 10,
                                                [&](const sensor_msgs::Image::ConstPtr& a) { debug.push_back(a->header.stamp); });
  auto sub_diag = nh.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics", 10,
                                                                 [&](const diagnostic_msgs::DiagnosticArray::ConstPtr& a) {
                                                                   for (const auto& s : a->status)
                                                                     for (const auto& kv : s.values)
                                                                       diagnostics = diagnostics || kv.key == "dropped frames (total)";
                                                                 });
  auto sub_log = nh.subscribe<rosgraph_msgs::Log>("/rosout", 50, [&](const rosgraph_msgs::Log::ConstPtr& l) {
    if (l->msg.find("time jumped back") != std::string::npos) infos.push_back(l->msg);
  });
  // Image and CameraInfo on their own publishers, waited for link by link
  // (test_frames.h): a CameraPublisher counts only the larger of the two.
  image_transport::ImageTransport it(nh);
  image_transport::Publisher image_pub = it.advertise(kImageTopic, 1);
  ros::Publisher info_pub = nh.advertise<sensor_msgs::CameraInfo>(image_transport::getCameraInfoTopic(kImageTopic), 1);
  centerpose_track_test::waitUntilConnected(sub_d, image_pub, info_pub);
  ASSERT_GT(sub_d.getNumPublishers(), 0u);
  ASSERT_GT(image_pub.getNumSubscribers(), 0u);
  ASSERT_GT(info_pub.getNumSubscribers(), 0u);
  const auto publish = [&](const sensor_msgs::Image& image) {
    info_pub.publish(makeInfo(image));
    image_pub.publish(image);
  };
  // The other outputs' links (their publishers exist from the start).
  ASSERT_TRUE(spinUntil([&] {
    return sub_c.getNumPublishers() > 0 && sub_w.getNumPublishers() > 0 && sub_m.getNumPublishers() > 0;
  }, 20.0));

  std::vector<ros::Time> sent;
  for (int i = 0; i < 4; ++i) {
    const ros::Time stamp = ros::Time::now() + ros::Duration(0.01 * i);  // tf is static: any stamp works
    const sensor_msgs::Image image = makeImage(stamp);
    publish(image);
    sent.push_back(stamp);
    spinUntil([&] { return cuboids.size() == sent.size() && world.size() == sent.size(); }, 5.0);
  }
  EXPECT_EQ(cuboids, sent);
  EXPECT_EQ(world, sent) << "~cuboids_output_frame missing or in the wrong frame";
  EXPECT_TRUE(spinUntil([&] { return markers.size() >= sent.size() && debug.size() >= sent.size(); }, 5.0));
  EXPECT_EQ(markers, sent);
  EXPECT_EQ(debug, sent);
  EXPECT_TRUE(spinUntil([&] { return diagnostics; }, 5.0)) << "no tracker status on /diagnostics";

  // Time jumps back: one info message, and the output goes on.
  const sensor_msgs::Image old = makeImage(sent.front() - ros::Duration(10.0));
  publish(old);
  EXPECT_TRUE(spinUntil([&] { return cuboids.size() == sent.size() + 1; }, 5.0));
  EXPECT_TRUE(spinUntil([&] { return infos.size() == 1; }, 3.0));
  EXPECT_EQ(infos.size(), 1u);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "surface_test_node");
  return RUN_ALL_TESTS();
}
