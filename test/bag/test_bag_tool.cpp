// sequence_to_bag (issue 3): a bag written from a tiny rendered sequence reads
// back with the right topics, counts, stamps, CameraInfo, tf and ground truth.
// rosbag reads and writes without a master, so this is a plain gtest.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>

#include <unistd.h>

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <tf2_msgs/TFMessage.h>

#include "centerpose_track/TrackedCuboidArray.h"
#include "centerpose_track/io/sequence.h"
#include "centerpose_track/render/scene_renderer.h"

using namespace centerpose_track;
namespace fs = std::filesystem;

TEST(BagToolTest, WrittenBagReadsBackWithTopicsStampsAndCameraInfo) {
  const fs::path root = fs::temp_directory_path() / ("cpt_bag_tool_" + std::to_string(::getpid()));
  fs::remove_all(root);
  render::RenderOptions o;
  o.width = 64;
  o.height = 48;
  o.num_frames = 5;
  o.num_objects = 2;
  o.distortion = {0.02, -0.01, 0.0, 0.0, 0.0};
  std::string error;
  ASSERT_TRUE(render::renderSequenceToFolder(o, 9, (root / "seq").string(), "seq", render::WriteOptions(), nullptr,
                                             &error))
      << error;
  Sequence seq;
  ASSERT_TRUE(loadSequence((root / "seq").string(), &seq, &error)) << error;

  const fs::path bag_path = root / "out.bag";
  const std::string command = std::string(CPT_SEQUENCE_TO_BAG) + " --sequence " + (root / "seq").string() +
                              " --output " + bag_path.string() + " --camera-ns /cam > /dev/null";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;

  rosbag::Bag bag(bag_path.string(), rosbag::bagmode::Read);
  std::map<std::string, int> counts;
  std::vector<ros::Time> image_stamps;
  rosbag::View view(bag);
  // Messages of one stamp may come in any topic order: find the frame by stamp.
  auto frameOf = [&seq](const ros::Time& stamp) -> const SequenceFrame& {
    const int i = int(std::lround((stamp.toSec() - 1700000000.0) * 30.0));
    EXPECT_GE(i, 0);
    EXPECT_LT(i, int(seq.frames.size()));
    return seq.frames[std::clamp(i, 0, int(seq.frames.size()) - 1)];
  };
  for (const rosbag::MessageInstance& m : view) {
    ++counts[m.getTopic()];
    if (auto img = m.instantiate<sensor_msgs::Image>()) {
      const int i = int(image_stamps.size());
      image_stamps.push_back(img->header.stamp);
      EXPECT_EQ(img->encoding, "bgr8");
      EXPECT_EQ(img->width, 64u);
      EXPECT_EQ(img->height, 48u);
      EXPECT_EQ(img->step, 64u * 3);
      EXPECT_EQ(img->data.size(), 64u * 48 * 3);
      EXPECT_EQ(img->header.frame_id, "camera_color_optical_frame");
      EXPECT_NEAR(img->header.stamp.toSec(), 1700000000.0 + i / 30.0, 1e-6);
      EXPECT_EQ(m.getTime(), img->header.stamp);
    } else if (auto info = m.instantiate<sensor_msgs::CameraInfo>()) {
      EXPECT_EQ(info->width, 64u);
      EXPECT_DOUBLE_EQ(info->K[0], seq.camera.fx);
      EXPECT_DOUBLE_EQ(info->K[2], seq.camera.cx);
      EXPECT_DOUBLE_EQ(info->K[4], seq.camera.fy);
      EXPECT_DOUBLE_EQ(info->K[5], seq.camera.cy);
      EXPECT_DOUBLE_EQ(info->K[8], 1.0);
      EXPECT_DOUBLE_EQ(info->P[0], seq.camera.fx);
      EXPECT_DOUBLE_EQ(info->P[6], seq.camera.cy);
      EXPECT_DOUBLE_EQ(info->P[10], 1.0);
      EXPECT_DOUBLE_EQ(info->R[0] + info->R[4] + info->R[8], 3.0);
      EXPECT_EQ(info->distortion_model, "plumb_bob");
      ASSERT_EQ(info->D.size(), 5u);
      EXPECT_DOUBLE_EQ(info->D[0], 0.02);
      EXPECT_DOUBLE_EQ(info->D[1], -0.01);
      EXPECT_EQ(info->header.stamp, m.getTime());
      EXPECT_EQ(info->header.frame_id, "camera_color_optical_frame");
    } else if (auto tf = m.instantiate<tf2_msgs::TFMessage>()) {
      ASSERT_EQ(tf->transforms.size(), 1u);
      const auto& T = tf->transforms[0];
      EXPECT_EQ(T.header.frame_id, "world");
      EXPECT_EQ(T.child_frame_id, "camera_color_optical_frame");
      const SequenceFrame& f = frameOf(T.header.stamp);
      EXPECT_NEAR(T.transform.translation.x, f.T_world_camera.translation().x(), 1e-9);
      EXPECT_NEAR(T.transform.translation.z, f.T_world_camera.translation().z(), 1e-9);
      const Eigen::Quaterniond q(f.T_world_camera.linear());
      EXPECT_NEAR(std::abs(q.w() * T.transform.rotation.w + q.x() * T.transform.rotation.x +
                           q.y() * T.transform.rotation.y + q.z() * T.transform.rotation.z),
                  1.0, 1e-9);
    } else if (auto gt = m.instantiate<TrackedCuboidArray>()) {
      const SequenceFrame& f = frameOf(gt->header.stamp);
      ASSERT_EQ(gt->cuboids.size(), f.objects.size());
      EXPECT_EQ(gt->header.stamp, m.getTime());
      for (size_t c = 0; c < gt->cuboids.size(); ++c) {
        const TrackedCuboid& cub = gt->cuboids[c];
        if (c > 0) {
          EXPECT_LT(gt->cuboids[c - 1].track_id, cub.track_id);
        }
        const FrameObject* fo = nullptr;
        for (const FrameObject& x : f.objects)
          if (x.id == cub.track_id) fo = &x;
        ASSERT_NE(fo, nullptr);
        const Eigen::Vector3d dims = seq.object(fo->id)->dimensions_m;
        EXPECT_TRUE(cub.is_metric);
        EXPECT_EQ(cub.state, TrackedCuboid::CONFIRMED);
        EXPECT_FLOAT_EQ(cub.score, 1.0f);
        EXPECT_EQ(cub.class_name, "box");
        EXPECT_DOUBLE_EQ(cub.scale_m, dims.y());
        EXPECT_DOUBLE_EQ(cub.dimensions.y, 1.0);
        EXPECT_NEAR(cub.dimensions.x, dims.x() / dims.y(), 1e-12);
        EXPECT_DOUBLE_EQ(cub.metric_dimensions.z, dims.z());
        EXPECT_NEAR(cub.pose.pose.position.z, fo->T_camera_object.translation().z(), 1e-9);
        EXPECT_NEAR(cub.keypoints_px[2], fo->keypoints_px[1].x(), 1e-3);
        EXPECT_NEAR(cub.box_px[3], fo->box_px[3], 1e-3);
      }
    }
  }
  bag.close();
  EXPECT_EQ(counts["/cam/image_raw"], 5);
  EXPECT_EQ(counts["/cam/camera_info"], 5);
  EXPECT_EQ(counts["/tf"], 5);
  EXPECT_EQ(counts["/ground_truth/cuboids"], 5);
  EXPECT_EQ(counts.size(), 4u);
  fs::remove_all(root);
}

// catkin_LIBRARIES brings gtest without its main.
int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
