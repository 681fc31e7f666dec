// 3D intersection-over-union of two oriented cuboids, as the Objectron
// evaluation defines it (SPEC section 7): Sutherland-Hodgman clipping of each
// box's faces against the other box, both ways.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "centerpose_track/core/cuboid.h"

namespace centerpose_track {

// A cuboid of the given dimensions (width x, height y, depth z) whose centre and
// axes are given by pose (frame <- box, rigid). Any unit, as long as both boxes
// of a comparison use the same one.
struct OrientedBox {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Vector3d dimensions{1, 1, 1};

  OrientedBox() = default;
  OrientedBox(const Eigen::Isometry3d& pose_in, const Eigen::Vector3d& dimensions_in)
      : pose(pose_in), dimensions(dimensions_in) {}

  // The 8 corners (keypoints 1..8, returned at indices 1..8; index 0 = centre).
  Keypoints3d keypoints() const;
  double volume() const { return cuboidVolume(dimensions); }
  // True if p lies inside the box or within eps of its surface.
  bool contains(const Eigen::Vector3d& p, double eps) const;
};

// Tolerance used by the IoU routines: eps = kIouRelativeEps * (largest box
// dimension); points within eps of a plane count as on it.
constexpr double kIouRelativeEps = 1e-9;

// Volume of the intersection of a and b. Every face of the intersection is a
// face of a clipped against b, or a face of b clipped against a; the volume is
// the divergence-theorem sum over those oriented polygons, a face of b that is
// coplanar (same outward normal) with a face of a being counted once.
double intersectionVolume(const OrientedBox& a, const OrientedBox& b);

// IoU = I / (V_a + V_b - I); 0 for degenerate (zero-volume) boxes.
double iou3d(const OrientedBox& a, const OrientedBox& b);

// Objectron's point set: the vertices of each box's faces clipped against the
// other box, plus the corners of each box inside the other (duplicates merged).
// Its convex hull is the intersection.
std::vector<Eigen::Vector3d> intersectionPoints(const OrientedBox& a, const OrientedBox& b);

// Volume of the convex hull of a small point set (tens of points): every plane
// through three points that has all points on one side (within eps) is a hull
// face; the volume is the sum of the pyramids from the centroid over those
// faces. O(n^4): meant for checks and small sets, not hot loops. Fewer than 4
// points or a flat set give 0.
double convexHullVolume(const std::vector<Eigen::Vector3d>& points, double eps);

// Clips a convex polygon (vertices in order) to the half-space n.x <= offset
// (Sutherland-Hodgman, one plane); points within eps of the plane are inside.
std::vector<Eigen::Vector3d> clipPolygonToHalfSpace(const std::vector<Eigen::Vector3d>& polygon,
                                                    const Eigen::Vector3d& normal, double offset,
                                                    double eps);

}  // namespace centerpose_track
