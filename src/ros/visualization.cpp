// rviz markers of the TrackerNodelet, drawn from the tracks of one frame (the
// image overlay is core/track_drawing.cpp, shared with track_video).
#include "centerpose_track/ros/visualization.h"

#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

#include "centerpose_track/core/cuboid.h"
#include "centerpose_track/ros/conversions.h"

namespace centerpose_track {

visualization_msgs::MarkerArray makeMarkers(const TrackedCuboidArray& cuboids, double lifetime_s) {
  visualization_msgs::MarkerArray out;
  visualization_msgs::Marker clear;
  clear.header = cuboids.header;
  clear.action = visualization_msgs::Marker::DELETEALL;  // stale tracks disappear
  out.markers.push_back(clear);
  for (const TrackedCuboid& c : cuboids.cuboids) {
    const cv::Scalar bgr = trackColourBgr(c.track_id);
    const Eigen::Vector3d dims(c.dimensions.x, c.dimensions.y, c.dimensions.z);
    const double unit = c.is_metric ? c.scale_m : 1.0;
    const Keypoints3d corners = cuboidKeypoints(dims * unit);

    visualization_msgs::Marker edges;
    edges.header = cuboids.header;
    edges.ns = "cuboids";
    edges.id = c.track_id;
    edges.type = visualization_msgs::Marker::LINE_LIST;
    edges.action = visualization_msgs::Marker::ADD;
    edges.pose = c.pose.pose;
    edges.scale.x = 0.01 * unit;  // line width
    edges.color.r = bgr[2] / 255.0, edges.color.g = bgr[1] / 255.0, edges.color.b = bgr[0] / 255.0;
    edges.color.a = 1.0;
    edges.lifetime = ros::Duration(lifetime_s);
    for (const auto& e : kCuboidEdges) {
      for (int k : {e.first, e.second}) {
        geometry_msgs::Point p;
        p.x = corners[k].x(), p.y = corners[k].y(), p.z = corners[k].z();
        edges.points.push_back(p);
      }
    }
    out.markers.push_back(edges);

    visualization_msgs::Marker label = edges;
    label.ns = "labels";
    label.type = visualization_msgs::Marker::TEXT_VIEW_FACING;
    label.points.clear();
    label.scale.z = 0.15 * unit;  // text height
    // Above the cuboid: the object's up axis is +y, the optical frame's is -y.
    const Eigen::Isometry3d T = fromPoseMsg(c.pose.pose);
    const Eigen::Vector3d above = T * Eigen::Vector3d(0, 0.7 * dims.y() * unit, 0);
    label.pose.position.x = above.x(), label.pose.position.y = above.y(), label.pose.position.z = above.z();
    char text[160];
    std::snprintf(text, sizeof(text), "%s %d  %.2f\n%.2f x %.2f x %.2f %s", c.class_name.c_str(), c.track_id, c.score,
                  dims.x() * unit, dims.y() * unit, dims.z() * unit, c.is_metric ? "m" : "(h=1)");
    label.text = text;
    out.markers.push_back(label);
  }
  return out;
}

}  // namespace centerpose_track
