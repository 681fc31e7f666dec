// Ground truth of a real frame whose object pose is known (from a model-based
// tracker, a marker, a hand annotation): the same FrameObject fields as the
// renderer's, from the pose alone. Without a label buffer the visible fraction
// counts only the image border (occluders that are not modelled are not seen).
#pragma once

#include <optional>

#include "centerpose_track/core/camera.h"
#include "centerpose_track/io/sequence.h"

namespace centerpose_track {
namespace render {

// The annotation of one box of dimensions_m at T_camera_object, or nothing when
// a keypoint is behind the camera or the projected corners miss the image.
// keypoint_visible: inside the image and (corners) on a face turned towards the
// camera; visible_fraction: the part of the projected hull inside the image.
std::optional<FrameObject> annotateKnownPose(int id, const CameraIntrinsics& camera,
                                             const Eigen::Isometry3d& T_camera_object,
                                             const Eigen::Vector3d& dimensions_m);

}  // namespace render
}  // namespace centerpose_track
