// The letterbox transform of SPEC section 1: one similarity map (uniform scale +
// shift) that fits the whole image into the network input, centre to centre, as
// large as fits. For the square input of SPEC 1 the long side fills the input; a
// non-square input (256 x 192, for a network trained at it) has no padding rows
// for a 4:3 frame. The same map, divided by the output stride,
// takes image pixels to head cells. Points and standard deviations are mapped
// both ways; a std only scales.
#pragma once

#include <array>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace centerpose_track {

class Letterbox {
 public:
  Letterbox() = default;
  // input_px: network input width x height in pixels; output_stride: input pixels
  // per head cell (4 for CenterPose).
  Letterbox(int image_width, int image_height, cv::Size input_px, int output_stride = 4);
  // A square input of side input_side_px.
  Letterbox(int image_width, int image_height, int input_side_px, int output_stride = 4)
      : Letterbox(image_width, image_height, cv::Size(input_side_px, input_side_px), output_stride) {}

  int imageWidth() const { return image_width_; }
  int imageHeight() const { return image_height_; }
  int inputWidth() const { return input_px_.width; }
  int inputHeight() const { return input_px_.height; }
  // Head cells across and down (input / stride, rounded down as the network does).
  int outputWidth() const { return input_px_.width / output_stride_; }
  int outputHeight() const { return input_px_.height / output_stride_; }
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
  // Below half size the image is first halved by cv::pyrDown (Gaussian, so
  // that a 5x smaller input is not aliased) until the remaining linear warp
  // scales by 0.5 or more: a 640 x 480 frame reaches the network as a
  // 320 x 240 one would. Point maps are unchanged (pyrDown keeps pixel
  // centres: level pixel i is image pixel 2i). `levels` holds the pyramid
  // (two buffers in turn, reused from frame to frame).
  void warpToInput(const cv::Mat& image, cv::Mat* input, std::array<cv::Mat, 2>* levels) const;
  cv::Mat warpToInput(const cv::Mat& image) const;
  // How many pyrDown halvings warpToInput applies first.
  int pyramidLevels() const;

 private:
  int image_width_ = 0, image_height_ = 0;
  cv::Size input_px_{0, 0};
  int output_stride_ = 4;
  double scale_ = 1.0;               // input px per image px
  Eigen::Vector2d shift_{0.0, 0.0};  // input = scale * image + shift
};

}  // namespace centerpose_track
