// VideoInput (video_input.h): image lists and cv::VideoCapture behind one
// read() so that track_video treats every input alike.
#include "centerpose_track/io/video_input.h"

#include <algorithm>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

namespace centerpose_track {
namespace {

namespace fs = std::filesystem;
constexpr double kDefaultFrameRateHz = 30.0;

bool isImageFile(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  static const char* kImageExtensions[] = {".png", ".jpg", ".jpeg", ".pgm", ".ppm", ".pnm", ".bmp", ".tif", ".tiff",
                                           ".webp"};
  return std::any_of(std::begin(kImageExtensions), std::end(kImageExtensions), [&](const char* e) { return ext == e; });
}

// Containers FFmpeg reads as video. Anything else is refused: FFmpeg also
// "decodes" text files (its tty demuxer), which would run the tracker on text.
bool isVideoFile(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  static const char* kVideoExtensions[] = {".mp4", ".m4v", ".mov", ".avi", ".mkv", ".webm", ".mpeg", ".mpg",
                                           ".mpe",  ".ts",  ".mts", ".wmv", ".flv", ".ogv",  ".3gp",  ".mjpeg",
                                           ".mjpg", ".h264", ".264", ".hevc", ".gif"};
  return std::any_of(std::begin(kVideoExtensions), std::end(kVideoExtensions), [&](const char* e) { return ext == e; });
}

class ImageListInput : public VideoInput {
 public:
  ImageListInput(std::vector<std::string> files, double rate_hz) : files_(std::move(files)), rate_hz_(rate_hz) {}
  bool read(cv::Mat* frame, double* stamp_s) override {
    while (next_ < files_.size()) {
      const size_t i = next_++;
      *frame = cv::imread(files_[i], cv::IMREAD_UNCHANGED);
      if (frame->empty()) continue;  // not an image after all: skipped
      *stamp_s = i / rate_hz_;
      return true;
    }
    return false;
  }
  int frameCountHint() const override { return int(files_.size()); }
  double framesPerSecond() const override { return rate_hz_; }

 private:
  std::vector<std::string> files_;
  double rate_hz_;
  size_t next_ = 0;
};

class CaptureInput : public VideoInput {
 public:
  CaptureInput(cv::VideoCapture capture, double rate_hz) : capture_(std::move(capture)) {
    const double stored = capture_.get(cv::CAP_PROP_FPS);
    rate_hz_ = rate_hz > 0 ? rate_hz : (stored > 0 && stored < 1000 ? stored : kDefaultFrameRateHz);
    const double count = capture_.get(cv::CAP_PROP_FRAME_COUNT);
    count_ = count > 0 ? int(count) : -1;
  }
  bool read(cv::Mat* frame, double* stamp_s) override {
    if (!capture_.read(*frame) || frame->empty()) return false;
    *stamp_s = index_++ / rate_hz_;  // the frame index: container stamps can jump
    return true;
  }
  int frameCountHint() const override { return count_; }
  double framesPerSecond() const override { return rate_hz_; }

 private:
  cv::VideoCapture capture_;
  double rate_hz_ = kDefaultFrameRateHz;
  int count_ = -1;
  long long index_ = 0;
};

}  // namespace

std::vector<std::string> listImageFiles(const std::string& folder_or_glob) {
  std::vector<std::string> files;
  std::error_code ec;
  if (fs::is_directory(folder_or_glob, ec)) {
    for (const auto& entry : fs::directory_iterator(folder_or_glob, ec))
      if (entry.is_regular_file() && isImageFile(entry.path())) files.push_back(entry.path().string());
  } else {
    std::vector<cv::String> matches;
    try {
      cv::glob(folder_or_glob, matches, false);
    } catch (const cv::Exception&) {
      matches.clear();  // a folder part that does not exist
    }
    for (const auto& m : matches)
      if (isImageFile(m)) files.push_back(m);
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::unique_ptr<VideoInput> VideoInput::open(const std::string& path, double frame_rate_hz, std::string* error) {
  const double rate = frame_rate_hz > 0 ? frame_rate_hz : kDefaultFrameRateHz;
  std::error_code ec;
  const bool pattern = path.find_first_of("*?[") != std::string::npos;
  if (pattern || fs::is_directory(path, ec)) {
    std::vector<std::string> files = listImageFiles(path);
    if (files.empty()) {
      *error = (pattern ? "no image file matches " : "no image file in the folder ") + path;
      return nullptr;
    }
    return std::make_unique<ImageListInput>(std::move(files), rate);
  }
  if (!fs::exists(path, ec)) {
    *error = "no such file or folder: " + path;
    return nullptr;
  }
  if (isImageFile(path)) return std::make_unique<ImageListInput>(std::vector<std::string>{path}, rate);
  if (!isVideoFile(path)) {
    *error = path + " is neither an image nor a video file (by its extension: .mp4 .avi .mkv .mov .mpeg ..., "
                    ".png .jpg .pgm ...)";
    return nullptr;
  }
  cv::VideoCapture capture(path, cv::CAP_FFMPEG);
  if (!capture.isOpened()) capture.open(path, cv::CAP_ANY);
  if (!capture.isOpened()) {
    *error = "cannot decode " + path + " as a video (not a format OpenCV's FFmpeg reads, or not a video)";
    return nullptr;
  }
  return std::make_unique<CaptureInput>(std::move(capture), frame_rate_hz);
}

}  // namespace centerpose_track
