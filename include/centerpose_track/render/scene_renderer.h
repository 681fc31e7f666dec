// Synthetic Objectron-like sequences (issue 3): a hand-held camera video around
// textured objects on a floor, with exact ground truth per frame in the format
// of docs/sequence_format.md. Deterministic for a seed.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "centerpose_track/core/camera.h"
#include "centerpose_track/io/sequence.h"
#include "centerpose_track/render/camera_trajectory.h"
#include "centerpose_track/render/domain_randomisation.h"
#include "centerpose_track/render/scene.h"

namespace centerpose_track {
namespace render {

struct RenderOptions {
  int width = 640, height = 480;
  double fov_deg = 60.0;            // horizontal field of view; fx = fy
  std::vector<double> distortion;   // OpenCV (k1, k2, p1, p2, k3); empty = pinhole
  std::string category = "box";
  int num_objects = 2;
  int num_frames = 100;
  double frame_rate = 30.0;
  int supersample = 1;              // render at N x N samples per pixel (anti-aliasing)
  double optics_blur_sigma = 0.5;   // pixels; the lens is never perfectly sharp
  bool motion_blur = false;         // blur along the image motion within the exposure
  bool sensor_noise = false;        // Gaussian read + shot noise
  bool exposure_changes = true;     // smooth auto-exposure drift and vignetting
  bool static_camera = false;       // the camera does not move
  double jitter_scale = 1.0;        // hand tremor amplitude (0 = steady)
  // Debug mode: a flat colour per face (debugFaceColour), grey room, no shading,
  // texture, blur, noise or exposure change.
  bool debug_flat = false;
  // Domain randomisation (domain_randomisation.h); off: the renders of before,
  // bit for bit. With debug_flat it keeps the shapes, poses, framing and
  // distractors but draws flat colours.
  DomainRandomisation domain;
};

struct RenderedFrame {
  cv::Mat image_bgr;         // CV_8UC3, width x height
  SequenceFrame annotation;  // image name left empty
  cv::Mat labels;            // CV_16U label buffer of the undistorted render (see scene.h)
};

class SequenceRenderer {
 public:
  SequenceRenderer(const RenderOptions& options, uint64_t seed);

  // Name, seed, category, camera, frame rate and objects; no frames.
  const Sequence& header() const { return header_; }
  const Scene& scene() const { return scene_; }
  const CameraTrajectory& trajectory() const { return trajectory_; }
  const RenderOptions& options() const { return options_; }

  // Frame index: the same index gives the same frame in any call order.
  RenderedFrame render(int index) const;

  // Camera intrinsics of the options (fx = fy from the horizontal field of view).
  static CameraIntrinsics intrinsicsFor(const RenderOptions& options);

 private:
  RenderOptions options_;
  uint64_t seed_;
  Sequence header_;
  Scene scene_;
  CameraTrajectory trajectory_;
  double exposure_bias_ = 0.0, exposure_s_ = 1.0 / 60.0, read_sigma_ = 0.0, shot_sigma_ = 0.0;
  double exposure_amp_[2] = {0, 0}, exposure_freq_[2] = {0, 0}, exposure_phase_[2] = {0, 0};
  cv::Mat vignette_, map_x_, map_y_;
  bool grey_ = false;  // a mono camera: every frame grey
};

struct WriteOptions {
  bool jpeg = false;
  int jpeg_quality = 92;
  int png_compression = 3;
};

// Renders a whole sequence into folder (images/NNNNNN.png|jpg + annotation.json).
// progress(frames_done) is called after each frame. Returns false on I/O errors.
bool renderSequenceToFolder(const RenderOptions& options, uint64_t seed, const std::string& folder,
                            const std::string& name, const WriteOptions& write,
                            const std::function<void(int)>& progress, std::string* error);

}  // namespace render
}  // namespace centerpose_track
