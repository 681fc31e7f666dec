// Ground truth of one rendered frame (issue 3, docs/sequence_format.md): the 9
// projected keypoints, their visibility, the clipped 2D box and the visible
// fraction of each object, computed from the exact scene geometry.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "centerpose_track/core/camera.h"
#include "centerpose_track/io/sequence.h"
#include "centerpose_track/render/scene.h"

namespace centerpose_track {
namespace render {

// True if the segment from the camera centre to p_camera (camera frame) passes
// through the cuboid of dimensions_m at T_camera_object (before reaching p).
bool segmentHitsCuboid(const Eigen::Vector3d& p_camera, const Eigen::Isometry3d& T_camera_object,
                       const Eigen::Vector3d& dimensions_m);

// True if corner keypoint k (1..8) lies on a face turned towards the camera
// (a convex body hides exactly the vertices all of whose faces turn away).
bool cornerFacesCamera(int k, const Eigen::Isometry3d& T_camera_object, const Eigen::Vector3d& dimensions_m);

// Annotation of every object whose projected corners touch the image.
// camera: the real camera (with distortion) of the output image.
// labels: the label buffer of the undistorted render, pixels_per_output_px^2
// label pixels per output pixel (the supersampling factor squared).
std::vector<FrameObject> annotateFrame(const Scene& scene, const CameraIntrinsics& camera,
                                       const Eigen::Isometry3d& T_world_camera, const cv::Mat& labels,
                                       int supersample);

}  // namespace render
}  // namespace centerpose_track
