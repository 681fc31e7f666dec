// What a phone camera adds to the ideal render (issue 3): lens distortion,
// optics blur, motion blur along the image motion, auto-exposure drift,
// vignetting and sensor noise.
#pragma once

#include <opencv2/core.hpp>

#include "centerpose_track/core/camera.h"

namespace centerpose_track {
namespace render {

// Maps for cv::remap that turn an undistorted (pinhole) image into the image of
// the distorted camera: for every output pixel, where it is in the pinhole image.
void makeDistortionMaps(const CameraIntrinsics& camera, cv::Mat* map_x, cv::Mat* map_y);

// Longest motion streak, as a share of the image's larger side.
constexpr double kMaxMotionBlurFraction = 0.05;

// Linear motion blur of length_px along direction (dx, dy), kernel normalised;
// the length is capped at kMaxMotionBlurFraction of the image's larger side.
void applyMotionBlur(cv::Mat& image_bgr, double dx_px, double dy_px);

// Multiplies by gain * vignette (CV_32F, same size) and adds Gaussian noise of
// read_sigma + shot_sigma * sqrt(I / 255) grey levels (no noise if both are 0).
void applyExposureAndNoise(cv::Mat& image_bgr, double gain, const cv::Mat& vignette, double read_sigma,
                           double shot_sigma, uint64_t noise_seed);

// 1 at the centre, 1 - strength at the corners, quadratic in the radius.
cv::Mat makeVignette(cv::Size size, double strength);

}  // namespace render
}  // namespace centerpose_track
