// Z-buffered, perspective-correct rasteriser of textured planar quads: the
// drawing core of the synthetic renderer (issue 3). Each pixel inverts the
// quad's homography, so texture mapping is exact and nothing needs triangulating.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "centerpose_track/core/camera.h"

namespace centerpose_track {
namespace render {

// A texture and its mip levels (each half the size of the previous), so a far
// or small face samples a level of about one texel per pixel instead of aliasing.
struct TexturePyramid {
  std::vector<cv::Mat> levels;  // CV_8UC3, levels[0] full size
  explicit TexturePyramid(const cv::Mat& image_bgr, int max_levels = 8);
  TexturePyramid() = default;
};

// A parallelogram origin + a u_axis + b v_axis, (a, b) in [0, 1]^2. Texture
// column grows with a, row with b. It is seen only from the side of its normal
// v_axis x u_axis (u right and v down as seen from the front).
struct TexturedQuad {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d u_axis = Eigen::Vector3d::UnitX();  // full extent, metres
  Eigen::Vector3d v_axis = Eigen::Vector3d::UnitY();
  std::shared_ptr<const TexturePyramid> texture;     // may be null: flat colour
  cv::Rect2d texel_rect;                              // part of level 0 it maps to
  cv::Vec3b flat_bgr{128, 128, 128};                  // used in flat mode or without texture
  uint16_t label = 0;                                 // written to the label buffer
  // Only the half a + b < 1 (the triangle origin, origin + u, origin + v): lets
  // round and irregular distractors be meshed without changing the quad path.
  bool triangle = false;
};

class Rasterizer {
 public:
  // Starts a frame: pinhole camera (distortion is applied afterwards), clear colour.
  void begin(const CameraIntrinsics& pinhole, const cv::Scalar& clear_bgr);
  // Draws the quad whose coordinates are in frame F, with T_camera_F mapping them
  // to the camera optical frame. flat: ignore the texture, draw flat_bgr.
  void drawQuad(const TexturedQuad& quad, const Eigen::Isometry3d& T_camera_F, bool flat = false);

  const cv::Mat& image() const { return image_; }              // CV_8UC3
  const cv::Mat& inverseDepth() const { return inv_depth_; }   // CV_32F, 1/z, 0 = empty
  const cv::Mat& labels() const { return labels_; }            // CV_16U
  cv::Mat& mutableImage() { return image_; }

  // Bias on the mip level (negative = sharper).
  double mip_bias = 0.0;
  double near_m = 0.02;

 private:
  CameraIntrinsics camera_;
  cv::Mat image_, inv_depth_, labels_;
};

}  // namespace render
}  // namespace centerpose_track
