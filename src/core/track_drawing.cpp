// The debug image overlay of the tracks (track_drawing.h): what the nodelet's
// debug image, the demo report and track_video draw, in one place.
#include "centerpose_track/core/track_drawing.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

#include "centerpose_track/core/cuboid.h"

namespace centerpose_track {

cv::Scalar trackColourBgr(int track_id) {
  // Golden-ratio hue steps: neighbouring ids get far-apart hues.
  const double hue = std::fmod(0.1 + 0.618033988749895 * std::max(track_id, 0), 1.0);
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue * 180.0, 220, 255)), bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
  return cv::Scalar(c[0], c[1], c[2]);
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
