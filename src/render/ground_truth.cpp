// Per-frame ground truth of the renderer (issue 3): keypoints from projectCuboid,
// visibility by exact geometry (self-occlusion from face orientation, other
// objects by a segment-box test), box clipped to the image, visible fraction
// from the label buffer over the projected hull area.
#include "centerpose_track/render/ground_truth.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include <opencv2/imgproc.hpp>

#include "centerpose_track/render/distractors.h"
#include "centerpose_track/render/known_pose_annotation.h"

namespace centerpose_track {
namespace render {

bool segmentHitsCuboid(const Eigen::Vector3d& p_camera, const Eigen::Isometry3d& T_camera_object,
                       const Eigen::Vector3d& dimensions_m) {
  // Slab test in the object frame over the segment parameter [0, 1).
  const Eigen::Isometry3d T_object_camera = T_camera_object.inverse();
  const Eigen::Vector3d start = T_object_camera.translation();
  const Eigen::Vector3d delta = T_object_camera * p_camera - start;
  const Eigen::Vector3d half = 0.5 * dimensions_m;
  double t_enter = 0.0, t_exit = 1.0 - 1e-9;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(delta[a]) < 1e-15) {
      if (std::abs(start[a]) > half[a]) return false;
      continue;
    }
    double t0 = (-half[a] - start[a]) / delta[a], t1 = (half[a] - start[a]) / delta[a];
    if (t0 > t1) std::swap(t0, t1);
    t_enter = std::max(t_enter, t0);
    t_exit = std::min(t_exit, t1);
    if (t_enter > t_exit) return false;
  }
  return true;
}

bool cornerFacesCamera(int k, const Eigen::Isometry3d& T_camera_object, const Eigen::Vector3d& dimensions_m) {
  const Eigen::Vector3d camera_in_object = T_camera_object.inverse().translation();
  for (int a = 0; a < 3; ++a)
    if (kKeypointSigns[k][a] * camera_in_object[a] > 0.5 * dimensions_m[a]) return true;
  return false;
}

std::vector<FrameObject> annotateFrame(const Scene& scene, const CameraIntrinsics& camera,
                                       const Eigen::Isometry3d& T_world_camera, const cv::Mat& labels,
                                       int supersample) {
  const Eigen::Isometry3d T_camera_world = T_world_camera.inverse();
  CameraIntrinsics pinhole = camera;
  pinhole.distortion.clear();
  // Visible pixels per object from the label buffer.
  std::vector<double> visible_px(scene.objects.size(), 0.0);
  for (int v = 0; v < labels.rows; ++v) {
    const uint16_t* row = labels.ptr<uint16_t>(v);
    for (int u = 0; u < labels.cols; ++u) {
      const int i = labelObjectIndex(row[u]);
      if (i >= 0 && i < static_cast<int>(visible_px.size())) visible_px[i] += 1.0;
    }
  }
  const double px_per_label = 1.0 / (supersample * supersample);

  std::vector<FrameObject> out;
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& obj = scene.objects[i];
    // Keypoints, 2D box and self-occlusion as for any known pose; then what
    // only the scene knows: other objects and distractors in the way.
    std::optional<FrameObject> known =
        annotateKnownPose(obj.id, camera, T_camera_world * obj.T_world_object, obj.dimensions_m);
    if (!known) continue;  // behind the camera or outside the image
    FrameObject& fo = *known;
    const Keypoints3d kp_object = cuboidKeypoints(obj.dimensions_m);
    for (int k = 0; k < kNumKeypoints; ++k) {
      bool visible = fo.keypoint_visible[k];
      const Eigen::Vector3d p_camera = fo.T_camera_object * kp_object[k];
      for (size_t j = 0; j < scene.objects.size() && visible; ++j) {
        if (j == i) continue;
        const Eigen::Isometry3d T_camera_other = T_camera_world * scene.objects[j].T_world_object;
        visible = !segmentHitsCuboid(p_camera, T_camera_other, scene.objects[j].dimensions_m);
      }
      // Distractors hide keypoints too (exactly: their faces are what is drawn).
      for (size_t j = 0; j < scene.distractors.size() && visible; ++j) {
        const Distractor& d = scene.distractors[j];
        if (d.radius_m > 0) {  // the segment misses the bounding sphere: skip the faces
          const Eigen::Vector3d c = T_camera_world * d.centre_world;
          const double t = std::clamp(c.dot(p_camera) / p_camera.squaredNorm(), 0.0, 1.0);
          if ((c - t * p_camera).norm() > d.radius_m) continue;
        }
        for (const TexturedQuad& f : d.faces)
          if (segmentHitsFace(p_camera, f, T_camera_world)) {
            visible = false;
            break;
          }
      }
      fo.keypoint_visible[k] = visible;
    }
    // Visible fraction: visible pixels over the area of the projected silhouette
    // (the convex hull of the undistorted corners), not clipped to the image.
    Keypoints2d pinhole_px;
    projectCuboid(pinhole, fo.T_camera_object, obj.dimensions_m, &pinhole_px);
    std::vector<cv::Point2f> corners, hull;
    for (int k = 1; k < kNumKeypoints; ++k) corners.emplace_back(float(pinhole_px[k].x()), float(pinhole_px[k].y()));
    cv::convexHull(corners, hull);
    const double area = cv::contourArea(hull);
    fo.visible_fraction = area > 1e-6 ? std::min(1.0, visible_px[i] * px_per_label / area) : 0.0;
    out.push_back(fo);
  }
  return out;
}

}  // namespace render
}  // namespace centerpose_track
