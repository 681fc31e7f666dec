// Annotation of a box of known pose in a real frame (known_pose_annotation.h):
// the renderer's rules for keypoints, visibility and the 2D box, and the
// in-image share of the projected hull as the visible fraction.
#include "centerpose_track/render/known_pose_annotation.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

#include "centerpose_track/render/ground_truth.h"

namespace centerpose_track {
namespace render {

std::optional<FrameObject> annotateKnownPose(int id, const CameraIntrinsics& camera,
                                             const Eigen::Isometry3d& T_camera_object,
                                             const Eigen::Vector3d& dimensions_m) {
  FrameObject fo;
  fo.id = id;
  fo.T_camera_object = T_camera_object;
  if (!projectCuboid(camera, T_camera_object, dimensions_m, &fo.keypoints_px)) return std::nullopt;
  const double max_x = camera.width - 1.0, max_y = camera.height - 1.0;
  std::vector<cv::Point2f> corners;
  for (int k = 1; k < kNumKeypoints; ++k)
    corners.emplace_back(float(fo.keypoints_px[k].x()), float(fo.keypoints_px[k].y()));
  double min_x = 1e18, min_y = 1e18, max_px_x = -1e18, max_px_y = -1e18;
  for (int k = 1; k < kNumKeypoints; ++k) {
    min_x = std::min(min_x, fo.keypoints_px[k].x());
    min_y = std::min(min_y, fo.keypoints_px[k].y());
    max_px_x = std::max(max_px_x, fo.keypoints_px[k].x());
    max_px_y = std::max(max_px_y, fo.keypoints_px[k].y());
  }
  if (max_px_x < 0 || max_px_y < 0 || min_x > max_x || min_y > max_y) return std::nullopt;
  fo.box_px = Eigen::Vector4d(std::clamp(min_x, 0.0, max_x), std::clamp(min_y, 0.0, max_y),
                              std::clamp(max_px_x, 0.0, max_x), std::clamp(max_px_y, 0.0, max_y));
  for (int k = 0; k < kNumKeypoints; ++k) {
    const Eigen::Vector2d& p = fo.keypoints_px[k];
    bool visible = p.x() >= 0 && p.y() >= 0 && p.x() <= max_x && p.y() <= max_y;
    if (visible && k > 0) visible = cornerFacesCamera(k, T_camera_object, dimensions_m);
    fo.keypoint_visible[k] = visible;
  }
  // Hull area inside the image over the whole hull area (projected corners;
  // the distortion bends edges a little, ignored for a share).
  std::vector<cv::Point2f> hull, clipped;
  cv::convexHull(corners, hull);
  const double area = cv::contourArea(hull);
  const std::vector<cv::Point2f> image_rect = {{0.f, 0.f}, {float(max_x), 0.f}, {float(max_x), float(max_y)},
                                               {0.f, float(max_y)}};
  const double inside = cv::intersectConvexConvex(hull, image_rect, clipped, true);
  fo.visible_fraction = area > 1e-6 ? std::clamp(inside / area, 0.0, 1.0) : 0.0;
  return fo;
}

}  // namespace render
}  // namespace centerpose_track
