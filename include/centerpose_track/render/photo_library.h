// Real photographs and fonts for the domain-randomised renders: surface photos
// (wood, stone, fabric, paper) for floors, tables and walls, scene photos for
// posters and prints, object cut-outs (with alpha) for pictures printed on box
// faces, and font files for the printed text. Read from a folder whose list file
// (photos.txt, one "<kind> <relative path>" a line, sorted) fixes the order, so a
// seed picks the same photo on any machine with the same set.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "centerpose_track/render/rng.h"

namespace cv {
namespace freetype {
class FreeType2;
}
}  // namespace cv

namespace centerpose_track {
namespace render {

enum class PhotoKind { kSurface = 0, kScene = 1, kObject = 2 };

class PhotoLibrary {
 public:
  // Reads folder/photos.txt. Unknown kinds and missing files are errors.
  static std::shared_ptr<PhotoLibrary> load(const std::string& folder, std::string* error);

  // In-memory photos (tests, tools): BGR for surfaces and scenes, BGRA for objects.
  void add(PhotoKind kind, const cv::Mat& image);
  void addFont(const std::string& path);

  size_t count(PhotoKind kind) const { return entries_[int(kind)].size(); }
  size_t fontCount() const { return fonts_.size(); }
  bool empty() const { return count(PhotoKind::kSurface) + count(PhotoKind::kScene) + count(PhotoKind::kObject) == 0; }

  // The photo (loaded on first use, then cached up to a bound). Empty on I/O errors.
  cv::Mat photo(PhotoKind kind, size_t index) const;
  // A random crop of a random photo of the kind, resized to size_px (BGR, or
  // BGRA for objects: the whole cut-out, aspect kept, on a transparent canvas).
  // Empty if the kind has no photos.
  cv::Mat sample(PhotoKind kind, cv::Size size_px, Rng& rng) const;

  // Text in font index (of fontCount()) with its baseline-left at origin, height_px
  // tall; false if the font cannot be used (the caller falls back to Hershey).
  bool putText(cv::Mat& image, const std::string& text, cv::Point origin, int height_px, const cv::Scalar& colour,
               size_t font) const;
  // Width of the text in pixels at height_px (0 if the font cannot be used).
  int textWidth(const std::string& text, int height_px, size_t font) const;

 private:
  struct Entry {
    std::string path;  // empty for in-memory photos
    cv::Mat image;     // in-memory photo
  };
  std::vector<Entry> entries_[3];
  std::vector<std::string> fonts_;
  mutable std::mutex mutex_;
  mutable std::map<std::pair<int, size_t>, cv::Mat> cache_;
  mutable std::map<size_t, cv::Ptr<cv::freetype::FreeType2>> font_cache_;
};

}  // namespace render
}  // namespace centerpose_track
