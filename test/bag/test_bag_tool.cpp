// sequence_to_bag (issue 3): a bag written from a tiny rendered sequence reads
// back with the right topics, counts, stamps, CameraInfo, tf and ground truth;
// in jpeg/png mode the images are CompressedImage that decode to the frames.
// rosbag reads and writes without a master, so this is a plain gtest.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/core.hpp>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <tf2_msgs/TFMessage.h>

#include "centerpose_track/TrackedCuboidArray.h"
#include "centerpose_track/io/sequence.h"
#include "centerpose_track/render/scene_renderer.h"

using namespace centerpose_track;
namespace fs = std::filesystem;

namespace {

// Renders a 64x48, 5-frame, 2-box sequence into `root`/seq (seed, distortion),
// loads it into `seq` and runs sequence_to_bag with `extra_args` into
// `root`/out.bag. False (with a test failure) if any step fails.
bool writeTinyBag(const fs::path& root, int seed, const std::vector<double>& distortion,
                  const std::string& extra_args, Sequence* seq) {
  fs::remove_all(root);
  render::RenderOptions o;
  o.width = 64;
  o.height = 48;
  o.num_frames = 5;
  o.num_objects = 2;
  o.distortion = distortion;
  std::string error;
  const bool rendered = render::renderSequenceToFolder(o, seed, (root / "seq").string(), "seq",
                                                       render::WriteOptions(), nullptr, &error);
  EXPECT_TRUE(rendered) << error;
  if (!rendered) return false;
  const bool loaded = loadSequence((root / "seq").string(), seq, &error);
  EXPECT_TRUE(loaded) << error;
  if (!loaded) return false;
  const std::string command = std::string(CPT_SEQUENCE_TO_BAG) + " --sequence " + (root / "seq").string() +
                              " --output " + (root / "out.bag").string() + " --camera-ns /cam " + extra_args +
                              " > /dev/null";
  const int rc = std::system(command.c_str());
  EXPECT_EQ(rc, 0) << command;
  return rc == 0;
}

}  // namespace

