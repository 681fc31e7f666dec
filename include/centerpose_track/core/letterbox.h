// The letterbox transform of SPEC section 1: one similarity map (uniform scale +
// shift) that fits the whole image into a square network input, centre to centre,
// with the long side filling the input. The same map, divided by the output
// stride, takes image pixels to head cells. Points and standard deviations are
// mapped both ways; a std only scales.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace centerpose_track {

class Letterbox {
 public:
  Letterbox() = default;
  // input_size: side of the square network input in pixels; output_stride: input
  // pixels per head cell (4 for CenterPose).
  Letterbox(int image_width, int image_height, int input_size, int output_stride = 4);

  int imageWidth() const { return image_width_; }
  int imageHeight() const { return image_height_; }
  int inputSize() const { return input_size_; }
  int outputSize() const { return input_size_ / output_stride_; }
  int outputStride() const { return output_stride_; }

  // Network input pixels per image pixel.
  double inputPerImagePx() const { return scale_; }
  // Head cells per image pixel.
  double outputPerImagePx() const { return scale_ / output_stride_; }

  Eigen::Vector2d imageToInput(const Eigen::Vector2d& image_px) const;
  Eigen::Vector2d inputToImage(const Eigen::Vector2d& input_px) const;
  Eigen::Vector2d imageToOutput(const Eigen::Vector2d& image_px) const;
  Eigen::Vector2d outputToImage(const Eigen::Vector2d& output_cell) const;

  // Standard deviations (or any lengths / displacements) between frames.
  double sigmaImageToOutput(double sigma_image_px) const { return sigma_image_px * outputPerImagePx(); }
  double sigmaOutputToImage(double sigma_cells) const { return sigma_cells / outputPerImagePx(); }
  double sigmaImageToInput(double sigma_image_px) const { return sigma_image_px * scale_; }
  double sigmaInputToImage(double sigma_input_px) const { return sigma_input_px / scale_; }

  // 2x3 affine (CV_64F) image -> network input, for cv::warpAffine.
  cv::Mat imageToInputAffine() const;
  // Warps an image into the network input (linear interpolation, black border).
  cv::Mat warpToInput(const cv::Mat& image) const;

 private:
  int image_width_ = 0, image_height_ = 0;
  int input_size_ = 0, output_stride_ = 4;
  double scale_ = 1.0;               // input px per image px
  Eigen::Vector2d shift_{0.0, 0.0};  // input = scale * image + shift
};

}  // namespace centerpose_track
