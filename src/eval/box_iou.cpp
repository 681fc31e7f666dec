// 3D IoU of oriented cuboids (SPEC section 7, the Objectron protocol): faces
// of one box clipped against the six planes of the other, both ways; the
// intersection volume from the clipped, oriented face polygons.
#include "centerpose_track/eval/box_iou.h"

#include <algorithm>
#include <cmath>

namespace centerpose_track {
namespace {

struct Plane {
  Eigen::Vector3d normal;  // outward, unit
  double offset = 0.0;     // inside: normal . x <= offset
};

bool isDegenerate(const OrientedBox& box) {
  return !(box.dimensions.minCoeff() > 0.0) || !box.dimensions.allFinite() ||
         !box.pose.matrix().allFinite();
}

double toleranceFor(const OrientedBox& a, const OrientedBox& b) {
  return kIouRelativeEps * std::max(a.dimensions.maxCoeff(), b.dimensions.maxCoeff());
}

std::array<Plane, 6> facePlanes(const OrientedBox& box) {
  std::array<Plane, 6> planes;
  const Eigen::Matrix3d R = box.pose.linear();
  const Eigen::Vector3d centre = box.pose.translation();
  for (int f = 0; f < 6; ++f) {
    const auto& n = kCuboidFaceNormals[f];
    const Eigen::Vector3d n_box(n[0], n[1], n[2]);
    const int axis = std::abs(n[0]) ? 0 : (std::abs(n[1]) ? 1 : 2);
    planes[f].normal = R * n_box;
    planes[f].offset = planes[f].normal.dot(centre) + 0.5 * box.dimensions[axis];
  }
  return planes;
}

std::vector<Eigen::Vector3d> facePolygon(const Keypoints3d& corners, int face) {
  std::vector<Eigen::Vector3d> polygon;
  for (int k : kCuboidFaces[face]) polygon.push_back(corners[k]);
  return polygon;
}

std::vector<Eigen::Vector3d> clipToBox(std::vector<Eigen::Vector3d> polygon,
                                       const std::array<Plane, 6>& planes, double eps) {
  for (const Plane& plane : planes) {
    if (polygon.empty()) break;
    polygon = clipPolygonToHalfSpace(polygon, plane.normal, plane.offset, eps);
  }
  return polygon;
}

// Signed volume of the cone from origin over an oriented polygon (fan of
// tetrahedra); positive when the polygon is counter-clockwise seen from outside.
double coneVolume(const std::vector<Eigen::Vector3d>& polygon, const Eigen::Vector3d& origin) {
  double volume = 0.0;
  for (size_t i = 1; i + 1 < polygon.size(); ++i) {
    volume += (polygon[0] - origin).dot((polygon[i] - origin).cross(polygon[i + 1] - origin));
  }
  return volume / 6.0;
}

void addUnique(const Eigen::Vector3d& p, double eps, std::vector<Eigen::Vector3d>* points) {
  for (const auto& q : *points) {
    if ((p - q).norm() <= eps) return;
  }
  points->push_back(p);
}

}  // namespace

Keypoints3d OrientedBox::keypoints() const {
  Keypoints3d kp = cuboidKeypoints(dimensions);
  for (auto& p : kp) p = pose * p;
  return kp;
}

bool OrientedBox::contains(const Eigen::Vector3d& p, double eps) const {
  const Eigen::Vector3d local = pose.linear().transpose() * (p - pose.translation());
  return (local.cwiseAbs() - 0.5 * dimensions).maxCoeff() <= eps;
}

std::vector<Eigen::Vector3d> clipPolygonToHalfSpace(const std::vector<Eigen::Vector3d>& polygon,
                                                    const Eigen::Vector3d& normal, double offset,
                                                    double eps) {
  std::vector<Eigen::Vector3d> out;
  const size_t n = polygon.size();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& cur = polygon[i];
    const Eigen::Vector3d& next = polygon[(i + 1) % n];
    const double d_cur = normal.dot(cur) - offset;
    const double d_next = normal.dot(next) - offset;
    const bool in_cur = d_cur <= eps;
    const bool in_next = d_next <= eps;
    if (in_cur) out.push_back(cur);
    // An edge that crosses the plane (beyond the tolerance band) is cut at it.
    if (in_cur != in_next && std::abs(d_cur - d_next) > 0.0) {
      const double t = d_cur / (d_cur - d_next);
      if (t > 0.0 && t < 1.0) out.push_back(cur + t * (next - cur));
    }
  }
  if (out.size() < 3) out.clear();
  return out;
}

