// Camera effects on the rendered image (issue 3): distortion by remap, motion
// blur by a line kernel, exposure gain, vignetting and sensor noise.
#include "centerpose_track/render/camera_effects.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace centerpose_track {
namespace render {

void makeDistortionMaps(const CameraIntrinsics& camera, cv::Mat* map_x, cv::Mat* map_y) {
  // Each distorted pixel undistorts to a normalised ray; K maps it into the pinhole image.
  std::vector<cv::Point2f> distorted;
  distorted.reserve(size_t(camera.width) * camera.height);
  for (int v = 0; v < camera.height; ++v)
    for (int u = 0; u < camera.width; ++u) distorted.emplace_back(float(u), float(v));
  std::vector<cv::Point2f> undistorted;
  cv::undistortPoints(distorted, undistorted, cv::Mat(camera.K()), camera.distortionCoeffs(), cv::noArray(),
                      cv::Mat(camera.K()));
  map_x->create(camera.height, camera.width, CV_32F);
  map_y->create(camera.height, camera.width, CV_32F);
  for (int v = 0, i = 0; v < camera.height; ++v)
    for (int u = 0; u < camera.width; ++u, ++i) {
      map_x->at<float>(v, u) = undistorted[i].x;
      map_y->at<float>(v, u) = undistorted[i].y;
    }
}

void applyMotionBlur(cv::Mat& image_bgr, double dx, double dy) {
  double length = std::hypot(dx, dy);
  if (length < 0.75) return;
  // A close-up's centre can sit near the camera plane, where its image motion
  // explodes (a 10^5 px kernel was asked for once): cap the streak at a share
  // of the frame, past anything a camera's shutter gives in the normal scenes.
  const double max_length = kMaxMotionBlurFraction * std::max(image_bgr.cols, image_bgr.rows);
  if (length > max_length) {
    dx *= max_length / length;
    dy *= max_length / length;
    length = max_length;
  }
  const int size = 2 * int(std::ceil(0.5 * length)) + 1;
  cv::Mat kernel = cv::Mat::zeros(size, size, CV_32F);
  const cv::Point2d c(size / 2, size / 2), h(0.5 * dx, 0.5 * dy);  // centre pixel, half the motion
  // Anti-aliased line with 3 fractional bits (1/8 pixel).
  const cv::Point2d a = (c - h) * 8.0, b = (c + h) * 8.0;
  cv::line(kernel, cv::Point(int(std::lround(a.x)), int(std::lround(a.y))),
           cv::Point(int(std::lround(b.x)), int(std::lround(b.y))), cv::Scalar(1.0), 1, cv::LINE_AA, 3);
  const double sum = cv::sum(kernel)[0];
  if (sum <= 0) return;
  kernel /= sum;
  cv::filter2D(image_bgr, image_bgr, -1, kernel, cv::Point(-1, -1), 0, cv::BORDER_REFLECT);
}

cv::Mat makeVignette(cv::Size size, double strength) {
  cv::Mat v(size, CV_32F);
  const double cx = 0.5 * (size.width - 1), cy = 0.5 * (size.height - 1);
  const double r2_max = cx * cx + cy * cy;
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      v.at<float>(y, x) = float(1.0 - strength * ((x - cx) * (x - cx) + (y - cy) * (y - cy)) / r2_max);
  return v;
}

void applyExposureAndNoise(cv::Mat& image, double gain, const cv::Mat& vignette, double read_sigma, double shot_sigma,
                           uint64_t noise_seed) {
  const bool noisy = read_sigma > 0 || shot_sigma > 0;
  cv::Mat noise;
  if (noisy) {
    noise.create(image.rows, image.cols * 3, CV_32F);
    cv::RNG rng(noise_seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
  }
  for (int y = 0; y < image.rows; ++y) {
    uchar* row = image.ptr<uchar>(y);
    const float* vig = vignette.empty() ? nullptr : vignette.ptr<float>(y);
    const float* n = noisy ? noise.ptr<float>(y) : nullptr;
    for (int x = 0; x < image.cols; ++x) {
      const float g = float(gain) * (vig ? vig[x] : 1.0f);
      for (int c = 0; c < 3; ++c) {
        float value = row[3 * x + c] * g;
        if (n) value += n[3 * x + c] * float(read_sigma + shot_sigma * std::sqrt(std::max(0.0f, value) / 255.0f));
        row[3 * x + c] = cv::saturate_cast<uchar>(value);
      }
    }
  }
}

}  // namespace render
}  // namespace centerpose_track
