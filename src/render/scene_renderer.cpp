// Synthetic sequence renderer (issue 3): samples the scene and the camera path
// from the seed, then per frame rasterises objects and room, applies the camera
// effects and computes the ground truth.
#include "centerpose_track/render/scene_renderer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "centerpose_track/render/camera_effects.h"
#include "centerpose_track/render/ground_truth.h"
#include "centerpose_track/render/rasterizer.h"

namespace centerpose_track {
namespace render {
namespace {
constexpr double kPi = 3.14159265358979323846;

// Pixel (u, v) of the output is the centre of an s x s block of render pixels.
CameraIntrinsics supersampled(const CameraIntrinsics& c, int s) {
  CameraIntrinsics out = c;
  out.distortion.clear();
  out.width = c.width * s;
  out.height = c.height * s;
  out.fx = c.fx * s;
  out.fy = c.fy * s;
  out.cx = (c.cx + 0.5) * s - 0.5;
  out.cy = (c.cy + 0.5) * s - 0.5;
  return out;
}

// True if a sphere (camera frame) lies wholly outside the view: behind the
// camera or beyond one of the four planes through the image borders. Saves the
// per-face setup of distractors out of sight (they would draw nothing).
bool outsideView(const CameraIntrinsics& c, const Eigen::Vector3d& centre, double radius) {
  if (centre.z() < -radius) return true;
  const double left = -(c.cx + 0.5) / c.fx, right = (c.width - 0.5 - c.cx) / c.fx;
  const double top = -(c.cy + 0.5) / c.fy, bottom = (c.height - 0.5 - c.cy) / c.fy;
  auto beyond = [&](double slope, double coordinate, double sign) {
    // Signed distance from the plane coordinate = slope * z (positive inside).
    return sign * (coordinate - slope * centre.z()) / std::sqrt(1.0 + slope * slope) < -radius;
  };
  return beyond(left, centre.x(), 1.0) || beyond(right, centre.x(), -1.0) || beyond(top, centre.y(), 1.0) ||
         beyond(bottom, centre.y(), -1.0);
}
}  // namespace

CameraIntrinsics SequenceRenderer::intrinsicsFor(const RenderOptions& o) {
  CameraIntrinsics c;
  c.width = o.width;
  c.height = o.height;
  c.fx = c.fy = 0.5 * o.width / std::tan(0.5 * o.fov_deg * kPi / 180.0);
  c.cx = 0.5 * (o.width - 1);
  c.cy = 0.5 * (o.height - 1);
  c.distortion = o.distortion;
  return c;
}

SequenceRenderer::SequenceRenderer(const RenderOptions& options, uint64_t seed) : options_(options), seed_(seed) {
  if (options_.debug_flat) options_.supersample = 1;
  options_.supersample = std::max(1, options_.supersample);
  const CameraIntrinsics camera = intrinsicsFor(options_);
  Rng rng(seed);
  SceneOptions scene_options;
  scene_options.category = options_.category;
  scene_options.num_objects = options_.num_objects;
  scene_options.flat = options_.debug_flat;
  // Texture resolution follows the rendered resolution (640 px wide = 1); each
  // texture draws from its own sub-stream (Rng::child), so the rest of the
  // scene (prints, light, exposure, noise levels) is the same at any size.
  scene_options.texel_scale = std::clamp(options_.width * options_.supersample / 640.0, 0.25, 1.5);
  // 1. Objects, 2. camera path around them, 3. room around the path, light, textures.
  const bool randomised = options_.domain.enabled;
  scene_ = randomised ? sampleObjectsRandomised(scene_options, options_.domain, rng) : sampleObjects(scene_options, rng);
  TrajectoryOptions path;
  // Framed for a 4:3 view of the same horizontal field of view, whatever the
  // aspect: one seed is one scene at any size (a 16:9 frame sees a band of the
  // 4:3 one), since every later draw follows from the path.
  path.vertical_fov_rad = 2.0 * std::atan(0.5 * (0.75 * camera.width) / camera.fy);
  path.jitter_scale = options_.jitter_scale;
  path.static_camera = options_.static_camera;
  if (randomised) {
    Eigen::Vector3d target;
    double radius = 0;
    sampleFraming(scene_, options_.domain, rng, &target, &radius, &path);
    trajectory_ = CameraTrajectory(target, radius, path, rng);
    // The room is centred on the objects and must hold the camera's circle.
    const double reach = trajectory_.maxHorizontalDistance() + (target - scene_.centre_world).head<2>().norm();
    finishSceneRandomised(scene_options, options_.domain, reach, trajectory_.T_world_camera(0).translation(), rng,
                          &scene_);
    grey_ = rng.chance(options_.domain.grey_probability) && !options_.debug_flat;
  } else {
    trajectory_ = CameraTrajectory(scene_.centre_world, scene_.radius_m, path, rng);
    finishScene(scene_options, trajectory_.maxHorizontalDistance(), rng, &scene_);
  }
  // 4. Camera: exposure time, auto-exposure drift, vignetting, noise levels.
  exposure_s_ = rng.uniform(1.0 / 120.0, 1.0 / 30.0);
  exposure_bias_ = rng.uniform(-0.15, 0.15);
  for (int i = 0; i < 2; ++i) {
    exposure_amp_[i] = rng.uniform(0.03, 0.12);
    exposure_freq_[i] = rng.uniform(0.05, 0.4);
    exposure_phase_[i] = rng.uniform(0, 2 * kPi);
  }
  read_sigma_ = rng.uniform(1.0, 3.0);
  shot_sigma_ = rng.uniform(2.0, 6.0);
  const double vignette_strength = rng.uniform(0.05, 0.35);
  if (!options_.debug_flat && options_.exposure_changes)
    vignette_ = makeVignette(cv::Size(camera.width, camera.height), vignette_strength);
  if (camera.hasDistortion()) makeDistortionMaps(camera, &map_x_, &map_y_);

  header_.seed = static_cast<long long>(seed);
  header_.category = options_.category;
  header_.frame_rate = options_.frame_rate;
  header_.camera = camera;
  for (const SceneObject& o : scene_.objects) {
    SequenceObject so;
    so.id = o.id;
    so.category = o.category;
    so.dimensions_m = o.dimensions_m;
    so.T_world_object = o.T_world_object;
    header_.objects.push_back(so);
  }
}

RenderedFrame SequenceRenderer::render(int index) const {
  const CameraIntrinsics& camera = header_.camera;
  const int s = options_.supersample;
  const double t = index / options_.frame_rate;
  const Eigen::Isometry3d T_world_camera = trajectory_.T_world_camera(t);
  const Eigen::Isometry3d T_camera_world = T_world_camera.inverse();

  // 1. Rasterise: objects front to back (fewer overwritten pixels), then the room.
  Rasterizer raster;
  raster.begin(supersampled(camera, s), scene_.clear_bgr);
  std::vector<std::pair<double, size_t>> order;
  for (size_t i = 0; i < scene_.objects.size(); ++i)
    order.emplace_back((T_camera_world * scene_.objects[i].T_world_object.translation()).z(), i);
  std::sort(order.begin(), order.end());
  for (const auto& entry : order) {
    const SceneObject& o = scene_.objects[entry.second];
    const Eigen::Isometry3d T_camera_object = T_camera_world * o.T_world_object;
    for (const TexturedQuad& q : o.faces) raster.drawQuad(q, T_camera_object, options_.debug_flat);
  }
  const CameraIntrinsics raster_camera = supersampled(camera, s);
  for (const Distractor& d : scene_.distractors) {
    if (d.radius_m > 0 && outsideView(raster_camera, T_camera_world * d.centre_world, d.radius_m)) continue;
    for (const TexturedQuad& q : d.faces) raster.drawQuad(q, T_camera_world, options_.debug_flat);
  }
  for (const TexturedQuad& q : scene_.room) raster.drawQuad(q, T_camera_world, options_.debug_flat);

  RenderedFrame frame;
  if (s > 1)
    cv::resize(raster.image(), frame.image_bgr, cv::Size(camera.width, camera.height), 0, 0, cv::INTER_AREA);
  else
    frame.image_bgr = raster.image().clone();
  frame.labels = raster.labels().clone();

  // 2. Lens distortion, then the camera's blur, exposure and noise.
  if (!map_x_.empty()) {
    cv::Mat distorted;
    cv::remap(frame.image_bgr, distorted, map_x_, map_y_, options_.debug_flat ? cv::INTER_NEAREST : cv::INTER_LINEAR,
              cv::BORDER_REPLICATE);
    frame.image_bgr = distorted;
  }
  if (!options_.debug_flat) {
    if (options_.optics_blur_sigma > 0)
      cv::GaussianBlur(frame.image_bgr, frame.image_bgr, cv::Size(0, 0), options_.optics_blur_sigma);
    if (options_.motion_blur) {
      // Image motion of the objects' centre during the exposure.
      Eigen::Vector2d p0, p1;
      const Eigen::Vector3d& c = scene_.centre_world;
      CameraIntrinsics pinhole = camera;
      pinhole.distortion.clear();
      if (pinhole.project(trajectory_.T_world_camera(t - 0.5 * exposure_s_).inverse() * c, &p0) &&
          pinhole.project(trajectory_.T_world_camera(t + 0.5 * exposure_s_).inverse() * c, &p1))
        applyMotionBlur(frame.image_bgr, p1.x() - p0.x(), p1.y() - p0.y());
    }
    double gain = 1.0;
    if (options_.exposure_changes) {
      double log_gain = exposure_bias_;
      for (int i = 0; i < 2; ++i) log_gain += exposure_amp_[i] * std::sin(2 * kPi * exposure_freq_[i] * t + exposure_phase_[i]);
      gain = std::exp(log_gain);
    }
    const bool noisy = options_.sensor_noise;
    if (gain != 1.0 || !vignette_.empty() || noisy) {
      // Per-frame noise seed from (seed, index): independent of the call order.
      const uint64_t noise_seed = seed_ * 0x9E3779B97F4A7C15ULL + static_cast<uint64_t>(index) * 0xBF58476D1CE4E5B9ULL + 1;
      applyExposureAndNoise(frame.image_bgr, gain, vignette_, noisy ? read_sigma_ : 0.0, noisy ? shot_sigma_ : 0.0,
                            noise_seed);
    }
  }

  if (grey_) {  // a mono sensor: one channel, written as B = G = R
    cv::Mat grey;
    cv::cvtColor(frame.image_bgr, grey, cv::COLOR_BGR2GRAY);
    cv::cvtColor(grey, frame.image_bgr, cv::COLOR_GRAY2BGR);
  }

  // 3. Ground truth.
  frame.annotation.index = index;
  frame.annotation.stamp = t;
  frame.annotation.T_world_camera = T_world_camera;
  frame.annotation.objects = annotateFrame(scene_, camera, T_world_camera, frame.labels, s);
  return frame;
}

bool renderSequenceToFolder(const RenderOptions& options, uint64_t seed, const std::string& folder,
                            const std::string& name, const WriteOptions& write,
                            const std::function<void(int)>& progress, std::string* error) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(fs::path(folder) / "images", ec);
  if (ec) {
    if (error) *error = "cannot create " + folder + ": " + ec.message();
    return false;
  }
  const SequenceRenderer renderer(options, seed);
  Sequence sequence = renderer.header();
  sequence.name = name;
  const std::vector<int> params = write.jpeg ? std::vector<int>{cv::IMWRITE_JPEG_QUALITY, write.jpeg_quality}
                                             : std::vector<int>{cv::IMWRITE_PNG_COMPRESSION, write.png_compression};
  for (int i = 0; i < options.num_frames; ++i) {
    RenderedFrame frame = renderer.render(i);
    char file[32];
    std::snprintf(file, sizeof(file), "images/%06d.%s", i, write.jpeg ? "jpg" : "png");
    frame.annotation.image = file;
    if (!cv::imwrite((fs::path(folder) / file).string(), frame.image_bgr, params)) {
      if (error) *error = "cannot write " + (fs::path(folder) / file).string();
      return false;
    }
    sequence.frames.push_back(std::move(frame.annotation));
    if (progress) progress(i + 1);
  }
  return saveSequence(folder, sequence, error);
}

}  // namespace render
}  // namespace centerpose_track
