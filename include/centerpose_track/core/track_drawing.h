// What a person looks at in an image: the tracks drawn over the frame (cuboid
// edges, object axes, ids, corner uncertainty ellipses). ROS-free: the nodelet's
// debug image and track_video draw the same overlay.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "centerpose_track/core/camera.h"
#include "centerpose_track/core/track.h"

namespace centerpose_track {

// A distinct colour per track id (BGR 0..255), the same in markers and images.
cv::Scalar trackColourBgr(int track_id);

// Draws the tracks onto `bgr` (in place): reprojected cuboid edges coloured by
// id, the object axes (x red, y green, z blue, half the height long), the
// filtered corners with 2-sigma ellipses, and "<id> <score>" at the box corner.
void drawTracks(const std::vector<Track>& tracks, const CameraIntrinsics& camera,
                const std::string& class_name, cv::Mat* bgr);

}  // namespace centerpose_track
