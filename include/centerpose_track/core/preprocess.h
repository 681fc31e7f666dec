// Network input preparation, SPEC section 1: letterbox the frame into the network
// input (core/letterbox.h), then x = (pixel / 255 - mean) / std per channel in the
// model's channel order, as a 1 x 3 x H x W CV_32F blob (NCHW).
#pragma once

#include <array>
#include <string>

#include <opencv2/core.hpp>

#include "centerpose_track/core/letterbox.h"

namespace centerpose_track {

struct ModelDescription;

// Converts a frame of a ROS image encoding to 8-bit BGR (cv::cvtColor). Accepts
// "bgr8" (shared, no copy), "rgb8", "mono8", "bgra8", "rgba8". Returns false and
// says why for any other encoding or a Mat whose type does not match it.
bool convertToBgr8(const cv::Mat& image, const std::string& encoding, cv::Mat* image_bgr, std::string* error);

class Preprocessor {
 public:
  Preprocessor() = default;
  // input_px: network input width x height; mean / std per network input channel;
  // rgb: channel 0 of the blob is red.
  Preprocessor(cv::Size input_px, int output_stride, const std::array<double, 3>& mean,
               const std::array<double, 3>& std, bool rgb = false);
  explicit Preprocessor(const ModelDescription& description);

  // Letterboxes and normalises an 8-bit BGR frame (CV_8UC3) into blob(), reusing
  // the buffers of the previous call. Throws std::invalid_argument on another type.
  // The returned blob is valid until the next call.
  const cv::Mat& run(const cv::Mat& image_bgr);
  // The same into a caller's blob (allocated on first use, 1 x 3 x H x W CV_32F).
  void run(const cv::Mat& image_bgr, cv::Mat* blob);

  const cv::Mat& blob() const { return blob_; }
  // The letterbox of the last frame (or of any frame size).
  const Letterbox& letterbox() const { return letterbox_; }
  Letterbox letterboxFor(int image_width, int image_height) const {
    return Letterbox(image_width, image_height, input_px_, output_stride_);
  }
  cv::Size inputPx() const { return input_px_; }
  // The blob value of a black pixel (the letterbox border), per blob channel.
  float borderValue(int channel) const { return offset_[channel]; }

 private:
  cv::Size input_px_{0, 0};
  int output_stride_ = 4;
  bool rgb_ = false;
  std::array<float, 3> gain_{{1.f, 1.f, 1.f}};    // 1 / (255 std), per blob channel
  std::array<float, 3> offset_{{0.f, 0.f, 0.f}};  // -mean / std, per blob channel
  Letterbox letterbox_;
  cv::Mat warped_;  // H x W CV_8UC3, reused
  std::array<cv::Mat, 2> pyramid_;  // pyrDown levels of large frames, reused
  cv::Mat blob_;
};

}  // namespace centerpose_track
