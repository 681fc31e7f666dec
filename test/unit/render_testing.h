// Shared by the renderer's tests: the ground truth of one annotated object
// checked against the pixels of a flat debug render (debugFaceColour per face,
// the label buffer).
#pragma once

#include <cmath>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "centerpose_track/render/scene_renderer.h"

namespace centerpose_track {
namespace render {

struct PixelAgreement {
  int faces_checked = 0;
  int corners_checked = 0;
  int corners_missed = 0;  // visible corners with no pixel of their object next to them
};

// Object `fo` (scene object `obj`, index fo.id) in `frame`: each face turned to
// the camera whose centre is not occluded (occluded(centre_camera)), of a
// decent projected size and well inside the image, shows its debug colour at
// its centre (EXPECT); each visible corner keypoint has a pixel of its own
// object among its 3 x 3 neighbours (counted in *agreement).
inline void checkObjectAgainstPixels(const RenderedFrame& frame, const FrameObject& fo, const SceneObject& obj,
                                     const CameraIntrinsics& cam,
                                     const std::function<bool(const Eigen::Vector3d&)>& occluded,
                                     const std::string& where, PixelAgreement* agreement) {
  const int i = fo.id;  // ids are the object indices
  for (int f = 0; f < 6; ++f) {
    const TexturedQuad& q = obj.faces[f];
    const Eigen::Vector3d centre = fo.T_camera_object * (q.origin + 0.5 * q.u_axis + 0.5 * q.v_axis);
    if ((fo.T_camera_object.linear() * q.v_axis.cross(q.u_axis)).dot(centre) >= 0) continue;  // turned away
    Eigen::Vector2d px;
    if (!cam.project(centre, &px)) {
      ADD_FAILURE() << where << " face " << f << ": a face turned to the camera does not project";
      continue;
    }
    if (occluded(centre)) continue;
    std::vector<cv::Point2f> outline;
    for (const Eigen::Vector3d& p : {q.origin, Eigen::Vector3d(q.origin + q.u_axis),
                                     Eigen::Vector3d(q.origin + q.u_axis + q.v_axis), Eigen::Vector3d(q.origin + q.v_axis)}) {
      Eigen::Vector2d c;
      cam.project(fo.T_camera_object * p, &c);
      outline.emplace_back(float(c.x()), float(c.y()));
    }
    if (cv::contourArea(outline) < 60 || px.x() < 2 || px.y() < 2 || px.x() > cam.width - 3 ||
        px.y() > cam.height - 3 || cv::pointPolygonTest(outline, cv::Point2f(float(px.x()), float(px.y())), true) < 1.5)
      continue;
    const cv::Point at(int(std::lround(px.x())), int(std::lround(px.y())));
    EXPECT_EQ(frame.image_bgr.at<cv::Vec3b>(at), debugFaceColour(i, f)) << where << " object " << i << " face " << f;
    ++agreement->faces_checked;
  }
  for (int k = 1; k < kNumKeypoints; ++k) {
    if (!fo.keypoint_visible[k]) continue;
    const Eigen::Vector2d& p = fo.keypoints_px[k];
    bool touches = false;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = int(std::lround(p.x())) + dx, y = int(std::lround(p.y())) + dy;
        if (x >= 0 && y >= 0 && x < cam.width && y < cam.height)
          touches |= labelObjectIndex(frame.labels.at<uint16_t>(y, x)) == i;
      }
    agreement->corners_missed += !touches;
    ++agreement->corners_checked;
  }
}

}  // namespace render
}  // namespace centerpose_track
