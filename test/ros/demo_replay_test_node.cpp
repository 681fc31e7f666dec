// rostest node beside a replay of the demo bag (scripts/make_demo_bag.sh)
// through the tracker: every frame answered (min_answered_fraction) (the .test queues the frames,
// so this does not rest on the machine's speed; the rate is in the demo summary),
// every output stamped with an image stamp, one track id per static object,
// pose error below stated bounds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <mutex>
#include <vector>

#include <ros/ros.h>
#include <sensor_msgs/Image.h>

#include "centerpose_track/TrackedCuboidArray.h"
#include "centerpose_track/ros/demo_evaluation.h"

namespace {

using centerpose_track::TrackedCuboidArray;

TEST(DemoReplayTest, TracksTheDemoBagAgainstItsGroundTruth) {
  ros::NodeHandle nh, pnh("~");
  std::string bag, image_topic, output_topic, gt_topic;
  double min_answered, min_matched, max_median_rel_translation, max_median_rotation_deg, idle_s;
  std::string model;
  pnh.param<std::string>("bag", bag, "");
  pnh.param<std::string>("model", model, "");
  pnh.param<std::string>("image_topic", image_topic, "/camera/image_raw");
  pnh.param<std::string>("output_topic", output_topic, "/centerpose_tracker/cuboids");
  pnh.param<std::string>("ground_truth_topic", gt_topic, "/ground_truth/cuboids");
  pnh.param("min_answered_fraction", min_answered, 0.95);
  pnh.param("min_matched_fraction", min_matched, 0.8);
  pnh.param("max_median_relative_translation_error", max_median_rel_translation, 0.1);
  pnh.param("max_median_rotation_error_deg", max_median_rotation_deg, 15.0);
  pnh.param("idle_timeout", idle_s, 5.0);
  // The accuracy checks the shipped model must pass; a check is left out only
  // where the .test file says so (and why).
  bool check_single_id = true;
  pnh.param("check_single_track_id", check_single_id, true);
  // Metric outputs (support_frame): the share of matched outputs that must be
  // metric from the support plane, and the median dimension error (0: unchecked).
  double min_support_plane_fraction = 0.0, max_median_dimension_error = 0.0;
  pnh.param("min_support_plane_fraction", min_support_plane_fraction, 0.0);
  pnh.param("max_median_dimension_error_rel", max_median_dimension_error, 0.0);
  // Boxes in the output frame stand on its floor: median |z - h/2| below this.
  double max_median_floor_gap_m = 0.01;
  pnh.param("max_median_floor_gap_m", max_median_floor_gap_m, max_median_floor_gap_m);
  if (!bag.empty() && !std::ifstream(bag).good())
    GTEST_SKIP() << "no demo bag at " << bag << ": run scripts/make_demo_bag.sh first (scripts/test.sh does)";
  if (!model.empty() && !std::ifstream(model).good())
    GTEST_SKIP() << "no shipped model at " << model << ": the demo replay needs the trained model";

  std::mutex mutex;
  centerpose_track::DemoEvaluation evaluation;
  ros::WallTime last_image, last_output;
  ros::Subscriber s1 = nh.subscribe<sensor_msgs::Image>(image_topic, 500, [&](const sensor_msgs::Image::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex);
    evaluation.addImage(m->header.stamp);
    last_image = ros::WallTime::now();
  });
  ros::Subscriber s2 = nh.subscribe<TrackedCuboidArray>(output_topic, 500, [&](const TrackedCuboidArray::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex);
    evaluation.addOutput(*m);
    last_output = ros::WallTime::now();
  });
  ros::Subscriber s3 = nh.subscribe<TrackedCuboidArray>(gt_topic, 500, [&](const TrackedCuboidArray::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex);
    evaluation.addGroundTruth(*m);
  });
  // Optional: the fixed-frame copy (output_frame) of metric poses. The boxes
  // stand on the world's floor (z = 0), so a metric box's centre is half its
  // height above it.
  std::string output_frame_topic;
  pnh.param<std::string>("output_frame_topic", output_frame_topic, "");
  std::vector<double> floor_gap_m;
  int output_frame_metric = 0, output_frame_boxes = 0;
  ros::Subscriber s4;
  if (!output_frame_topic.empty())
    s4 = nh.subscribe<TrackedCuboidArray>(output_frame_topic, 500, [&](const TrackedCuboidArray::ConstPtr& m) {
      std::lock_guard<std::mutex> lock(mutex);
      for (const auto& c : m->cuboids) {
        ++output_frame_boxes;
        if (!c.is_metric) continue;
        ++output_frame_metric;
        floor_gap_m.push_back(std::abs(c.pose.pose.position.z - 0.5 * c.metric_dimensions.y));
      }
    });
  ros::AsyncSpinner spinner(2);
  spinner.start();
  // Until the bag has played and the tracker has caught up: the images started,
  // then neither images nor outputs came for idle_s (a queued tracker answers
  // after the bag's end on a slow machine).
  const ros::WallTime start = ros::WallTime::now();
  for (;;) {
    ros::WallDuration(0.2).sleep();
    std::lock_guard<std::mutex> lock(mutex);
    const ros::WallTime last = std::max(last_image, last_output);
    if (last_image.isZero() ? (ros::WallTime::now() - start).toSec() > 60.0
                            : (ros::WallTime::now() - last).toSec() > idle_s)
      break;
  }
  spinner.stop();
  const centerpose_track::DemoSummary s = evaluation.summarise();
  std::printf("%s", s.toText().c_str());

  ASSERT_GT(s.images, 0) << "no images on " << image_topic;
  EXPECT_GE(s.frames_with_output, min_answered * s.images) << "frames answered: " << s.frames_with_output << "/" << s.images;
  EXPECT_EQ(s.outputs_matching_stamp, s.outputs) << "outputs not stamped with an image's stamp";
  ASSERT_GT(s.ground_truth_objects, 0) << "no ground truth on " << gt_topic;
  EXPECT_GE(s.matched, min_matched * s.ground_truth_objects) << "ground-truth objects matched";
  if (check_single_id) {
    for (const auto& kv : s.ids_per_object)
      EXPECT_EQ(kv.second.size(), 1u) << "static object " << kv.first << " changed its track id";
  }
  // Bounds: median translation error (prediction at the ground-truth height)
  // relative to the object's distance, and median rotation error.
  EXPECT_LT(s.median_relative_translation_error, max_median_rel_translation);
  if (max_median_rotation_deg > 0) {
    EXPECT_LT(s.median_rotation_error_deg, max_median_rotation_deg);
  }
  if (!output_frame_topic.empty()) {
    ASSERT_GT(output_frame_boxes, 0) << "nothing on " << output_frame_topic;
    EXPECT_EQ(output_frame_metric, output_frame_boxes) << "metric boxes in the output frame";
    std::sort(floor_gap_m.begin(), floor_gap_m.end());
    const double median_gap = floor_gap_m.empty() ? 1e9 : floor_gap_m[floor_gap_m.size() / 2];
    std::printf("output frame: %d boxes, median |z - h/2| %.4f m\n", output_frame_boxes, median_gap);
    EXPECT_LT(median_gap, max_median_floor_gap_m) << "metric boxes in the output frame do not stand on its floor";
  }
  if (min_support_plane_fraction > 0) {
    EXPECT_GE(s.matched_support_plane, min_support_plane_fraction * s.matched)
        << "matched outputs made metric by the support plane: " << s.matched_support_plane << "/" << s.matched;
  }
  if (max_median_dimension_error > 0) {
    EXPECT_GT(s.matched_metric, 0);
    EXPECT_LT(s.median_dimension_error_rel, max_median_dimension_error);
  }
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "demo_replay_test_node");
  return RUN_ALL_TESTS();
}