double intersectionVolume(const OrientedBox& a, const OrientedBox& b) {
  if (isDegenerate(a) || isDegenerate(b)) return 0.0;
  // Bounding spheres apart: nothing to clip (most pairs when matching).
  if ((a.pose.translation() - b.pose.translation()).norm() >
      0.5 * (a.dimensions.norm() + b.dimensions.norm())) {
    return 0.0;
  }
  const double eps = toleranceFor(a, b);
  const Keypoints3d corners_a = a.keypoints();
  const Keypoints3d corners_b = b.keypoints();
  const std::array<Plane, 6> planes_a = facePlanes(a);
  const std::array<Plane, 6> planes_b = facePlanes(b);
  // Cone apex near the boxes keeps the triple products well conditioned.
  const Eigen::Vector3d origin = a.pose.translation();

  double volume = 0.0;
  // 1. Faces of a clipped against b: all of them count.
  for (int f = 0; f < 6; ++f) {
    volume += coneVolume(clipToBox(facePolygon(corners_a, f), planes_b, eps), origin);
  }
  // 2. Faces of b clipped against a, except those lying on a face plane of a
  //    with the same outward normal: that patch was counted in step 1. (A
  //    coplanar face with the opposite normal is a touching contact; both
  //    patches count and cancel.)
  for (int f = 0; f < 6; ++f) {
    const std::vector<Eigen::Vector3d> face = facePolygon(corners_b, f);
    bool shared = false;
    for (const Plane& plane : planes_a) {
      if (plane.normal.dot(planes_b[f].normal) <= 0.0) continue;
      shared = std::all_of(face.begin(), face.end(), [&](const Eigen::Vector3d& p) {
        return std::abs(plane.normal.dot(p) - plane.offset) <= eps;
      });
      if (shared) break;
    }
    if (!shared) volume += coneVolume(clipToBox(face, planes_a, eps), origin);
  }
  // Rounding can leave a tiny negative or over-full value at contact.
  return std::clamp(volume, 0.0, std::min(a.volume(), b.volume()));
}

double iou3d(const OrientedBox& a, const OrientedBox& b) {
  if (isDegenerate(a) || isDegenerate(b)) return 0.0;
  const double intersection = intersectionVolume(a, b);
  const double union_volume = a.volume() + b.volume() - intersection;
  if (!(union_volume > 0.0)) return 0.0;
  return std::clamp(intersection / union_volume, 0.0, 1.0);
}

std::vector<Eigen::Vector3d> intersectionPoints(const OrientedBox& a, const OrientedBox& b) {
  std::vector<Eigen::Vector3d> points;
  if (isDegenerate(a) || isDegenerate(b)) return points;
  const double eps = toleranceFor(a, b);
  const Keypoints3d corners_a = a.keypoints();
  const Keypoints3d corners_b = b.keypoints();
  const std::array<Plane, 6> planes_a = facePlanes(a);
  const std::array<Plane, 6> planes_b = facePlanes(b);
  for (int f = 0; f < 6; ++f) {
    for (const auto& p : clipToBox(facePolygon(corners_a, f), planes_b, eps)) addUnique(p, eps, &points);
    for (const auto& p : clipToBox(facePolygon(corners_b, f), planes_a, eps)) addUnique(p, eps, &points);
  }
  for (int k = 1; k < kNumKeypoints; ++k) {
    if (b.contains(corners_a[k], eps)) addUnique(corners_a[k], eps, &points);
    if (a.contains(corners_b[k], eps)) addUnique(corners_b[k], eps, &points);
  }
  return points;
}

double convexHullVolume(const std::vector<Eigen::Vector3d>& input, double eps) {
  std::vector<Eigen::Vector3d> points;
  for (const auto& p : input) addUnique(p, eps, &points);
  const size_t n = points.size();
  if (n < 4) return 0.0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : points) centroid += p;
  centroid /= double(n);

  std::vector<Plane> faces;
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      for (size_t k = j + 1; k < n; ++k) {
        Eigen::Vector3d normal = (points[j] - points[i]).cross(points[k] - points[i]);
        const double length = normal.norm();
        // Nearly collinear triples give no reliable plane.
        if (length <= eps * std::max((points[j] - points[i]).norm(), (points[k] - points[i]).norm()))
          continue;
        normal /= length;
        double offset = normal.dot(points[i]);
        // Orient outward: the centroid lies on the inner side of a hull face.
        if (normal.dot(centroid) > offset) {
          normal = -normal;
          offset = -offset;
        }
        const bool supporting = std::all_of(points.begin(), points.end(), [&](const Eigen::Vector3d& p) {
          return normal.dot(p) - offset <= eps;
        });
        if (!supporting) continue;
        const bool known = std::any_of(faces.begin(), faces.end(), [&](const Plane& f) {
          return f.normal.dot(normal) > 1.0 - 1e-9 && std::abs(f.offset - offset) <= eps;
        });
        if (!known) faces.push_back({normal, offset});
      }
    }
  }

  double volume = 0.0;
  for (const Plane& face : faces) {
    // Points on the face, in angular order about their mean (the face is convex).
    std::vector<Eigen::Vector3d> on_face;
    for (const auto& p : points) {
      if (std::abs(face.normal.dot(p) - face.offset) <= eps) on_face.push_back(p);
    }
    if (on_face.size() < 3) continue;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : on_face) mean += p;
    mean /= double(on_face.size());
    // Reference direction from the point farthest from the mean (never zero).
    const Eigen::Vector3d far = *std::max_element(
        on_face.begin(), on_face.end(), [&](const Eigen::Vector3d& p, const Eigen::Vector3d& q) {
          return (p - mean).squaredNorm() < (q - mean).squaredNorm();
        });
    const Eigen::Vector3d u = (far - mean).normalized();
    const Eigen::Vector3d v = face.normal.cross(u);
    std::sort(on_face.begin(), on_face.end(), [&](const Eigen::Vector3d& p, const Eigen::Vector3d& q) {
      return std::atan2((p - mean).dot(v), (p - mean).dot(u)) < std::atan2((q - mean).dot(v), (q - mean).dot(u));
    });
    double area = 0.0;  // counter-clockwise about the outward normal
    for (size_t i = 0; i < on_face.size(); ++i) {
      area += 0.5 * face.normal.dot((on_face[i] - mean).cross(on_face[(i + 1) % on_face.size()] - mean));
    }
    volume += area * (face.offset - face.normal.dot(centroid)) / 3.0;
  }
  return volume;
}

}  // namespace centerpose_track
