// rostest node of support_fallback.test: with support_frame missing from tf,
// a tracker with object_height_m publishes metric boxes from that height and
// one without publishes them up to scale; both say why on /rosout.
#include <gtest/gtest.h>

#include <fstream>
#include <mutex>

#include <rosgraph_msgs/Log.h>
#include <ros/ros.h>

#include "centerpose_track/TrackedCuboidArray.h"

namespace {

using centerpose_track::TrackedCuboid;
using centerpose_track::TrackedCuboidArray;

TEST(SupportFallbackTest, MissingSupportFrameFallsBackAndSaysSo) {
  ros::NodeHandle nh, pnh("~");
  std::string bag;
  pnh.param<std::string>("bag", bag, "");
  if (!bag.empty() && !std::ifstream(bag).good())
    GTEST_SKIP() << "no demo bag at " << bag << ": run scripts/make_demo_bag.sh first (scripts/test.sh does)";
  std::mutex mutex;
  int height_boxes = 0, height_ok = 0, none_boxes = 0, none_ok = 0, warnings = 0, height_said = 0, none_said = 0;
  std::string warning_text;
  ros::Subscriber a = nh.subscribe<TrackedCuboidArray>(
      "/tracker_height/cuboids", 100, [&](const TrackedCuboidArray::ConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        for (const TrackedCuboid& c : m->cuboids) {
          ++height_boxes;
          height_ok += c.is_metric && c.scale_source == TrackedCuboid::SCALE_OBJECT_HEIGHT &&
                       std::abs(c.scale_m - 0.25) < 1e-9 && std::abs(c.metric_dimensions.y - 0.25 * c.dimensions.y) < 1e-6;
        }
      });
  ros::Subscriber b = nh.subscribe<TrackedCuboidArray>(
      "/tracker_none/cuboids", 100, [&](const TrackedCuboidArray::ConstPtr& m) {
        std::lock_guard<std::mutex> lock(mutex);
        for (const TrackedCuboid& c : m->cuboids) {
          ++none_boxes;
          none_ok += !c.is_metric && c.scale_source == TrackedCuboid::SCALE_NONE && c.scale_m == 0.0;
        }
      });
  ros::Subscriber log = nh.subscribe<rosgraph_msgs::Log>("/rosout", 100, [&](const rosgraph_msgs::Log::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex);
    if (m->level == rosgraph_msgs::Log::WARN && m->msg.find("support_frame 'no_such_frame' not in tf") != std::string::npos) {
      ++warnings;
      warning_text = m->msg;
      height_said += m->msg.find("else object_height_m") != std::string::npos;
      none_said += m->msg.find("else stay up to scale") != std::string::npos;
    }
  });
  ros::AsyncSpinner spinner(2);
  spinner.start();
  // The bag plays 6 s of its images at half speed: wait until both trackers
  // have published a good number of boxes.
  const ros::WallTime start = ros::WallTime::now();
  while ((ros::WallTime::now() - start).toSec() < 90.0) {
    ros::WallDuration(0.5).sleep();
    std::lock_guard<std::mutex> lock(mutex);
    if (height_boxes >= 40 && none_boxes >= 40 && height_said >= 1 && none_said >= 1) break;
  }
  spinner.stop();
  std::lock_guard<std::mutex> lock(mutex);
  std::printf("boxes: %d with the height (%d as expected), %d without (%d as expected); warnings %d: %s\n",
              height_boxes, height_ok, none_boxes, none_ok, warnings, warning_text.c_str());
  EXPECT_GE(height_boxes, 40);
  EXPECT_GE(none_boxes, 40);
  EXPECT_EQ(height_ok, height_boxes);
  EXPECT_EQ(none_ok, none_boxes);
  // Each tracker says why (per tracker, though both share one manager), naming
  // the missing frame and its own fallback.
  EXPECT_GE(height_said, 1);
  EXPECT_GE(none_said, 1);
  // Throttled: a few per tracker over the replay, not one per frame.
  EXPECT_LT(warnings, height_boxes / 4);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "support_fallback_test_node");
  return RUN_ALL_TESTS();
}
