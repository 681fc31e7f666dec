// Packaging prints for domain-randomised boxes: a design is drawn on the box's
// unfolded net (top, front, bottom in one column; front, right, back, left in
// one row), then cut into the six faces, so whatever crosses a fold continues on
// the next face exactly as on a real printed carton.
#include "centerpose_track/render/packaging.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <opencv2/imgproc.hpp>

#include "centerpose_track/render/texture_generator.h"

namespace centerpose_track {
namespace render {
namespace {

const char* const kWords[] = {"ORGANIC", "CLASSIC", "NEW", "FRESH", "PREMIUM", "Original", "natural", "EXTRA",
                              "crunchy", "Family Pack", "500 g", "250 ml", "12 x 20 g", "with vitamins",
                              "Since 1923", "Made in EU", "GLUTEN FREE", "Recyclable", "Best before", "Ingredients",
                              "Nutrition", "per 100 g", "Energy", "Protein", "Sugar", "Keep dry", "Handle with care",
                              "THIS SIDE UP", "FRAGILE", "Tea", "Cereal", "Cookies", "Shoes", "Toys", "Tools",
                              "Electronics", "Kitchen", "Coffee", "Rice", "Pasta", "Soap", "Batteries", "Lamp"};
constexpr int kNumWords = sizeof(kWords) / sizeof(kWords[0]);

cv::Scalar randomColour(Rng& rng, double lo = 0, double hi = 255) {
  return cv::Scalar(rng.uniform(lo, hi), rng.uniform(lo, hi), rng.uniform(lo, hi));
}

std::string phrase(Rng& rng, int words) {
  std::string s;
  for (int i = 0; i < words; ++i) {
    if (i) s += " ";
    s += rng.chance(0.7) ? kWords[rng.uniformInt(0, kNumWords - 1)] : randomWord(rng, rng.uniformInt(3, 8));
  }
  return s;
}

// Alpha-blends a BGRA picture onto img at top-left (clipped).
void blendPicture(cv::Mat& img, const cv::Mat& bgra, cv::Point at) {
  const cv::Rect dst = cv::Rect(at, bgra.size()) & cv::Rect(0, 0, img.cols, img.rows);
  if (dst.area() <= 0) return;
  const cv::Rect src(dst.x - at.x, dst.y - at.y, dst.width, dst.height);
  for (int y = 0; y < dst.height; ++y) {
    const cv::Vec4b* s = bgra.ptr<cv::Vec4b>(src.y + y) + src.x;
    cv::Vec3b* d = img.ptr<cv::Vec3b>(dst.y + y) + dst.x;
    for (int x = 0; x < dst.width; ++x) {
      const int a = s[x][3];
      for (int c = 0; c < 3; ++c) d[x][c] = uchar((s[x][c] * a + d[x][c] * (255 - a)) / 255);
    }
  }
}

void drawBars(cv::Mat& img, cv::Rect r, Rng& rng) {
  cv::rectangle(img, r, cv::Scalar(250, 250, 250), -1);
  const int unit = std::max(1, r.width / 95);  // EAN-13 is 95 modules wide
  for (int x = r.x + 3 * unit; x < r.x + r.width - 3 * unit;) {
    const int w = unit * rng.uniformInt(1, 3);
    if (rng.chance(0.5)) cv::rectangle(img, cv::Rect(x, r.y + 2, w, std::max(1, r.height * 4 / 5 - 2)), cv::Scalar(15, 15, 15), -1);
    x += w;
  }
}

void drawLogoShape(cv::Mat& img, cv::Point2d c, double r, const cv::Scalar& a, const cv::Scalar& b, Rng& rng) {
  const int kind = rng.uniformInt(0, 3);
  if (kind == 0) {
    cv::circle(img, c, int(r), a, -1, cv::LINE_AA);
    cv::circle(img, c, int(r * 0.6), b, -1, cv::LINE_AA);
  } else if (kind == 1) {
    std::vector<cv::Point> pts;
    const int n = rng.uniformInt(5, 8);
    for (int i = 0; i < 2 * n; ++i) {
      const double ang = i * 3.14159265 / n, rr = (i % 2) ? 0.45 * r : r;
      pts.emplace_back(int(c.x + rr * std::cos(ang)), int(c.y + rr * std::sin(ang)));
    }
    cv::fillPoly(img, std::vector<std::vector<cv::Point>>{pts}, a, cv::LINE_AA);
  } else if (kind == 2) {
    cv::ellipse(img, c, cv::Size(int(r), int(r * 0.55)), rng.uniform(-25, 25), 0, 360, a, -1, cv::LINE_AA);
    cv::ellipse(img, c, cv::Size(int(r), int(r * 0.55)), 0, 0, 360, b, std::max(1, int(r / 8)), cv::LINE_AA);
  } else {
    cv::rectangle(img, cv::Rect(int(c.x - r), int(c.y - 0.6 * r), int(2 * r), int(1.2 * r)), a, -1, cv::LINE_AA);
    cv::line(img, cv::Point(int(c.x - r), int(c.y + 0.6 * r)), cv::Point(int(c.x + r), int(c.y - 0.6 * r)), b,
             std::max(1, int(r / 5)), cv::LINE_AA);
  }
}

}  // namespace

int drawPrintedText(cv::Mat& img, const std::string& text, cv::Point origin, int height_px, const cv::Scalar& colour,
                    const PhotoLibrary* photos, size_t font_pick) {
  if (photos && photos->fontCount() > 0) {
    const size_t font = font_pick % photos->fontCount();
    if (photos->putText(img, text, origin, height_px, colour, font)) return photos->textWidth(text, height_px, font);
  }
  const int font = cv::FONT_HERSHEY_SIMPLEX + int(font_pick % 4);
  int baseline = 0;
  const cv::Size s = cv::getTextSize(text, font, 1.0, 1, &baseline);
  const double scale = height_px / double(std::max(1, s.height));
  cv::putText(img, text, origin, font, scale, colour, std::max(1, int(scale * 1.5)), cv::LINE_AA);
  return int(s.width * scale);
}

std::vector<cv::Mat> makePackagingTextures(const Eigen::Vector3d& dims, double texels_per_m, const PhotoLibrary* photos,
                                           Rng& rng) {
  // Texel density: at most 640 texels along the longest side.
  const double ppm = std::min(texels_per_m, 640.0 / dims.maxCoeff());
  const int W = std::max(8, int(std::lround(dims.x() * ppm))), H = std::max(8, int(std::lround(dims.y() * ppm)));
  const int D = std::max(8, int(std::lround(dims.z() * ppm)));
  const cv::Size net_size(2 * W + 2 * D, D + H + D);
  const cv::Rect front(0, D, W, H), right(W, D, D, H), back(W + D, D, W, H), left(2 * W + D, D, D, H);
  const cv::Rect top(0, 0, W, D), bottom(0, D + H, W, D);
  const cv::Rect band_row(0, D, net_size.width, H), band_col(0, 0, W, net_size.height);
  cv::Mat net(net_size, CV_8UC3);
  const PhotoLibrary* lib = photos && !photos->empty() ? photos : nullptr;

  // 1. Ground: a printed colour, a gradient, or a photo texture (cardboard, paper, wood).
  const cv::Scalar base = randomColour(rng, 20, 250), accent = randomColour(rng), ink = rng.chance(0.5)
                                                                                       ? cv::Scalar(245, 245, 245)
                                                                                       : cv::Scalar(20, 20, 25);
  const int ground = rng.uniformInt(0, 2);
  if (ground == 2 && lib && lib->count(PhotoKind::kSurface) > 0) {
    cv::Mat photo = lib->sample(PhotoKind::kSurface, net_size, rng);
    if (!photo.empty()) photo.copyTo(net);
    else net.setTo(base);
  } else if (ground == 1) {
    cv::Mat strip(1, 2, CV_8UC3);
    strip.at<cv::Vec3b>(0, 0) = cv::Vec3b(uchar(base[0]), uchar(base[1]), uchar(base[2]));
    strip.at<cv::Vec3b>(0, 1) = cv::Vec3b(uchar(accent[0]), uchar(accent[1]), uchar(accent[2]));
    cv::resize(strip, net, net_size, 0, 0, cv::INTER_LINEAR);
  } else {
    net.setTo(base);
  }
  // 2. Colour bands around the box (through front, right, back, left) and over it
  //    (top, front, bottom): they run over every fold they meet.
  const int bands = rng.uniformInt(0, 3);
  for (int b = 0; b < bands; ++b) {
    const cv::Scalar colour = b % 2 ? accent : randomColour(rng);
    if (rng.chance(0.6)) {
      const int y = band_row.y + int(rng.uniform(0, 0.9) * H), t = std::max(2, int(rng.uniform(0.04, 0.25) * H));
      const int slope = int(rng.uniform(-0.3, 0.3) * H);
      std::vector<cv::Point> poly = {{0, y}, {net_size.width, y + slope}, {net_size.width, y + slope + t}, {0, y + t}};
      cv::fillConvexPoly(net, poly, colour, cv::LINE_AA);
    } else {
      const int x = int(rng.uniform(0, 0.9) * W), t = std::max(2, int(rng.uniform(0.05, 0.3) * W));
      cv::rectangle(net, cv::Rect(x, 0, t, net_size.height), colour, -1);
    }
  }
  // 3. A photo panel on the front, sometimes wrapping onto the right side or
  //    over the top edge; another on the back.
  if (lib && lib->count(PhotoKind::kScene) > 0 && rng.chance(0.7)) {
    const bool wrap = rng.chance(0.35);
    const double fw = rng.uniform(0.4, 0.95), fh = rng.uniform(0.3, 0.7);
    cv::Rect r(int(rng.uniform(0, 1 - fw) * W), D + int(rng.uniform(0, 1 - fh) * H), int(fw * W), int(fh * H));
    if (wrap) r.width += int(rng.uniform(0.3, 0.9) * D);
    if (rng.chance(0.2)) {  // over the top edge
      r.y = int(rng.uniform(0.3, 0.9) * D);
      r.height = D - r.y + int(fh * H);
    }
    r &= cv::Rect(0, 0, net_size.width, net_size.height);
    if (r.width > 2 && r.height > 2) {
      cv::Mat p = lib->sample(PhotoKind::kScene, r.size(), rng);
      if (!p.empty()) p.copyTo(net(r));
    }
  }
  if (lib && lib->count(PhotoKind::kScene) > 0 && rng.chance(0.4)) {
    const cv::Rect r(back.x + W / 8, back.y + H / 2, W * 3 / 4, H * 2 / 5);
    cv::Mat p = lib->sample(PhotoKind::kScene, r.size(), rng);
    if (!p.empty()) p.copyTo(net(r));
  }
  // 4. Pictures of objects (cut-outs) printed on the faces.
  const int pictures = lib && lib->count(PhotoKind::kObject) > 0 ? rng.uniformInt(0, 3) : 0;
  for (int i = 0; i < pictures; ++i) {
    const cv::Rect face = i == 0 ? front : (rng.chance(0.5) ? back : (rng.chance(0.5) ? right : top));
    const int side = std::max(8, int(std::min(face.width, face.height) * rng.uniform(0.35, 0.9)));
    cv::Mat pic = lib->sample(PhotoKind::kObject, cv::Size(side, side), rng);
    const cv::Point at(face.x + int(rng.uniform(-0.1, 1.0) * (face.width - side * 0.8)),
                       face.y + int(rng.uniform(-0.1, 1.0) * (face.height - side * 0.8)));
    if (!pic.empty()) blendPicture(net, pic, at);
  }
  if (!lib || rng.chance(0.3)) {  // a drawn "product photo": fruit on a plate
    const cv::Point2d c(front.x + W * rng.uniform(0.3, 0.7), front.y + H * rng.uniform(0.55, 0.8));
    const double r = 0.25 * std::min(W, H);
    cv::ellipse(net, c, cv::Size(int(r * 1.3), int(r * 0.5)), 0, 0, 360, randomColour(rng, 150, 255), -1, cv::LINE_AA);
    const cv::Scalar food = randomColour(rng, 30, 230);
    for (int k = 0; k < 12; ++k)
      cv::circle(net, c + cv::Point2d(rng.uniform(-r, r), rng.uniform(-0.6 * r, 0.1 * r)), std::max(1, int(r * rng.uniform(0.12, 0.3))),
                 food * rng.uniform(0.7, 1.2), -1, cv::LINE_AA);
  }
  // 5. Logo and brand name on the front, the name sometimes over the fold to the top.
  const size_t font = size_t(rng.uniformInt(0, 1 << 20));
  drawLogoShape(net, cv::Point2d(front.x + W * rng.uniform(0.2, 0.8), front.y + H * rng.uniform(0.15, 0.4)),
                0.14 * std::min(W, H) * rng.uniform(0.7, 1.5), accent, ink, rng);
  const std::string brand = rng.chance(0.5) ? randomWord(rng, rng.uniformInt(3, 8)) : phrase(rng, 1);
  const int brand_h = std::max(4, int(std::min(0.22 * H, 1.6 * W / std::max<size_t>(3, brand.size())) * rng.uniform(0.6, 1.0)));
  const int brand_y = rng.chance(0.15) ? D + brand_h / 3 : D + int(H * rng.uniform(0.2, 0.6));
  drawPrintedText(net, brand, cv::Point(int(W * rng.uniform(0.03, 0.2)), brand_y), brand_h, ink, lib, font);
  drawPrintedText(net, phrase(rng, rng.uniformInt(1, 3)), cv::Point(int(W * 0.06), D + int(H * 0.93)),
                  std::max(3, int(H * 0.05)), ink, lib, font + 1);
  // A slogan that runs from the front around onto the right side.
  if (rng.chance(0.35))
    drawPrintedText(net, phrase(rng, 3), cv::Point(int(W * rng.uniform(0.4, 0.7)), D + int(H * rng.uniform(0.65, 0.85))),
                    std::max(3, int(H * rng.uniform(0.05, 0.1))), accent, lib, font + 2);
  // 6. Sides and back: lines of text, a nutrition table, barcodes.
  for (const cv::Rect& f : {right, left, back}) {
    const int line_h = std::max(3, int(std::min(f.height / 14.0, f.width / 9.0)));
    const int lines = rng.uniformInt(2, 8);
    const int y0 = f.y + int(f.height * rng.uniform(0.05, 0.4));
    for (int l = 0; l < lines && y0 + (l + 1) * line_h * 1.4 < f.y + f.height; ++l)
      drawPrintedText(net, phrase(rng, rng.uniformInt(1, 4)), cv::Point(f.x + f.width / 12, int(y0 + (l + 1) * line_h * 1.4)),
                      line_h, ink, lib, font + 3);
    if (rng.chance(0.4)) {
      const cv::Rect table(f.x + f.width / 10, f.y + f.height * 11 / 20, f.width * 4 / 5, f.height / 3);
      cv::rectangle(net, table, cv::Scalar(245, 245, 245), -1);
      for (int r = 0; r <= 6; ++r)
        cv::line(net, cv::Point(table.x, table.y + r * table.height / 6), cv::Point(table.x + table.width, table.y + r * table.height / 6),
                 cv::Scalar(30, 30, 30), 1);
    }
    if (rng.chance(0.45)) {
      const int bw = std::max(12, int(f.width * rng.uniform(0.3, 0.6))), bh = std::max(6, int(bw * 0.5));
      drawBars(net, cv::Rect(f.x + int(rng.uniform(0.05, 0.9) * std::max(1, f.width - bw)), f.y + f.height - bh - f.height / 20, bw, bh) &
                        cv::Rect(0, 0, net_size.width, net_size.height),
               rng);
    }
  }
  if (rng.chance(0.5)) drawBars(net, cv::Rect(bottom.x + W / 4, bottom.y + D / 4, W / 2, D / 2), rng);
  // 7. Cut the net into faces: fold shading, ink variation, noise.
  std::vector<cv::Mat> faces;
  for (const cv::Rect& r : {front, back, right, left, top, bottom}) {
    cv::Mat face = net(r).clone();
    cv::rectangle(face, cv::Rect(0, 0, face.cols, face.rows), cv::Scalar(0, 0, 0) + base * 0.6, 1);
    addPixelNoise(face, 2.5, rng.childSeed());
    faces.push_back(face);
  }
  return faces;
}

}  // namespace render
}  // namespace centerpose_track
