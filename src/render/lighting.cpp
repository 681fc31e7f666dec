// Baked lighting of the domain-randomised scenes: a few coloured distant lights
// plus ambient, diffuse and highlight per texel on a coarse grid (a face spans
// a small angle, so light changes slowly over it), and planar shadows.
#include "centerpose_track/render/lighting.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "centerpose_track/render/distractors.h"
#include "centerpose_track/render/ground_truth.h"

namespace centerpose_track {
namespace render {
namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr int kGrid = 12;  // shading samples per face side

// True if a caster blocks the ray from p towards a distant light along dir.
bool inShadow(const Eigen::Vector3d& p, const Eigen::Vector3d& dir, const LightRig& rig) {
  constexpr double kReach_m = 20.0;
  Eigen::Isometry3d T_start_world = Eigen::Isometry3d::Identity();
  T_start_world.translation() = -p;
  const Eigen::Vector3d end = kReach_m * dir;  // in the frame with the start at the origin
  for (const auto& c : rig.casters) {
    if (c->id == rig.receiver_id) continue;
    const Eigen::Vector3d to_c = c->centre_world - p;
    const double along = to_c.dot(dir);
    if (along < -c->radius_m || to_c.squaredNorm() - along * along > c->radius_m * c->radius_m) continue;
    if (c->is_box) {
      if (segmentHitsCuboid(end, T_start_world * c->T_world_box, c->box_dimensions_m)) return true;
      continue;
    }
    for (const TexturedQuad& f : c->faces)
      if (segmentHitsFace(end, f, T_start_world)) return true;
  }
  return false;
}

// Diffuse (per channel) and highlight (grey) light at a point.
void lightAt(const Eigen::Vector3d& p, const Eigen::Vector3d& n, const LightRig& rig, double gloss,
             cv::Vec3f* diffuse, float* highlight) {
  const Eigen::Vector3d view = (rig.viewpoint_world - p).normalized();
  for (int c = 0; c < 3; ++c) (*diffuse)[c] = float(rig.ambient_bgr[c]);
  *highlight = 0.0f;
  for (const LightRig::Source& s : rig.sources) {
    double lambert = std::max(0.0, n.dot(s.direction_world));
    if (lambert > 0 && !rig.casters.empty() && inShadow(p + 1e-4 * n, s.direction_world, rig)) lambert = 0.0;
    for (int c = 0; c < 3; ++c) (*diffuse)[c] += float(lambert * s.colour_bgr[c]);
    if (gloss > 0 && lambert > 0) {
      const Eigen::Vector3d h = (s.direction_world + view).normalized();
      const double spec = std::pow(std::max(0.0, n.dot(h)), 60.0);
      const double level = (s.colour_bgr[0] + s.colour_bgr[1] + s.colour_bgr[2]) / 3.0;
      *highlight += float(gloss * spec * level);
    }
  }
}
}  // namespace

LightRig sampleLightRig(int max_lights, const Eigen::Vector3d& viewpoint_world, Rng& rng) {
  LightRig rig;
  rig.viewpoint_world = viewpoint_world;
  const int n = rng.uniformInt(1, std::max(1, max_lights));
  const double total = rng.uniform(0.5, 0.9);  // diffuse share of all lights
  // Ambient: mostly neutral, sometimes tinted.
  const double amb = rng.uniform(0.3, 0.6);
  rig.ambient_bgr = cv::Scalar(amb * rng.uniform(0.85, 1.15), amb, amb * rng.uniform(0.85, 1.15));
  for (int i = 0; i < n; ++i) {
    LightRig::Source s;
    const double az = rng.uniform(0, 2 * kPi), el = rng.uniform(20, 85) * kPi / 180.0;
    s.direction_world = Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    // Warm or cool white, or (a third of the time) a clearly coloured lamp.
    const bool coloured = rng.chance(0.35);
    const double share = total * (i == 0 ? 1.0 : rng.uniform(0.2, 0.7)) / std::sqrt(double(n));
    for (int c = 0; c < 3; ++c) s.colour_bgr[c] = share * (coloured ? rng.uniform(0.3, 1.3) : rng.uniform(0.85, 1.15));
    rig.sources.push_back(s);
  }
  return rig;
}

cv::Mat shadeSurface(const cv::Mat& texture, const Eigen::Vector3d& origin, const Eigen::Vector3d& u,
                     const Eigen::Vector3d& v, const LightRig& rig, double gloss) {
  const Eigen::Vector3d n = v.cross(u).normalized();
  cv::Mat diffuse(kGrid, kGrid, CV_32FC3), highlight(kGrid, kGrid, CV_32F);
  for (int j = 0; j < kGrid; ++j)
    for (int i = 0; i < kGrid; ++i) {
      const Eigen::Vector3d p = origin + u * ((i + 0.5) / kGrid) + v * ((j + 0.5) / kGrid);
      lightAt(p, n, rig, gloss, &diffuse.at<cv::Vec3f>(j, i), &highlight.at<float>(j, i));
    }
  // 8-bit arithmetic at full size (the floor has millions of texels): the gain
  // in hundredths (up to 2.55), the highlight in grey levels.
  cv::Mat gain8, gain_big, out;
  diffuse.convertTo(gain8, CV_8UC3, 100.0);
  cv::resize(gain8, gain_big, texture.size(), 0, 0, cv::INTER_LINEAR);
  cv::multiply(texture, gain_big, out, 1.0 / 100.0);
  double max_highlight = 0;
  cv::minMaxLoc(highlight, nullptr, &max_highlight);
  if (max_highlight > 0.5 / 255.0) {
    cv::Mat h8, h_big, h3;
    highlight.convertTo(h8, CV_8U, 255.0);
    cv::resize(h8, h_big, texture.size(), 0, 0, cv::INTER_LINEAR);
    cv::cvtColor(h_big, h3, cv::COLOR_GRAY2BGR);
    cv::add(out, h3, out);
  }
  return out;
}

cv::Vec3b shadeColour(const cv::Vec3b& colour, const Eigen::Vector3d& p, const Eigen::Vector3d& n,
                      const LightRig& rig, double gloss) {
  cv::Vec3f d;
  float h = 0;
  lightAt(p, n.normalized(), rig, gloss, &d, &h);
  cv::Vec3b out;
  for (int c = 0; c < 3; ++c) out[c] = cv::saturate_cast<uchar>(colour[c] * d[c] + 255.0f * h);
  return out;
}

void bakePlaneShadows(const std::vector<std::vector<Eigen::Vector3d>>& casters, const LightRig& rig, double plane_z,
                      double x_min, double y_max, double ppm, cv::Mat* tex) {
  if (tex->empty()) return;
  const double lit_total = rig.ambient_bgr[1] + [&] {
    double s = 0;
    for (const auto& l : rig.sources) s += l.colour_bgr[1] * std::max(0.05, l.direction_world.z());
    return s;
  }();
  auto toTexel = [&](const Eigen::Vector3d& p) {
    return cv::Point2f(float((p.x() - x_min) * ppm), float((y_max - p.y()) * ppm));
  };
  cv::Mat shadow = cv::Mat::zeros(tex->size(), CV_32F);
  const float blur_px = float(0.015 * ppm + 1.0);
  const cv::Rect whole(0, 0, tex->cols, tex->rows);
  cv::Rect used;  // where any shadow falls: only there is the texture touched
  for (const auto& pts : casters) {
    if (pts.empty()) continue;
    // Each light's shadow outline, with the depth of the light it takes away.
    std::vector<std::vector<cv::Point>> polys;
    std::vector<double> depths;
    std::vector<cv::Point> all;
    for (const auto& l : rig.sources) {
      std::vector<cv::Point2f> cast, hull;
      for (const Eigen::Vector3d& p : pts) {
        const double h = std::max(0.0, p.z() - plane_z);
        cast.push_back(toTexel(p - (h / std::max(0.08, l.direction_world.z())) * l.direction_world));
      }
      cv::convexHull(cast, hull);
      polys.emplace_back();
      for (const auto& q : hull) polys.back().emplace_back(q), all.emplace_back(q);
      depths.push_back(l.colour_bgr[1] * std::max(0.05, l.direction_world.z()) / std::max(1e-6, lit_total));
    }
    // Contact shadow: the footprint (vertices near the plane), grown a little.
    std::vector<cv::Point2f> foot, foot_hull;
    for (const Eigen::Vector3d& p : pts)
      if (p.z() - plane_z < 0.01) foot.push_back(toTexel(p));
    std::vector<cv::Point> contact;
    if (foot.size() >= 3) {
      cv::convexHull(foot, foot_hull);
      cv::Point2f c(0, 0);
      for (auto& q : foot_hull) c += q;
      c *= 1.0f / foot_hull.size();
      for (auto& q : foot_hull) contact.emplace_back(c + (q - c) * 1.1f), all.emplace_back(contact.back());
    }
    if (all.empty()) continue;
    const cv::Rect roi = cv::boundingRect(all) & whole;
    if (roi.area() <= 0) continue;
    const cv::Point shift(-roi.x, -roi.y);
    for (auto& poly : polys)
      for (auto& q : poly) q += shift;
    for (auto& q : contact) q += shift;
    cv::Mat mask = cv::Mat::zeros(roi.size(), CV_32F), one(roi.size(), CV_32F);
    for (size_t i = 0; i < polys.size(); ++i) {
      one.setTo(0);
      cv::fillConvexPoly(one, polys[i], cv::Scalar(depths[i]), cv::LINE_AA);
      mask += one;
    }
    if (!contact.empty()) {
      one.setTo(0);
      cv::fillConvexPoly(one, contact, cv::Scalar(0.4), cv::LINE_AA);
      mask = cv::max(mask, one);
    }
    cv::Mat dst = shadow(roi);
    cv::max(dst, mask, dst);
    used = used.area() > 0 ? (used | roi) : roi;
  }
  const int margin = int(std::ceil(4 * blur_px));
  used = cv::Rect(used.x - margin, used.y - margin, used.width + 2 * margin, used.height + 2 * margin) & whole;
  if (used.area() <= 0) return;
  shadow = shadow(used).clone();
  cv::Mat part = (*tex)(used);
  cv::GaussianBlur(shadow, shadow, cv::Size(0, 0), blur_px);
  cv::Mat keep = 1.0 - cv::min(shadow, 0.85), keep3, f;
  cv::merge(std::vector<cv::Mat>{keep, keep, keep}, keep3);
  part.convertTo(f, CV_32FC3);
  cv::multiply(f, keep3, f);
  f.convertTo(part, CV_8UC3);
}

}  // namespace render
}  // namespace centerpose_track