TEST(BagToolTest, WrittenBagReadsBackWithTopicsStampsAndCameraInfo) {
  const fs::path root = fs::temp_directory_path() / ("cpt_bag_tool_" + std::to_string(::getpid()));
  Sequence seq;
  ASSERT_TRUE(writeTinyBag(root, 9, {0.02, -0.01, 0.0, 0.0, 0.0}, "--image-format raw", &seq));
  const fs::path bag_path = root / "out.bag";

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

namespace {

struct CompressedReadBack {
  std::map<std::string, int> counts;
  std::vector<sensor_msgs::CompressedImage> images;  // in bag order
  std::vector<ros::Time> bag_times;
};

// writeTinyBag (seed 11, no distortion) with `extra_args`, then the
// CompressedImage messages read back.
CompressedReadBack writeAndRead(const fs::path& root, const std::string& extra_args, Sequence* seq) {
  CompressedReadBack out;
  if (!writeTinyBag(root, 11, {}, extra_args, seq)) return out;
  rosbag::Bag bag((root / "out.bag").string(), rosbag::bagmode::Read);
  for (const rosbag::MessageInstance& m : rosbag::View(bag)) {
    ++out.counts[m.getTopic()];
    if (auto img = m.instantiate<sensor_msgs::CompressedImage>()) {
      out.images.push_back(*img);
      out.bag_times.push_back(m.getTime());
    }
  }
  bag.close();
  return out;
}

cv::Mat decode(const sensor_msgs::CompressedImage& m) {
  return cv::imdecode(cv::Mat(1, int(m.data.size()), CV_8UC1, const_cast<uint8_t*>(m.data.data())), cv::IMREAD_COLOR);
}

}  // namespace

// Default format: JPEG on <ns>/image_raw/compressed, compressed_image_transport's
// format string, the frames' stamps, and images close to the rendered frames.
TEST(BagToolTest, DefaultJpegBagHoldsCompressedImagesThatDecodeToTheFrames) {
  const fs::path root = fs::temp_directory_path() / ("cpt_bag_tool_jpeg_" + std::to_string(::getpid()));
  Sequence seq;
  const CompressedReadBack r = writeAndRead(root, "", &seq);
  ASSERT_EQ(seq.frames.size(), 5u);
  EXPECT_EQ(r.counts.count("/cam/image_raw"), 0u) << "raw images written in jpeg mode";
  EXPECT_EQ(r.counts.at("/cam/image_raw/compressed"), 5);
  EXPECT_EQ(r.counts.at("/cam/camera_info"), 5);
  EXPECT_EQ(r.counts.at("/tf"), 5);
  EXPECT_EQ(r.counts.at("/ground_truth/cuboids"), 5);
  EXPECT_EQ(r.counts.size(), 4u);
  ASSERT_EQ(r.images.size(), 5u);
  for (size_t i = 0; i < r.images.size(); ++i) {
    const sensor_msgs::CompressedImage& m = r.images[i];
    EXPECT_EQ(m.format, "bgr8; jpeg compressed bgr8");
    EXPECT_EQ(m.header.frame_id, "camera_color_optical_frame");
    EXPECT_NEAR(m.header.stamp.toSec(), 1700000000.0 + i / 30.0, 1e-6);
    EXPECT_EQ(r.bag_times[i], m.header.stamp);
    EXPECT_EQ(m.header.seq, uint32_t(seq.frames[i].index));
    ASSERT_GE(m.data.size(), 2u);
    EXPECT_EQ(m.data[0], 0xFF);  // JPEG SOI marker
    EXPECT_EQ(m.data[1], 0xD8);
    const cv::Mat decoded = decode(m);
    ASSERT_FALSE(decoded.empty()) << "frame " << i << " does not decode";
    EXPECT_EQ(decoded.cols, 64);
    EXPECT_EQ(decoded.rows, 48);
    EXPECT_EQ(decoded.type(), CV_8UC3);
    const cv::Mat source = cv::imread((root / "seq" / seq.frames[i].image).string(), cv::IMREAD_COLOR);
    ASSERT_EQ(source.size(), decoded.size());
    // Quality 90: lossy, but every channel within a few grey levels on average.
    const cv::Scalar mean_abs = cv::mean(cv::abs(cv::Mat_<cv::Vec3s>(source) - cv::Mat_<cv::Vec3s>(decoded)));
    for (int c = 0; c < 3; ++c) EXPECT_LT(mean_abs[c], 6.0) << "frame " << i << " channel " << c;
  }
  fs::remove_all(root);
}

// PNG is lossless: the decoded image equals the rendered frame bit for bit.
TEST(BagToolTest, PngBagDecodesToTheExactFrames) {
  const fs::path root = fs::temp_directory_path() / ("cpt_bag_tool_png_" + std::to_string(::getpid()));
  Sequence seq;
  const CompressedReadBack r = writeAndRead(root, "--image-format png", &seq);
  EXPECT_EQ(r.counts.at("/cam/image_raw/compressed"), 5);
  ASSERT_EQ(r.images.size(), 5u);
  for (size_t i = 0; i < r.images.size(); ++i) {
    EXPECT_EQ(r.images[i].format, "bgr8; png compressed bgr8");
    const cv::Mat decoded = decode(r.images[i]);
    const cv::Mat source = cv::imread((root / "seq" / seq.frames[i].image).string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(decoded.empty());
    ASSERT_EQ(decoded.size(), source.size());
    EXPECT_EQ(cv::norm(source, decoded, cv::NORM_INF), 0.0) << "frame " << i;
  }
  fs::remove_all(root);
}

// A lower JPEG quality gives smaller images (the option reaches the encoder).
TEST(BagToolTest, JpegQualityOptionChangesTheEncodedSize) {
  const fs::path root = fs::temp_directory_path() / ("cpt_bag_tool_q_" + std::to_string(::getpid()));
  Sequence seq;
  auto totalBytes = [](const CompressedReadBack& r) {
    size_t bytes = 0;
    for (const auto& m : r.images) bytes += m.data.size();
    return bytes;
  };
  const size_t low = totalBytes(writeAndRead(root, "--jpeg-quality 20", &seq));
  const size_t high = totalBytes(writeAndRead(root, "--image-format jpeg --jpeg-quality 98", &seq));
  EXPECT_GT(low, 0u);
  EXPECT_LT(low, high);
  fs::remove_all(root);
}

// Unknown formats and out-of-range qualities are refused (exit 2), no bag written.
TEST(BagToolTest, RefusesUnknownImageFormatAndBadQuality) {
  const fs::path root = fs::temp_directory_path() / ("cpt_bag_tool_bad_" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root);
  for (const std::string args : {"--image-format webp", "--jpeg-quality 0", "--jpeg-quality 101"}) {
    const fs::path bag_path = root / "bad.bag";
    const std::string command = std::string(CPT_SEQUENCE_TO_BAG) + " --sequence " + root.string() + " --output " +
                                bag_path.string() + " " + args + " 2> /dev/null";
    const int status = std::system(command.c_str());
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 2) << command;
    EXPECT_FALSE(fs::exists(bag_path)) << command;
  }
  fs::remove_all(root);
}

// catkin_LIBRARIES brings gtest without its main.
int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
