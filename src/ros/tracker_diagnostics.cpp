// Counters behind the TrackerNodelet's /diagnostics status: input and output
// rates, processing time, stamp-to-publish latency, dropped frames, model.
#include "centerpose_track/ros/tracker_diagnostics.h"

#include <algorithm>

namespace centerpose_track {

void TrackerDiagnostics::frameReceived() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++received_, ++total_received_;
}

void TrackerDiagnostics::frameDropped() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++dropped_, ++total_dropped_;
}

void TrackerDiagnostics::frameRejected() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++rejected_, ++total_rejected_;
}

void TrackerDiagnostics::framePublished(double processing_s, double latency_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++published_, ++total_published_;
  sum_processing_s_ += processing_s;
  max_processing_s_ = std::max(max_processing_s_, processing_s);
  sum_latency_s_ += latency_s;
  max_latency_s_ = std::max(max_latency_s_, latency_s);
}

void TrackerDiagnostics::setModelName(const std::string& name) {
  std::lock_guard<std::mutex> lock(mutex_);
  model_name_ = name;
}

void TrackerDiagnostics::produce(diagnostic_updater::DiagnosticStatusWrapper& status) {
  std::lock_guard<std::mutex> lock(mutex_);
  const ros::WallTime now = ros::WallTime::now();
  const double period_s = std::max((now - period_start_).toSec(), 1e-6);
  const double mean_processing_ms = published_ ? 1e3 * sum_processing_s_ / published_ : 0.0;
  const double mean_latency_ms = published_ ? 1e3 * sum_latency_s_ / published_ : 0.0;
  using diagnostic_msgs::DiagnosticStatus;
  if (received_ == 0)
    status.summary(DiagnosticStatus::OK, "idle (no input, or nobody subscribed)");
  else if (rejected_ > 0)
    status.summaryf(DiagnosticStatus::ERROR, "%ld of %ld frames rejected (bad input)", rejected_, received_);
  else if (dropped_ > 0)
    status.summaryf(DiagnosticStatus::WARN, "dropping frames: %ld of %ld (inference slower than input)", dropped_,
                    received_);
  else
    status.summary(DiagnosticStatus::OK, "tracking");
  status.add("model", model_name_);
  status.addf("input rate (Hz)", "%.2f", received_ / period_s);
  status.addf("output rate (Hz)", "%.2f", published_ / period_s);
  status.addf("processing time mean (ms)", "%.1f", mean_processing_ms);
  status.addf("processing time max (ms)", "%.1f", 1e3 * max_processing_s_);
  status.addf("latency stamp to publish mean (ms)", "%.1f", mean_latency_ms);
  status.addf("latency stamp to publish max (ms)", "%.1f", 1e3 * max_latency_s_);
  status.add("dropped frames (period)", dropped_);
  status.add("dropped frames (total)", total_dropped_);
  status.add("rejected frames (total)", total_rejected_);
  status.add("frames received (total)", total_received_);
  status.add("frames published (total)", total_published_);
  period_start_ = now;
  received_ = dropped_ = rejected_ = published_ = 0;
  sum_processing_s_ = max_processing_s_ = sum_latency_s_ = max_latency_s_ = 0.0;
}

}  // namespace centerpose_track
