// What a person looks at in rviz: markers for the tracked cuboids (the image
// overlay is core/track_drawing.h).
#pragma once

#include <vector>

#include <opencv2/core.hpp>
#include <visualization_msgs/MarkerArray.h>

#include "centerpose_track/TrackedCuboidArray.h"
#include "centerpose_track/core/camera.h"
#include "centerpose_track/core/track.h"
#include "centerpose_track/core/track_drawing.h"

namespace centerpose_track {

// DELETEALL, then per cuboid a LINE_LIST of its 12 edges (namespace "cuboids")
// and a TEXT_VIEW_FACING label "<class> <id> <score>" + dimensions (namespace
// "labels"), both with id = track_id and the array's header.
visualization_msgs::MarkerArray makeMarkers(const TrackedCuboidArray& cuboids, double lifetime_s);

}  // namespace centerpose_track
