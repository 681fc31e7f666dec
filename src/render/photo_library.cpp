// Photo library of the domain-randomised renders: the list file, lazy loading
// with a bounded cache (a sequence uses a handful of photos, a training run
// thousands), random crops, and FreeType text in the listed fonts.
#include "centerpose_track/render/photo_library.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/freetype.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace centerpose_track {
namespace render {
namespace {
// Photos are stored at most 1024 px on a side: 64 of them are ~150 MB.
constexpr size_t kMaxCachedPhotos = 64;
}  // namespace

std::shared_ptr<PhotoLibrary> PhotoLibrary::load(const std::string& folder, std::string* error) {
  namespace fs = std::filesystem;
  const fs::path list = fs::path(folder) / "photos.txt";
  std::ifstream in(list);
  if (!in) {
    if (error) *error = "cannot read " + list.string();
    return nullptr;
  }
  auto library = std::make_shared<PhotoLibrary>();
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::string kind, path;
    ss >> kind >> path;
    const fs::path full = fs::path(folder) / path;
    if (path.empty() || !fs::exists(full)) {
      if (error) *error = list.string() + ":" + std::to_string(line_no) + ": missing file '" + path + "'";
      return nullptr;
    }
    if (kind == "font") {
      library->fonts_.push_back(full.string());
      continue;
    }
    int k = kind == "surface" ? 0 : kind == "scene" ? 1 : kind == "object" ? 2 : -1;
    if (k < 0) {
      if (error) *error = list.string() + ":" + std::to_string(line_no) + ": unknown kind '" + kind + "'";
      return nullptr;
    }
    library->entries_[k].push_back({full.string(), cv::Mat()});
  }
  return library;
}

void PhotoLibrary::add(PhotoKind kind, const cv::Mat& image) { entries_[int(kind)].push_back({"", image}); }

void PhotoLibrary::addFont(const std::string& path) { fonts_.push_back(path); }

cv::Mat PhotoLibrary::photo(PhotoKind kind, size_t index) const {
  const Entry& e = entries_[int(kind)].at(index);
  if (e.path.empty()) return e.image;
  std::lock_guard<std::mutex> lock(mutex_);
  const auto key = std::make_pair(int(kind), index);
  auto it = cache_.find(key);
  if (it != cache_.end()) return it->second;
  cv::Mat image = cv::imread(e.path, kind == PhotoKind::kObject ? cv::IMREAD_UNCHANGED : cv::IMREAD_COLOR);
  if (kind == PhotoKind::kObject && !image.empty() && image.channels() != 4) {
    // A cut-out without alpha: opaque.
    cv::Mat bgr = image, bgra;
    if (bgr.channels() == 1) cv::cvtColor(bgr, bgr, cv::COLOR_GRAY2BGR);
    cv::cvtColor(bgr, bgra, cv::COLOR_BGR2BGRA);
    image = bgra;
  }
  if (cache_.size() >= kMaxCachedPhotos) cache_.clear();
  cache_[key] = image;
  return image;
}

cv::Mat PhotoLibrary::sample(PhotoKind kind, cv::Size size, Rng& rng) const {
  const size_t n = count(kind);
  if (n == 0 || size.width < 1 || size.height < 1) return cv::Mat();
  const cv::Mat src = photo(kind, size_t(rng.uniformInt(0, int(n) - 1)));
  // The draws below happen even if the photo failed to load: the stream stays aligned.
  const double zoom = rng.uniform(0.35, 1.0), fx = rng.uniform(), fy = rng.uniform();
  const bool mirror = rng.chance(0.5);
  if (src.empty()) return cv::Mat();
  cv::Mat out;
  if (kind == PhotoKind::kObject) {
    // The whole cut-out, centred, aspect kept.
    const double s = std::min(double(size.width) / src.cols, double(size.height) / src.rows);
    cv::Mat scaled;
    cv::resize(src, scaled, cv::Size(std::max(1, int(src.cols * s)), std::max(1, int(src.rows * s))), 0, 0,
               cv::INTER_AREA);
    out = cv::Mat(size, CV_8UC4, cv::Scalar(0, 0, 0, 0));
    scaled.copyTo(out(cv::Rect((size.width - scaled.cols) / 2, (size.height - scaled.rows) / 2, scaled.cols, scaled.rows)));
  } else {
    // The largest crop of the output's aspect, zoomed in, at a random place.
    const double aspect = double(size.width) / size.height;
    double cw = src.cols, ch = cw / aspect;
    if (ch > src.rows) {
      ch = src.rows;
      cw = ch * aspect;
    }
    cw = std::max(2.0, cw * zoom);
    ch = std::max(2.0, ch * zoom);
    const cv::Rect crop(int(fx * (src.cols - cw)), int(fy * (src.rows - ch)), int(cw), int(ch));
    cv::resize(src(crop & cv::Rect(0, 0, src.cols, src.rows)), out, size, 0, 0,
               cw > size.width ? cv::INTER_AREA : cv::INTER_LINEAR);
  }
  if (mirror) cv::flip(out, out, 1);
  return out;
}

namespace {
cv::Ptr<cv::freetype::FreeType2> openFont(const std::string& path) {
  try {
    cv::Ptr<cv::freetype::FreeType2> ft = cv::freetype::createFreeType2();
    ft->loadFontData(path, 0);
    return ft;
  } catch (const cv::Exception&) {
    return nullptr;
  }
}
}  // namespace

bool PhotoLibrary::putText(cv::Mat& image, const std::string& text, cv::Point origin, int height_px,
                           const cv::Scalar& colour, size_t font) const {
  if (font >= fonts_.size() || height_px < 2) return false;
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = font_cache_.find(font);
  if (it == font_cache_.end()) it = font_cache_.emplace(font, openFont(fonts_[font])).first;
  if (!it->second) return false;
  it->second->putText(image, text, origin, height_px, colour, -1, cv::LINE_AA, true);
  return true;
}

int PhotoLibrary::textWidth(const std::string& text, int height_px, size_t font) const {
  if (font >= fonts_.size() || height_px < 2) return 0;
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = font_cache_.find(font);
  if (it == font_cache_.end()) it = font_cache_.emplace(font, openFont(fonts_[font])).first;
  if (!it->second) return 0;
  int baseline = 0;
  return it->second->getTextSize(text, height_px, -1, &baseline).width;
}

}  // namespace render
}  // namespace centerpose_track
