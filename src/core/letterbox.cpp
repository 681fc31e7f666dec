// Letterbox similarity transform, SPEC section 1: centre (W/2, H/2) to the input
// centre, scaled as large as fits (for a square input: the long side max(W, H)
// to the input side).
#include "centerpose_track/core/letterbox.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

namespace centerpose_track {

Letterbox::Letterbox(int image_width, int image_height, cv::Size input_px, int output_stride)
    : image_width_(image_width), image_height_(image_height), input_px_(input_px), output_stride_(output_stride) {
  scale_ = std::min(double(input_px.width) / image_width, double(input_px.height) / image_height);
  // input = scale * (image - c) + input/2, with c = (W/2, H/2).
  shift_ = Eigen::Vector2d(0.5 * input_px.width - scale_ * 0.5 * image_width,
                           0.5 * input_px.height - scale_ * 0.5 * image_height);
}

Eigen::Vector2d Letterbox::imageToInput(const Eigen::Vector2d& image_px) const {
  return scale_ * image_px + shift_;
}

Eigen::Vector2d Letterbox::inputToImage(const Eigen::Vector2d& input_px) const {
  return (input_px - shift_) / scale_;
}

Eigen::Vector2d Letterbox::imageToOutput(const Eigen::Vector2d& image_px) const {
  return imageToInput(image_px) / output_stride_;
}

Eigen::Vector2d Letterbox::outputToImage(const Eigen::Vector2d& output_cell) const {
  return inputToImage(output_cell * output_stride_);
}

cv::Mat Letterbox::imageToInputAffine() const {
  return (cv::Mat_<double>(2, 3) << scale_, 0.0, shift_.x(), 0.0, scale_, shift_.y());
}

int Letterbox::pyramidLevels() const {
  int levels = 0;
  // A linear warp that shrinks by more than 2 skips source pixels (aliasing).
  for (double s = scale_; s < 0.5; s *= 2.0) ++levels;
  return levels;
}

void Letterbox::warpToInput(const cv::Mat& image, cv::Mat* input, std::array<cv::Mat, 2>* pyramid) const {
  const int levels = pyramidLevels();
  const cv::Mat* source = &image;
  for (int k = 0; k < levels; ++k) {
    // The two buffers in turn: pyrDown cannot work in place.
    cv::Mat& dst = (*pyramid)[k % 2];
    cv::pyrDown(*source, dst);
    source = &dst;
  }
  // Level pixel u is image pixel 2^levels u: the same affine, scaled.
  cv::Mat affine = imageToInputAffine();
  affine.at<double>(0, 0) *= double(1 << levels);
  affine.at<double>(1, 1) *= double(1 << levels);
  cv::warpAffine(*source, *input, affine, input_px_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
}

cv::Mat Letterbox::warpToInput(const cv::Mat& image) const {
  cv::Mat input;
  std::array<cv::Mat, 2> pyramid;
  warpToInput(image, &input, &pyramid);
  return input;
}

}  // namespace centerpose_track
