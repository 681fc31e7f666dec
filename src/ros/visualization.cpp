// rviz markers and the debug image overlay of the TrackerNodelet (shared with
// the demo report tool), drawn from the tracks of one frame.
#include "centerpose_track/ros/visualization.h"

#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

#include "centerpose_track/core/cuboid.h"
#include "centerpose_track/ros/conversions.h"

namespace centerpose_track {

cv::Scalar trackColourBgr(int track_id) {
  // Golden-ratio hue steps: neighbouring ids get far-apart hues.
  const double hue = std::fmod(0.1 + 0.618033988749895 * std::max(track_id, 0), 1.0);
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue * 180.0, 220, 255)), bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
  return cv::Scalar(c[0], c[1], c[2]);
}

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

void drawTracks(const std::vector<Track>& tracks, const CameraIntrinsics& camera, const std::string& class_name,
                cv::Mat* bgr) {
  auto pt = [](const Eigen::Vector2d& p) { return cv::Point2d(p.x(), p.y()); };
  constexpr int kShift = 4;  // sub-pixel drawing
  auto fixed = [&](const Eigen::Vector2d& p) {
    return cv::Point(cvRound(p.x() * (1 << kShift)), cvRound(p.y() * (1 << kShift)));
  };
  for (const Track& t : tracks) {
    const cv::Scalar colour = trackColourBgr(t.id);
    if (t.pose.valid) {
      for (const auto& e : kCuboidEdges)
        cv::line(*bgr, fixed(t.reprojected_px[e.first]), fixed(t.reprojected_px[e.second]), colour, 2, cv::LINE_AA,
                 kShift);
      // Axes from the object origin, half the height (0.5 in relative units) long.
      const Eigen::Vector3d origin = t.pose.T_camera_object.translation();
      Eigen::Vector2d o_px;
      if (camera.project(origin, &o_px)) {
        const cv::Scalar axis_colour[3] = {{0, 0, 255}, {0, 255, 0}, {255, 0, 0}};
        for (int a = 0; a < 3; ++a) {
          Eigen::Vector2d a_px;
          const Eigen::Vector3d tip = t.pose.T_camera_object * (0.5 * Eigen::Vector3d::Unit(a));
          if (camera.project(tip, &a_px)) cv::line(*bgr, fixed(o_px), fixed(a_px), axis_colour[a], 2, cv::LINE_AA, kShift);
        }
      }
    }
    // Filtered corners with their 2-sigma ellipses (per-axis std of the filter).
    for (int i = 0; i < kNumCorners; ++i) {
      const Eigen::Vector2d& s = t.corner_sigma_px[i];
      if (!std::isfinite(s.x()) || !std::isfinite(s.y())) continue;
      const cv::Size2d axes(std::min(2.0 * s.x(), 200.0), std::min(2.0 * s.y(), 200.0));
      cv::ellipse(*bgr, cv::RotatedRect(pt(t.corner_px[i]), cv::Size2f(2 * axes.width, 2 * axes.height), 0.0),
                  colour, 1, cv::LINE_AA);
      cv::circle(*bgr, fixed(t.corner_px[i]), 2 << kShift, colour, cv::FILLED, cv::LINE_AA, kShift);
    }
    char text[96];
    std::snprintf(text, sizeof(text), "%s %d %.2f", class_name.c_str(), t.id, t.score);
    const cv::Point at(cvRound(t.box_px[0]), std::max(12, cvRound(t.box_px[1]) - 4));
    cv::putText(*bgr, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
    cv::putText(*bgr, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.5, colour, 1, cv::LINE_AA);
  }
}

}  // namespace centerpose_track
