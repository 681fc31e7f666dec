// demo_report: watches a replay (scripts/demo.sh) and leaves what a person looks
// at under an output folder: the tracker's overlay frames and a strip of them
// (PNG), and summary.txt (frames, rate, latency, pose error against the bag's
// ground truth, via DemoEvaluation). Exits when the images stop.
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include <sys/stat.h>

#include <cv_bridge/cv_bridge.h>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>

#include "centerpose_track/TrackedCuboidArray.h"
#include "centerpose_track/ros/demo_evaluation.h"

namespace {

using centerpose_track::TrackedCuboidArray;

struct Options {
  std::string output_dir = "output/demo";
  std::string image_topic = "/camera/image_raw";
  std::string tracker = "/centerpose_tracker";
  std::string ground_truth_topic = "/ground_truth/cuboids";
  double idle_timeout_s = 5.0;  // after the last image
  double max_wait_s = 120.0;    // for the first image
  int strip_frames = 6;
};

void usage() {
  std::printf(
      "usage: demo_report [--output DIR] [--image TOPIC] [--tracker NS] [--ground-truth TOPIC]\n"
      "                   [--idle-timeout S] [--max-wait S]\n"
      "Writes DIR/frames/*.jpg (overlay), DIR/strip.png and DIR/summary.txt.\n");
}

class Report {
 public:
  explicit Report(const Options& o) : o_(o) {
    ::mkdir(o_.output_dir.c_str(), 0755);
    ::mkdir((o_.output_dir + "/frames").c_str(), 0755);
    ros::NodeHandle nh;
    subs_.push_back(nh.subscribe(o_.image_topic, 10, &Report::imageCb, this));
    subs_.push_back(nh.subscribe(o_.tracker + "/cuboids", 50, &Report::outputCb, this));
    subs_.push_back(nh.subscribe(o_.tracker + "/debug_image", 5, &Report::debugCb, this));
    subs_.push_back(nh.subscribe(o_.ground_truth_topic, 50, &Report::groundTruthCb, this));
    subs_.push_back(nh.subscribe("/diagnostics", 10, &Report::diagnosticsCb, this));
  }

  bool finished() {
    std::lock_guard<std::mutex> lock(mutex_);
    const ros::WallTime now = ros::WallTime::now();
    if (last_image_.isZero()) return (now - start_).toSec() > o_.max_wait_s;
    return (now - last_image_).toSec() > o_.idle_timeout_s;
  }

  int write() {
    std::lock_guard<std::mutex> lock(mutex_);
    const centerpose_track::DemoSummary s = evaluation_.summarise();
    std::ostringstream text;
    text << s.toText() << "overlay_frames_written: " << frames_written_ << "\n";
    if (latency_count_)
      text << "latency_image_to_output_wall_ms: mean " << 1e3 * latency_sum_s_ / latency_count_ << ", max "
           << 1e3 * latency_max_s_ << "\n";
    for (const auto& kv : diagnostics_) text << "diagnostics " << kv.first << ": " << kv.second << "\n";
    std::ofstream(o_.output_dir + "/summary.txt") << text.str();
    std::printf("%s", text.str().c_str());
    writeStrip();
    return s.images > 0 ? 0 : 1;
  }

