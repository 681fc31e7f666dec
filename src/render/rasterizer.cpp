// Z-buffered perspective-correct quad rasteriser (issue 3). Per pixel: the ray
// r = K^-1 (u, v, 1) meets the quad's plane at (a, b) = (r.(V x O), r.(O x U)) /
// r.(U x V) and at inverse depth 1/z = r.n / O.n, all ratios of linear forms in
// (u, v), so a row costs a few additions and one division per pixel.
#include "centerpose_track/render/rasterizer.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace centerpose_track {
namespace render {

TexturePyramid::TexturePyramid(const cv::Mat& image_bgr, int max_levels) {
  levels.push_back(image_bgr);
  while (static_cast<int>(levels.size()) < max_levels && levels.back().cols > 4 && levels.back().rows > 4) {
    cv::Mat next;
    cv::resize(levels.back(), next, cv::Size((levels.back().cols + 1) / 2, (levels.back().rows + 1) / 2), 0, 0,
               cv::INTER_AREA);
    levels.push_back(next);
  }
}

void Rasterizer::begin(const CameraIntrinsics& pinhole, const cv::Scalar& clear_bgr) {
  camera_ = pinhole;
  const cv::Size size(pinhole.width, pinhole.height);
  image_.create(size, CV_8UC3);
  image_.setTo(clear_bgr);
  inv_depth_.create(size, CV_32F);
  inv_depth_.setTo(0.0f);
  labels_.create(size, CV_16U);
  labels_.setTo(0);
}

namespace {

// Bilinear texel lookup with clamping; s, t in texel units of this level
// (texel centres at +0.5).
inline void sampleBilinear(const cv::Mat& tex, float s, float t, uchar* out) {
  s -= 0.5f;
  t -= 0.5f;
  int x0 = static_cast<int>(std::floor(s)), y0 = static_cast<int>(std::floor(t));
  const int fx = static_cast<int>((s - x0) * 256.0f), fy = static_cast<int>((t - y0) * 256.0f);
  const int max_x = tex.cols - 1, max_y = tex.rows - 1;
  const int x1 = std::min(std::max(x0 + 1, 0), max_x), y1 = std::min(std::max(y0 + 1, 0), max_y);
  x0 = std::min(std::max(x0, 0), max_x);
  y0 = std::min(std::max(y0, 0), max_y);
  const uchar* r0 = tex.ptr<uchar>(y0);
  const uchar* r1 = tex.ptr<uchar>(y1);
  const uchar *p00 = r0 + 3 * x0, *p01 = r0 + 3 * x1, *p10 = r1 + 3 * x0, *p11 = r1 + 3 * x1;
  for (int c = 0; c < 3; ++c) {
    const int top = p00[c] * (256 - fx) + p01[c] * fx;
    const int bottom = p10[c] * (256 - fx) + p11[c] * fx;
    out[c] = static_cast<uchar>((top * (256 - fy) + bottom * fy) >> 16);
  }
}

struct ClipVertex {
  Eigen::Vector3d p;
  double a, b;
};

}  // namespace

void Rasterizer::drawQuad(const TexturedQuad& quad, const Eigen::Isometry3d& T_camera_F, bool flat) {
  // 1. The quad in the camera frame; cull it if seen from behind.
  const Eigen::Vector3d O = T_camera_F * quad.origin;
  const Eigen::Vector3d U = T_camera_F.linear() * quad.u_axis;
  const Eigen::Vector3d V = T_camera_F.linear() * quad.v_axis;
  const Eigen::Vector3d n = V.cross(U);
  const double n_dot_O = n.dot(O);
  if (!(n_dot_O < 0.0)) return;  // camera (origin) on the back side or in the plane

  // 2. Clip the outline at the near plane to bound it on screen.
  std::vector<ClipVertex> poly = {{O, 0, 0}, {O + U, 1, 0}, {O + U + V, 1, 1}, {O + V, 0, 1}};
  if (quad.triangle) poly.erase(poly.begin() + 2);  // a tighter screen bound
  std::vector<ClipVertex> clipped;
  for (size_t i = 0; i < poly.size(); ++i) {
    const ClipVertex &p = poly[i], &q = poly[(i + 1) % poly.size()];
    const bool p_in = p.p.z() >= near_m, q_in = q.p.z() >= near_m;
    if (p_in) clipped.push_back(p);
    if (p_in != q_in) {
      const double t = (near_m - p.p.z()) / (q.p.z() - p.p.z());
      clipped.push_back({p.p + t * (q.p - p.p), p.a + t * (q.a - p.a), p.b + t * (q.b - p.b)});
    }
  }
  if (clipped.size() < 3) return;
  double min_x = 1e18, min_y = 1e18, max_x = -1e18, max_y = -1e18, area_px = 0.0, area_ab = 0.0;
  std::vector<Eigen::Vector2d> px(clipped.size());
  for (size_t i = 0; i < clipped.size(); ++i) {
    const Eigen::Vector3d& p = clipped[i].p;
    px[i] = Eigen::Vector2d(camera_.fx * p.x() / p.z() + camera_.cx, camera_.fy * p.y() / p.z() + camera_.cy);
    min_x = std::min(min_x, px[i].x());
    max_x = std::max(max_x, px[i].x());
    min_y = std::min(min_y, px[i].y());
    max_y = std::max(max_y, px[i].y());
  }
  for (size_t i = 0; i < clipped.size(); ++i) {
    const size_t j = (i + 1) % clipped.size();
    area_px += px[i].x() * px[j].y() - px[j].x() * px[i].y();
    area_ab += clipped[i].a * clipped[j].b - clipped[j].a * clipped[i].b;
  }
  const int x0 = std::max(0, static_cast<int>(std::floor(min_x)));
  const int x1 = std::min(camera_.width - 1, static_cast<int>(std::ceil(max_x)));
  const int y0 = std::max(0, static_cast<int>(std::floor(min_y)));
  const int y1 = std::min(camera_.height - 1, static_cast<int>(std::ceil(max_y)));
  if (x0 > x1 || y0 > y1) return;

  // 3. Mip level: about one texel per pixel over the visible part.
  const cv::Mat* tex = nullptr;
  double scale_level = 1.0;
  if (!flat && quad.texture && !quad.texture->levels.empty()) {
    const double texel_area = std::abs(area_ab) * quad.texel_rect.area();
    const double ratio = texel_area / std::max(1e-9, std::abs(0.5 * area_px));
    int level = static_cast<int>(std::floor(0.5 * std::log2(std::max(ratio, 1e-12)) + 0.5 + mip_bias));
    level = std::max(0, std::min(level, static_cast<int>(quad.texture->levels.size()) - 1));
    tex = &quad.texture->levels[level];
    scale_level = static_cast<double>(tex->cols) / quad.texture->levels[0].cols;
  }

  // 4. Linear forms in pixel coordinates: L . (u, v, 1) with L = K^-T l.
  const Eigen::Vector3d l_a = V.cross(O), l_b = O.cross(U), l_d = U.cross(V), l_z = n / n_dot_O;
  auto toPixel = [this](const Eigen::Vector3d& l) {
    return Eigen::Vector3d(l.x() / camera_.fx, l.y() / camera_.fy,
                           l.z() - l.x() * camera_.cx / camera_.fx - l.y() * camera_.cy / camera_.fy);
  };
  const Eigen::Vector3d A = toPixel(l_a), B = toPixel(l_b), D = toPixel(l_d), Z = toPixel(l_z);
  const double s_scale = quad.texel_rect.width * scale_level, s_off = quad.texel_rect.x * scale_level;
  const double t_scale = quad.texel_rect.height * scale_level, t_off = quad.texel_rect.y * scale_level;

  for (int v = y0; v <= y1; ++v) {
    double a_num = A.x() * x0 + A.y() * v + A.z();
    double b_num = B.x() * x0 + B.y() * v + B.z();
    double den = D.x() * x0 + D.y() * v + D.z();
    double inv_z = Z.x() * x0 + Z.y() * v + Z.z();
    float* depth_row = inv_depth_.ptr<float>(v);
    uint16_t* label_row = labels_.ptr<uint16_t>(v);
    uchar* image_row = image_.ptr<uchar>(v);
    for (int u = x0; u <= x1; ++u, a_num += A.x(), b_num += B.x(), den += D.x(), inv_z += Z.x()) {
      if (!(inv_z > depth_row[u])) continue;
      const double inv_den = 1.0 / den;
      const double a = a_num * inv_den, b = b_num * inv_den;
      if (a < 0.0 || a >= 1.0 || b < 0.0 || b >= 1.0) continue;
      if (quad.triangle && a + b >= 1.0) continue;
      depth_row[u] = static_cast<float>(inv_z);
      label_row[u] = quad.label;
      uchar* out = image_row + 3 * u;
      if (tex) {
        sampleBilinear(*tex, static_cast<float>(a * s_scale + s_off), static_cast<float>(b * t_scale + t_off), out);
      } else {
        out[0] = quad.flat_bgr[0];
        out[1] = quad.flat_bgr[1];
        out[2] = quad.flat_bgr[2];
      }
    }
  }
}

}  // namespace render
}  // namespace centerpose_track
