// TrackerNodelet: the ROS surface over the ROS-free Pipeline. Shape of
// image_proc's nodelets: onInit -> connectCb (lazy subscription) -> imageCb; the
// callback only fills a mailbox of ~queue_size frames (1 by default: the newest
// frame wins), a worker thread runs one inference at a time, and frames pushed
// out of a full mailbox are dropped and counted.
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <utility>

#include <cv_bridge/cv_bridge.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <image_geometry/pinhole_camera_model.h>
#include <image_transport/image_transport.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>

#include "centerpose_track/core/pipeline.h"
#include "centerpose_track/ros/conversions.h"
#include "centerpose_track/ros/node_params.h"
#include "centerpose_track/ros/tracker_diagnostics.h"
#include "centerpose_track/ros/tracker_outputs.h"

namespace centerpose_track {

class TrackerNodelet : public nodelet::Nodelet {
 public:
  ~TrackerNodelet() override {
    {
      std::lock_guard<std::mutex> lock(mailbox_mutex_);
      stop_ = true;
    }
    mailbox_cv_.notify_all();
    if (worker_.joinable()) worker_.join();
  }

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    std::string error;
    if (!loadNodeParams(pnh, &params_, &error)) fail("bad parameter: " + error);
    pipeline_ = Pipeline::create(params_.pipeline, &error);
    if (!pipeline_) fail("cannot load the model: " + error);
    NODELET_INFO("centerpose_track: model '%s' (%s, input %dx%d, %s), category '%s', %s poses, flip test %s",
                 pipeline_->modelName().c_str(), params_.pipeline.model_path.c_str(), pipeline_->inputPx().width,
                 pipeline_->inputPx().height, pipeline_->usesSparseHeads() ? "front graph + sparse heads" : "whole graph",
                 params_.category.c_str(),
                 !params_.support_frame.empty() ? ("metric (support plane of '" + params_.support_frame + "')").c_str()
                 : params_.object_height_m > 0  ? "metric (object height)"
                                                : "up-to-scale",
                 flipTestName(params_.pipeline.flip_test));

    diagnostics_.setModelName(pipeline_->modelName());
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("centerpose_track/" + pipeline_->modelName());
    updater_->add("tracker", &diagnostics_, &TrackerDiagnostics::produce);
    diagnostics_timer_ = nh.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) {
      updater_->force_update();
    });

    it_ = std::make_shared<image_transport::ImageTransport>(nh);
    worker_ = std::thread(&TrackerNodelet::workerLoop, this);
    std::lock_guard<std::mutex> lock(connect_mutex_);
    outputs_ = std::make_unique<TrackerOutputs>(pnh, params_, [this] { connectCb(); });
    if (params_.publish_tf) subscribe();  // tf has no subscriber count: always on
  }

  [[noreturn]] void fail(const std::string& message) {
    NODELET_FATAL("centerpose_track: %s", message.c_str());
    throw std::runtime_error("centerpose_track: " + message);  // the manager reports the failed load
  }

  // Lazy: the camera is subscribed only while someone needs the results.
  void connectCb() {
    std::lock_guard<std::mutex> lock(connect_mutex_);
    if (!outputs_) return;  // still in onInit
    if (!outputs_->anyoneListening())
      sub_camera_.shutdown();
    else if (!sub_camera_)
      subscribe();
  }

  void subscribe() {
    image_transport::TransportHints hints(params_.image_transport, ros::TransportHints(), getPrivateNodeHandle());
    sub_camera_ = it_->subscribeCamera("image", uint32_t(params_.queue_size), &TrackerNodelet::imageCb, this, hints);
  }

  void imageCb(const sensor_msgs::ImageConstPtr& image, const sensor_msgs::CameraInfoConstPtr& info) {
    diagnostics_.frameReceived();
    std::lock_guard<std::mutex> lock(mailbox_mutex_);
    // The worker is busy and the mailbox full: the oldest waiting frame goes.
    if (int(pending_.size()) >= params_.queue_size) {
      pending_.pop_front();
      diagnostics_.frameDropped();
    }
    pending_.emplace_back(image, info);
    mailbox_cv_.notify_one();
  }

  void workerLoop() {
    for (;;) {
      sensor_msgs::ImageConstPtr image;
      sensor_msgs::CameraInfoConstPtr info;
      {
        std::unique_lock<std::mutex> lock(mailbox_mutex_);
        mailbox_cv_.wait(lock, [this] { return stop_ || !pending_.empty(); });
        if (stop_) return;
        image = std::move(pending_.front().first), info = std::move(pending_.front().second);
        pending_.pop_front();
      }
      try {
        processFrame(image, info);
      } catch (const std::exception& e) {
        logInputError(std::string("frame failed: ") + e.what());
      }
    }
  }

  void processFrame(const sensor_msgs::ImageConstPtr& image, const sensor_msgs::CameraInfoConstPtr& info) {
    const std::string bad = checkInput(*image, *info, params_.input_is_rectified);
    if (!bad.empty()) {
      diagnostics_.frameRejected();
      return logInputError(bad);
    }
    if (params_.reset_on_time_jump && !last_stamp_.isZero() && image->header.stamp < last_stamp_) {
      NODELET_INFO("centerpose_track: time jumped back %.3f s (bag loop?): tracks reset",
                   (last_stamp_ - image->header.stamp).toSec());
      pipeline_->reset();
      outputs_->onTimeJump();
    }
    last_stamp_ = image->header.stamp;

    const ros::WallTime start = ros::WallTime::now();
    const cv_bridge::CvImageConstPtr bgr = cv_bridge::toCvShare(image, "bgr8");
    camera_model_.fromCameraInfo(info);
    const CameraIntrinsics camera = intrinsicsFromCameraModel(camera_model_, params_.input_is_rectified);
    const std::vector<Track>& tracks = pipeline_->process(bgr->image, camera);
    outputs_->publish(image->header, tracks, camera, bgr->image, pipeline_->modelName());
    diagnostics_.framePublished((ros::WallTime::now() - start).toSec(),
                                (ros::Time::now() - image->header.stamp).toSec());
  }

  // One error per kind of bad input, repeated at most every 5 s.
  void logInputError(const std::string& message) {
    const ros::WallTime now = ros::WallTime::now();
    auto it = last_logged_.find(message);
    if (it != last_logged_.end() && (now - it->second).toSec() < 5.0) return;
    last_logged_[message] = now;
    NODELET_ERROR("centerpose_track: input rejected: %s", message.c_str());
  }

  NodeParams params_;
  std::unique_ptr<Pipeline> pipeline_;
  std::unique_ptr<TrackerOutputs> outputs_;
  std::shared_ptr<image_transport::ImageTransport> it_;
  image_transport::CameraSubscriber sub_camera_;
  std::mutex connect_mutex_;
  image_geometry::PinholeCameraModel camera_model_;
  TrackerDiagnostics diagnostics_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  ros::WallTimer diagnostics_timer_;
  ros::Time last_stamp_;
  std::map<std::string, ros::WallTime> last_logged_;

  // Mailbox between imageCb and the worker, oldest frame first.
  std::mutex mailbox_mutex_;
  std::condition_variable mailbox_cv_;
  std::deque<std::pair<sensor_msgs::ImageConstPtr, sensor_msgs::CameraInfoConstPtr>> pending_;
  bool stop_ = false;
  std::thread worker_;
};

}  // namespace centerpose_track

PLUGINLIB_EXPORT_CLASS(centerpose_track::TrackerNodelet, nodelet::Nodelet)