 private:
  void imageCb(const sensor_msgs::Image::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    evaluation_.addImage(m->header.stamp);
    last_image_ = ros::WallTime::now();
    image_received_[m->header.stamp] = last_image_;
  }
  void outputCb(const TrackedCuboidArray::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    evaluation_.addOutput(*m);
    // Wall-clock latency image -> output as seen here (sim time stands still
    // between bag messages, so stamp differences say nothing).
    const auto it = image_received_.find(m->header.stamp);
    if (it != image_received_.end()) {
      const double latency_s = (ros::WallTime::now() - it->second).toSec();
      latency_sum_s_ += latency_s;
      latency_max_s_ = std::max(latency_max_s_, latency_s);
      ++latency_count_;
    }
  }
  void groundTruthCb(const TrackedCuboidArray::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    evaluation_.addGroundTruth(*m);
  }
  void debugCb(const sensor_msgs::Image::ConstPtr& m) {
    cv_bridge::CvImageConstPtr image;
    try {
      image = cv_bridge::toCvShare(m, "bgr8");
    } catch (const cv_bridge::Exception& e) {
      ROS_ERROR_THROTTLE(5.0, "demo_report: bad debug image: %s", e.what());
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    char name[64];
    std::snprintf(name, sizeof(name), "/frames/%06d.jpg", frames_written_++);
    cv::imwrite(o_.output_dir + name, image->image);
  }
  void diagnosticsCb(const diagnostic_msgs::DiagnosticArray::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& status : m->status) {
      if (status.name.find("tracker") == std::string::npos) continue;
      // Timings of the last period that published something; totals always.
      bool busy = false;
      for (const auto& kv : status.values) busy = busy || (kv.key == "output rate (Hz)" && std::stod(kv.value) > 0);
      for (const auto& kv : status.values) {
        const bool total = kv.key.find("total") != std::string::npos;
        const bool timing = kv.key.find("processing") != std::string::npos || kv.key.find("latency") != std::string::npos;
        if (total || kv.key == "model" || (busy && timing)) diagnostics_[kv.key] = kv.value;
      }
    }
  }
  // Evenly spaced overlay frames, tiled in rows of three at 1/2 size.
  void writeStrip() {
    if (frames_written_ == 0) return;
    const int n = std::min(o_.strip_frames, frames_written_);
    std::vector<cv::Mat> tiles;
    for (int i = 0; i < n; ++i) {
      char name[64];
      std::snprintf(name, sizeof(name), "/frames/%06d.jpg", (n == 1 ? 0 : i * (frames_written_ - 1) / (n - 1)));
      cv::Mat f = cv::imread(o_.output_dir + name), small;
      if (f.empty()) continue;
      cv::resize(f, small, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
      tiles.push_back(small);
    }
    if (tiles.empty()) return;
    std::vector<cv::Mat> rows;
    for (size_t i = 0; i < tiles.size(); i += 3) {
      std::vector<cv::Mat> row(tiles.begin() + i, tiles.begin() + std::min(tiles.size(), i + 3));
      while (row.size() < 3 && tiles.size() > 3) row.push_back(cv::Mat::zeros(tiles[0].size(), tiles[0].type()));
      cv::Mat r;
      cv::hconcat(row, r);
      rows.push_back(r);
    }
    cv::Mat strip;
    cv::vconcat(rows, strip);
    cv::imwrite(o_.output_dir + "/strip.png", strip);
  }

  Options o_;
  std::vector<ros::Subscriber> subs_;
  std::mutex mutex_;
  centerpose_track::DemoEvaluation evaluation_;
  std::map<std::string, std::string> diagnostics_;
  ros::WallTime start_ = ros::WallTime::now(), last_image_;
  int frames_written_ = 0;
  std::map<ros::Time, ros::WallTime> image_received_;
  double latency_sum_s_ = 0.0, latency_max_s_ = 0.0;
  int latency_count_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "demo_report");
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) { usage(); std::exit(2); }
      return argv[++i];
    };
    if (a == "--output") o.output_dir = next();
    else if (a == "--image") o.image_topic = next();
    else if (a == "--tracker") o.tracker = next();
    else if (a == "--ground-truth") o.ground_truth_topic = next();
    else if (a == "--idle-timeout") o.idle_timeout_s = std::stod(next());
    else if (a == "--max-wait") o.max_wait_s = std::stod(next());
    else { usage(); return a == "--help" || a == "-h" ? 0 : 2; }
  }
  Report report(o);
  ros::AsyncSpinner spinner(2);
  spinner.start();
  while (ros::ok() && !report.finished()) ros::WallDuration(0.2).sleep();
  spinner.stop();
  return report.write();
}
