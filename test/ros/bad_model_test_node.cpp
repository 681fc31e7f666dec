// rostest node: loading the TrackerNodelet (through nodelet::Loader, as the
// tracker_node executable does) fails, with one fatal message naming the file,
// when the model is missing or does not match its description, or naming the
// parameter when flip_test or queue_size has no such value; good models (square
// or not) load.
#include <gtest/gtest.h>

#include <mutex>
#include <string>
#include <vector>

#include <nodelet/loader.h>
#include <ros/console.h>
#include <ros/package.h>
#include <ros/ros.h>

namespace {

// Collects this process's log lines of level >= ERROR.
class ErrorCollector : public ros::console::LogAppender {
 public:
  void log(ros::console::Level level, const char* str, const char*, const char*, int) override {
    if (level < ros::console::levels::Error) return;
    std::lock_guard<std::mutex> lock(mutex);
    lines.emplace_back(str);
  }
  std::vector<std::string> take() {
    std::lock_guard<std::mutex> lock(mutex);
    std::vector<std::string> out;
    out.swap(lines);
    return out;
  }
  std::mutex mutex;
  std::vector<std::string> lines;
};

ErrorCollector collector;

// Loads a tracker named `name` with the given files; returns the load result.
bool loadTracker(nodelet::Loader* loader, const std::string& name, const std::string& model,
                 const std::string& description) {
  ros::NodeHandle pnh(name);
  pnh.setParam("model", model);
  pnh.setParam("model_description", description);
  pnh.setParam("publish_tf", false);
  return loader->load(name, "centerpose_track/TrackerNodelet", nodelet::M_string(), nodelet::V_string());
}

bool anyLineContains(const std::vector<std::string>& lines, const std::string& text) {
  for (const std::string& l : lines)
    if (l.find(text) != std::string::npos) return true;
  return false;
}

const std::string kData = ros::package::getPath("centerpose_track") + "/test/data/";

}  // namespace

TEST(BadModelTest, MissingModelFailsTheLoadNamingTheFile) {
  nodelet::Loader loader(false);
  collector.take();
  const std::string missing = "/nonexistent_dir/no_such_model.onnx";
  EXPECT_FALSE(loadTracker(&loader, "/missing_model_tracker", missing, kData + "tiny_cpt.yaml"));
  const std::vector<std::string> errors = collector.take();
  EXPECT_TRUE(anyLineContains(errors, missing)) << "no error names " << missing;
  EXPECT_TRUE(loader.listLoadedNodelets().empty());
}

TEST(BadModelTest, ModelNotMatchingItsDescriptionFailsTheLoad) {
  nodelet::Loader loader(false);
  collector.take();
  // tiny_cp is a plain CenterPose graph (one input); tiny_cpt.yaml expects four.
  EXPECT_FALSE(loadTracker(&loader, "/mismatched_model_tracker", kData + "tiny_cp.onnx", kData + "tiny_cpt.yaml"));
  const std::vector<std::string> errors = collector.take();
  EXPECT_TRUE(anyLineContains(errors, "tiny_cp")) << "no error names the model file";
  EXPECT_TRUE(anyLineContains(errors, "cannot load the model"));
}

TEST(BadModelTest, MatchingModelLoads) {
  nodelet::Loader loader(false);
  EXPECT_TRUE(loadTracker(&loader, "/good_model_tracker", kData + "tiny_cpt.onnx", kData + "tiny_cpt.yaml"));
  EXPECT_EQ(loader.listLoadedNodelets().size(), 1u);
  loader.clear();
}

TEST(BadModelTest, ABadFlipTestValueFailsTheLoadNamingTheParameter) {
  nodelet::Loader loader(false);
  collector.take();
  ros::NodeHandle("/bad_flip_tracker").setParam("flip_test", "sideways");
  EXPECT_FALSE(loadTracker(&loader, "/bad_flip_tracker", kData + "tiny_cpt.onnx", kData + "tiny_cpt.yaml"));
  const std::vector<std::string> errors = collector.take();
  EXPECT_TRUE(anyLineContains(errors, "flip_test must be off, average or alternate, not 'sideways'"))
      << "no error names the parameter and its value";
  EXPECT_TRUE(loader.listLoadedNodelets().empty());
}

TEST(BadModelTest, AQueueSizeBelowOneFailsTheLoadNamingTheParameter) {
  nodelet::Loader loader(false);
  collector.take();
  ros::NodeHandle("/bad_queue_tracker").setParam("queue_size", 0);
  EXPECT_FALSE(loadTracker(&loader, "/bad_queue_tracker", kData + "tiny_cpt.onnx", kData + "tiny_cpt.yaml"));
  EXPECT_TRUE(anyLineContains(collector.take(), "queue_size must be >= 1")) << "no error names the parameter";
  EXPECT_TRUE(loader.listLoadedNodelets().empty());
}

TEST(BadModelTest, ACoreConstantOutOfItsRangeFailsTheLoadNamingIt) {
  nodelet::Loader loader(false);
  collector.take();
  ros::NodeHandle("/bad_core_tracker").setParam("core/process_noise_px2", -0.032);
  EXPECT_FALSE(loadTracker(&loader, "/bad_core_tracker", kData + "tiny_cpt.onnx", kData + "tiny_cpt.yaml"));
  EXPECT_TRUE(anyLineContains(collector.take(), "process_noise_px2 and velocity_variance_px2 must be finite and > 0"))
      << "no error names the parameter";
  EXPECT_TRUE(loader.listLoadedNodelets().empty());
}

// A non-square model (input_width / input_height in its description) loads too.
TEST(BadModelTest, ANonSquareModelLoads) {
  nodelet::Loader loader(false);
  EXPECT_TRUE(
      loadTracker(&loader, "/wide_model_tracker", kData + "tiny_cpt_wide.onnx", kData + "tiny_cpt_wide.yaml"));
  EXPECT_EQ(loader.listLoadedNodelets().size(), 1u);
  loader.clear();
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "bad_model_test_node");
  ros::console::register_appender(&collector);
  ros::AsyncSpinner spinner(1);
  spinner.start();
  const int result = RUN_ALL_TESTS();
  ros::console::deregister_appender(&collector);
  return result;
}
