// Rates, timings and drop counts of the TrackerNodelet, reported on
// /diagnostics through diagnostic_updater (one status per node).
#pragma once

#include <mutex>
#include <string>

#include <diagnostic_updater/diagnostic_updater.h>
#include <ros/time.h>

namespace centerpose_track {

class TrackerDiagnostics {
 public:
  // Thread-safe counters, called from the image callback and the worker.
  void frameReceived();
  void frameDropped();  // arrived while an inference was running
  void frameRejected(); // bad input (encoding, calibration, size)
  // One published result: processing time of the pipeline and latency from the
  // image stamp to the publish time (seconds).
  void framePublished(double processing_s, double latency_s);
  void setModelName(const std::string& name);

  // diagnostic_updater task: rates over the period since the last call.
  void produce(diagnostic_updater::DiagnosticStatusWrapper& status);

 private:
  std::mutex mutex_;
  std::string model_name_;
  ros::WallTime period_start_ = ros::WallTime::now();
  long received_ = 0, dropped_ = 0, rejected_ = 0, published_ = 0;  // this period
  long total_received_ = 0, total_dropped_ = 0, total_rejected_ = 0, total_published_ = 0;
  double sum_processing_s_ = 0.0, max_processing_s_ = 0.0;
  double sum_latency_s_ = 0.0, max_latency_s_ = 0.0;
};

}  // namespace centerpose_track
