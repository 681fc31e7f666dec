// What a person looks at: rviz markers for the tracked cuboids and the debug
// image overlay (cuboid edges, object axes, ids, corner uncertainty ellipses).
#pragma once

#include <vector>

#include <opencv2/core.hpp>
#include <visualization_msgs/MarkerArray.h>

#include "centerpose_track/TrackedCuboidArray.h"
#include "centerpose_track/core/camera.h"
#include "centerpose_track/core/track.h"

namespace centerpose_track {

// A distinct colour per track id (BGR 0..255), the same in markers and images.
cv::Scalar trackColourBgr(int track_id);

// DELETEALL, then per cuboid a LINE_LIST of its 12 edges (namespace "cuboids")
// and a TEXT_VIEW_FACING label "<class> <id> <score>" + dimensions (namespace
// "labels"), both with id = track_id and the array's header.
visualization_msgs::MarkerArray makeMarkers(const TrackedCuboidArray& cuboids, double lifetime_s);

// Draws the tracks onto `bgr` (in place): reprojected cuboid edges coloured by
// id, the object axes (x red, y green, z blue, half the height long), the
// filtered corners with 2-sigma ellipses, and "<id> <score>" at the box corner.
void drawTracks(const std::vector<Track>& tracks, const CameraIntrinsics& camera,
                const std::string& class_name, cv::Mat* bgr);

}  // namespace centerpose_track
