// Frames from what a user has at hand: a video file (whatever OpenCV's FFmpeg
// backend decodes), a folder of images, or a glob. ROS-free (track_video).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace centerpose_track {

class VideoInput {
 public:
  // path: a folder (its image files, sorted by name), a pattern with * ? or [
  // (cv::glob, sorted), an image file (one frame) or a video file.
  // frame_rate_hz > 0 sets the stamps of image inputs (default 30) and
  // overrides a video's. nullptr and *error when nothing can be read.
  static std::unique_ptr<VideoInput> open(const std::string& path, double frame_rate_hz, std::string* error);
  virtual ~VideoInput() = default;
  // The next frame (8-bit, 1, 3 or 4 channels as stored) and its stamp in
  // seconds from the first frame; false at the end.
  virtual bool read(cv::Mat* frame, double* stamp_s) = 0;
  // Frames in the input if known (videos may not say), else -1.
  virtual int frameCountHint() const = 0;
  virtual double framesPerSecond() const = 0;
};

// The image files of a folder or a glob, sorted (what VideoInput reads).
std::vector<std::string> listImageFiles(const std::string& folder_or_glob);

}  // namespace centerpose_track
