// Procedural textures of the synthetic scenes (issue 3): packaging prints for the
// box faces, floors, walls and ceilings, all drawn with OpenCV from one Rng.
#include "centerpose_track/render/texture_generator.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace centerpose_track {
namespace render {
namespace {

cv::Scalar randomColour(Rng& rng, double min_v = 0.0, double max_v = 255.0) {
  return cv::Scalar(rng.uniform(min_v, max_v), rng.uniform(min_v, max_v), rng.uniform(min_v, max_v));
}

// A saturated colour from a hue (0..180, OpenCV HSV), converted to BGR.
cv::Scalar hsvColour(double hue, double sat, double val) {
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(std::fmod(hue + 180.0, 180.0), sat, val)), bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
  return cv::Scalar(c[0], c[1], c[2]);
}

cv::Scalar mix(const cv::Scalar& a, const cv::Scalar& b, double t) { return a * (1.0 - t) + b * t; }

// Linear gradient from a to b along direction angle_rad.
void fillGradient(cv::Mat& img, const cv::Scalar& a, const cv::Scalar& b, double angle_rad) {
  const double dx = std::cos(angle_rad), dy = std::sin(angle_rad);
  const double span = std::abs(dx) * img.cols + std::abs(dy) * img.rows + 1e-9;
  const double offset = std::min(0.0, dx * img.cols) + std::min(0.0, dy * img.rows);
  for (int y = 0; y < img.rows; ++y) {
    cv::Vec3b* row = img.ptr<cv::Vec3b>(y);
    for (int x = 0; x < img.cols; ++x) {
      const double t = (dx * x + dy * y - offset) / span;
      for (int c = 0; c < 3; ++c) row[x][c] = cv::saturate_cast<uchar>(a[c] + (b[c] - a[c]) * t);
    }
  }
}

// Text fitted into a box of width max_w (and height max_h) at (x, y) = its left baseline.
void putFittedText(cv::Mat& img, const std::string& text, cv::Point origin, double max_w,
                   double max_h, int font, const cv::Scalar& colour, int thickness_hint) {
  int baseline = 0;
  const cv::Size s1 = cv::getTextSize(text, font, 1.0, 1, &baseline);
  double scale = std::min(max_w / std::max(1, s1.width), max_h / std::max(1, s1.height));
  scale = std::max(scale, 0.15);
  const int thickness = std::max(1, static_cast<int>(std::round(scale * thickness_hint)));
  cv::putText(img, text, origin, font, scale, colour, thickness, cv::LINE_AA);
}

// Lines of small "body text" inside rect.
void drawTextBlock(cv::Mat& img, cv::Rect rect, const cv::Scalar& colour, Rng& rng) {
  const double line_h = std::max(4.0, rect.height / rng.uniform(4.0, 12.0));
  for (double y = rect.y + line_h; y < rect.y + rect.height; y += line_h * 1.35) {
    std::string line;
    while (static_cast<int>(line.size()) < rng.uniformInt(8, 22)) line += randomWord(rng, rng.uniformInt(2, 7)) + " ";
    const double w = rect.width * rng.uniform(0.6, 1.0);
    if (line_h < 7.0) {  // too small to read: a grey bar, as a camera would see it
      cv::line(img, cv::Point(rect.x, int(y - line_h / 3)), cv::Point(int(rect.x + w), int(y - line_h / 3)),
               colour, std::max(1, int(line_h / 3)), cv::LINE_AA);
    } else {
      putFittedText(img, line, cv::Point(rect.x, int(y)), w, line_h, cv::FONT_HERSHEY_PLAIN, colour, 1);
    }
  }
}

// A logo: a few overlapping shapes (circle, ellipse, star, polygon, ring).
void drawLogo(cv::Mat& img, cv::Point2d centre, double radius, const PackageDesign& d, Rng& rng) {
  const int shapes = rng.uniformInt(1, 3);
  for (int s = 0; s < shapes; ++s) {
    const cv::Scalar colour = s == 0 ? d.accent : (s == 1 ? d.accent2 : d.text);
    const double r = radius * rng.uniform(0.45, 1.0);
    const cv::Point2d c = centre + cv::Point2d(rng.uniform(-0.3, 0.3) * radius, rng.uniform(-0.3, 0.3) * radius);
    const int kind = rng.uniformInt(0, 4);
    if (kind == 0) {
      cv::circle(img, c, int(r), colour, -1, cv::LINE_AA);
    } else if (kind == 1) {
      cv::ellipse(img, c, cv::Size(int(r), int(r * rng.uniform(0.4, 0.8))), rng.uniform(-30, 30), 0, 360,
                  colour, -1, cv::LINE_AA);
    } else if (kind == 2 || kind == 3) {
      const int n = rng.uniformInt(3, 8);
      const bool star = kind == 2;
      std::vector<cv::Point> pts;
      const double phase = rng.uniform(0, 6.28);
      for (int i = 0; i < n * (star ? 2 : 1); ++i) {
        const double a = phase + i * 3.14159265 / (star ? n : n / 2.0);
        const double rr = (star && (i % 2)) ? r * 0.45 : r;
        pts.emplace_back(int(c.x + rr * std::cos(a)), int(c.y + rr * std::sin(a)));
      }
      cv::fillPoly(img, std::vector<std::vector<cv::Point>>{pts}, colour, cv::LINE_AA);
    } else {
      cv::circle(img, c, int(r), colour, std::max(2, int(r * 0.2)), cv::LINE_AA);
    }
  }
}

void drawBarcode(cv::Mat& img, cv::Rect rect, Rng& rng) {
  cv::rectangle(img, rect, cv::Scalar(250, 250, 250), -1);
  int x = rect.x + 2;
  while (x < rect.x + rect.width - 3) {
    const int w = rng.uniformInt(1, 3);
    if (rng.chance(0.55)) cv::rectangle(img, cv::Rect(x, rect.y + 2, w, rect.height - 4), cv::Scalar(20, 20, 20), -1);
    x += w;
  }
}

// "Product photo": a bowl of blobs or a fruit-like cluster, shaded.
void drawProductPicture(cv::Mat& img, cv::Point2d centre, double radius, Rng& rng) {
  const cv::Scalar bowl = randomColour(rng, 120, 255);
  cv::ellipse(img, centre, cv::Size(int(radius), int(radius * 0.55)), 0, 0, 180, bowl * 0.8, -1, cv::LINE_AA);
  const cv::Scalar food = randomColour(rng, 40, 230);
  const int n = rng.uniformInt(8, 25);
  for (int i = 0; i < n; ++i) {
    const cv::Point2d p = centre + cv::Point2d(rng.uniform(-0.85, 0.85) * radius, rng.uniform(-0.45, 0.1) * radius);
    const double r = radius * rng.uniform(0.08, 0.2);
    cv::circle(img, p, int(r), mix(food, cv::Scalar(255, 255, 255), rng.uniform(0, 0.3)), -1, cv::LINE_AA);
    cv::circle(img, p - cv::Point2d(r * 0.3, r * 0.3), std::max(1, int(r * 0.3)), mix(food, cv::Scalar(255, 255, 255), 0.6), -1, cv::LINE_AA);
  }
}

// Multiplies by a smooth field, a print's ink variation or a wall's uneven light.
void modulate(cv::Mat& img, double amplitude, int cells, uint64_t seed) {
  cv::Mat field = smoothNoise(img.size(), cells, cells, seed);
  cv::Mat gain;
  field.convertTo(gain, CV_32F, 2.0 * amplitude, 1.0 - amplitude);
  cv::Mat f;
  img.convertTo(f, CV_32FC3);
  cv::Mat gain3;
  cv::merge(std::vector<cv::Mat>{gain, gain, gain}, gain3);
  cv::multiply(f, gain3, f);
  f.convertTo(img, CV_8UC3);
}

}  // namespace

std::string randomWord(Rng& rng, int length) {
  static const char* kLetters = "ABCDEFGHIJKLMNOPRSTUVWYZAEIOU";
  std::string w;
  for (int i = 0; i < length; ++i) w += kLetters[rng.uniformInt(0, 28)];
  return w;
}

cv::Mat smoothNoise(cv::Size size_px, int cells_x, int cells_y, uint64_t seed) {
  cv::Mat small(std::max(2, cells_y), std::max(2, cells_x), CV_32F);
  cv::RNG cv_rng(seed);
  cv_rng.fill(small, cv::RNG::UNIFORM, 0.0, 1.0);
  cv::Mat big;
  cv::resize(small, big, size_px, 0, 0, cv::INTER_CUBIC);
  return big;
}

void addPixelNoise(cv::Mat& image_bgr, double sigma, uint64_t seed) {
  cv::Mat noise(image_bgr.size(), CV_16SC3);
  cv::RNG cv_rng(seed);
  cv_rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
  cv::Mat out;
  cv::add(image_bgr, noise, out, cv::noArray(), CV_8UC3);
  image_bgr = out;
}

PackageDesign samplePackageDesign(Rng& rng) {
  PackageDesign d;
  const double hue = rng.uniform(0, 180);
  const bool pale = rng.chance(0.3);
  d.base = pale ? hsvColour(hue, rng.uniform(10, 60), rng.uniform(200, 250))
                : hsvColour(hue, rng.uniform(120, 255), rng.uniform(90, 240));
  d.background2 = hsvColour(hue + rng.uniform(-15, 15), rng.uniform(80, 255), rng.uniform(60, 255));
  d.accent = hsvColour(hue + rng.uniform(40, 140), rng.uniform(150, 255), rng.uniform(150, 255));
  d.accent2 = hsvColour(hue + rng.uniform(-90, 90), rng.uniform(0, 255), rng.uniform(100, 255));
  d.text = rng.chance(0.5) ? cv::Scalar(250, 250, 250) : cv::Scalar(25, 25, 30);
  static const int kFonts[] = {cv::FONT_HERSHEY_SIMPLEX, cv::FONT_HERSHEY_DUPLEX, cv::FONT_HERSHEY_COMPLEX,
                               cv::FONT_HERSHEY_TRIPLEX, cv::FONT_HERSHEY_SCRIPT_SIMPLEX};
  d.font = kFonts[rng.uniformInt(0, 4)];
  d.style = rng.uniformInt(0, 2);
  d.noise_seed = rng.childSeed();
  return d;
}

cv::Mat makeBoxFaceTexture(cv::Size size, BoxFaceRole role, const PackageDesign& d, Rng& rng) {
  cv::Mat img(size, CV_8UC3);
  const double W = size.width, H = size.height;
  if (role == BoxFaceRole::kFront || role == BoxFaceRole::kBack) {
    fillGradient(img, d.base, mix(d.base, d.background2, rng.uniform(0.3, 1.0)), rng.uniform(0, 6.28));
    // 1. Bands or stripes behind everything.
    const int bands = rng.uniformInt(0, 3);
    for (int b = 0; b < bands; ++b) {
      const double y0 = rng.uniform(0, H), th = rng.uniform(0.03, 0.2) * H, slope = rng.uniform(-0.4, 0.4) * W;
      std::vector<cv::Point> band = {cv::Point(0, int(y0)), cv::Point(int(W), int(y0 + slope)),
                                     cv::Point(int(W), int(y0 + slope + th)), cv::Point(0, int(y0 + th))};
      cv::fillConvexPoly(img, band, b % 2 ? d.accent2 : mix(d.accent, d.base, 0.3), cv::LINE_AA);
    }
    if (role == BoxFaceRole::kFront) {
      // 2. Brand name, logo and product picture, placed by the design's style.
      const double title_y = d.style == 1 ? 0.55 * H : 0.22 * H;
      const std::string brand = randomWord(rng, rng.uniformInt(3, 8));
      cv::rectangle(img, cv::Rect(int(0.05 * W), int(title_y - 0.16 * H), int(0.9 * W), int(0.2 * H)),
                    mix(d.accent, d.base, 0.5), rng.chance(0.5) ? -1 : 2, cv::LINE_AA);
      putFittedText(img, brand, cv::Point(int(0.08 * W), int(title_y)), 0.84 * W, 0.14 * H, d.font, d.text, 3);
      drawLogo(img, cv::Point2d(rng.uniform(0.2, 0.8) * W, (d.style == 1 ? 0.2 : 0.45) * H),
               0.18 * std::min(W, H) * rng.uniform(0.7, 1.5), d, rng);
      if (rng.chance(0.7)) drawProductPicture(img, cv::Point2d(0.5 * W, 0.78 * H), 0.3 * W, rng);
      putFittedText(img, randomWord(rng, 5) + " " + randomWord(rng, 4), cv::Point(int(0.1 * W), int(0.95 * H)),
                    0.6 * W, 0.05 * H, cv::FONT_HERSHEY_SIMPLEX, d.text, 2);
    } else {
      drawTextBlock(img, cv::Rect(int(0.08 * W), int(0.1 * H), int(0.84 * W), int(0.4 * H)), d.text, rng);
      drawLogo(img, cv::Point2d(0.3 * W, 0.7 * H), 0.15 * std::min(W, H), d, rng);
      if (rng.chance(0.5)) drawBarcode(img, cv::Rect(int(0.55 * W), int(0.75 * H), int(0.35 * W), int(0.15 * H)), rng);
    }
  } else if (role == BoxFaceRole::kSide) {
    fillGradient(img, d.base, mix(d.base, d.background2, rng.uniform(0.0, 0.6)), rng.uniform(0, 6.28));
    // Nutrition-style table, a logo strip, sometimes a barcode.
    const cv::Rect table(int(0.1 * W), int(0.3 * H), int(0.8 * W), int(0.45 * H));
    cv::rectangle(img, table, cv::Scalar(245, 245, 245), -1);
    cv::rectangle(img, table, cv::Scalar(20, 20, 20), std::max(1, int(W / 80)));
    for (int r = 1; r < 8; ++r)
      cv::line(img, cv::Point(table.x, table.y + r * table.height / 8),
               cv::Point(table.x + table.width, table.y + r * table.height / 8), cv::Scalar(30, 30, 30), 1);
    drawTextBlock(img, cv::Rect(table.x + 3, table.y, table.width - 6, table.height), cv::Scalar(30, 30, 30), rng);
    putFittedText(img, randomWord(rng, rng.uniformInt(3, 7)), cv::Point(int(0.1 * W), int(0.2 * H)), 0.8 * W,
                  0.12 * H, d.font, d.text, 2);
    if (rng.chance(0.5)) drawBarcode(img, cv::Rect(int(0.2 * W), int(0.8 * H), int(0.6 * W), int(0.12 * H)), rng);
    else drawLogo(img, cv::Point2d(0.5 * W, 0.87 * H), 0.1 * std::min(W, H), d, rng);
  } else {
    img.setTo(mix(d.base, cv::Scalar(200, 200, 200), rng.uniform(0.0, 0.4)));
    // Glued flaps: a seam across the middle and a few small prints.
    const cv::Scalar seam = mix(d.base, cv::Scalar(0, 0, 0), 0.35);
    cv::line(img, cv::Point(0, int(H / 2)), cv::Point(int(W), int(H / 2)), seam, std::max(1, int(H / 40)), cv::LINE_AA);
    drawTextBlock(img, cv::Rect(int(0.1 * W), int(0.1 * H), int(0.5 * W), int(0.3 * H)), d.text, rng);
  }
  // Cardboard edges: a thin darker rim where the board folds.
  cv::rectangle(img, cv::Rect(0, 0, size.width, size.height), mix(d.base, cv::Scalar(0, 0, 0), 0.25),
                std::max(1, int(std::min(W, H) / 100)));
  modulate(img, 0.06, 6, rng.childSeed());
  addPixelNoise(img, 3.0, rng.childSeed());
  return img;
}

cv::Mat makeFloorTexture(cv::Size size, double px_per_m, Rng& rng) {
  cv::Mat img(size, CV_8UC3);
  const int kind = rng.uniformInt(0, 3);
  const cv::Scalar base = kind == 0 ? hsvColour(rng.uniform(8, 22), rng.uniform(80, 200), rng.uniform(70, 200))
                                    : hsvColour(rng.uniform(0, 180), rng.uniform(0, 110), rng.uniform(60, 230));
  if (kind == 0) {  // wood planks
    img.setTo(base);
    const double plank_w = rng.uniform(0.08, 0.22) * px_per_m;
    const double plank_l = rng.uniform(0.8, 2.0) * px_per_m;
    cv::Mat grain = smoothNoise(size, 6, std::max(2, int(size.height / 6.0)), rng.childSeed());
    int row = 0;
    for (double y = 0; y < size.height; y += plank_w, ++row) {
      double x = -rng.uniform(0, plank_l);
      while (x < size.width) {
        const double l = plank_l * rng.uniform(0.6, 1.2);
        const cv::Scalar c = base * rng.uniform(0.75, 1.2);
        cv::rectangle(img, cv::Rect(int(x), int(y), int(l), int(plank_w) + 1), c, -1);
        cv::line(img, cv::Point(int(x), int(y)), cv::Point(int(x), int(y + plank_w)), base * 0.5, 1);
        x += l;
      }
      cv::line(img, cv::Point(0, int(y)), cv::Point(size.width, int(y)), base * 0.45, std::max(1, int(px_per_m / 300)));
    }
    cv::Mat g8;
    grain.convertTo(g8, CV_8U, 60, 0);
    cv::Mat g3;
    cv::cvtColor(g8, g3, cv::COLOR_GRAY2BGR);
    cv::subtract(img, g3 * 0.5, img);
  } else if (kind == 1) {  // tiles
    const double tile = rng.uniform(0.2, 0.6) * px_per_m;
    const cv::Scalar grout = rng.chance(0.5) ? base * 0.6 : cv::Scalar(200, 200, 200);
    img.setTo(grout);
    const cv::Scalar second = rng.chance(0.25) ? hsvColour(rng.uniform(0, 180), rng.uniform(0, 90), rng.uniform(40, 240)) : base;
    for (int ty = 0; ty * tile < size.height; ++ty)
      for (int tx = 0; tx * tile < size.width; ++tx) {
        const cv::Scalar c = ((tx + ty) % 2 ? second : base) * rng.uniform(0.9, 1.1);
        const int gap = std::max(1, int(tile * 0.03));
        cv::rectangle(img, cv::Rect(int(tx * tile) + gap, int(ty * tile) + gap, int(tile) - 2 * gap, int(tile) - 2 * gap), c, -1);
      }
    modulate(img, 0.1, 20, rng.childSeed());
  } else {  // carpet or concrete: layered noise
    img.setTo(base);
    modulate(img, 0.25, 8, rng.childSeed());
    modulate(img, 0.12, 60, rng.childSeed());
  }
  // Rugs, sheets of paper and magazines: flat things that are not boxes.
  const int clutter = rng.uniformInt(0, 5);
  for (int i = 0; i < clutter; ++i) {
    const cv::Point2f c(float(rng.uniform(0, size.width)), float(rng.uniform(0, size.height)));
    const double sw = rng.uniform(0.15, 1.6) * px_per_m, sh = sw * rng.uniform(0.5, 1.5);
    cv::RotatedRect rect(c, cv::Size2f(float(sw), float(sh)), float(rng.uniform(0, 180)));
    cv::Point2f pts[4];
    rect.points(pts);
    std::vector<cv::Point> poly(pts, pts + 4);
    const cv::Scalar colour = rng.chance(0.4) ? cv::Scalar(235, 235, 235) : randomColour(rng, 30, 230);
    cv::fillConvexPoly(img, poly, colour, cv::LINE_AA);
    if (rng.chance(0.5)) cv::polylines(img, poly, true, randomColour(rng), std::max(2, int(sw / 30)), cv::LINE_AA);
  }
  addPixelNoise(img, 4.0, rng.childSeed());
  return img;
}

cv::Mat makeWallTexture(cv::Size size, double px_per_m, Rng& rng) {
  cv::Mat img(size, CV_8UC3);
  const cv::Scalar paint = rng.chance(0.5) ? hsvColour(rng.uniform(0, 180), rng.uniform(0, 70), rng.uniform(170, 245))
                                           : randomColour(rng, 90, 240);
  img.setTo(paint);
  if (rng.chance(0.3)) {  // wallpaper stripes
    const double period = rng.uniform(0.05, 0.3) * px_per_m;
    const cv::Scalar stripe = paint * rng.uniform(0.8, 0.95);
    for (double x = 0; x < size.width; x += period)
      cv::rectangle(img, cv::Rect(int(x), 0, std::max(1, int(period / 2)), size.height), stripe, -1);
  }
  // Posters, frames, windows and doors along the wall.
  const int items = rng.uniformInt(1, 6);
  for (int i = 0; i < items; ++i) {
    const double w = rng.uniform(0.3, 1.2) * px_per_m, h = rng.uniform(0.3, 1.2) * px_per_m;
    const int x = int(rng.uniform(0, size.width - w)), y = int(rng.uniform(0.1 * size.height, 0.6 * size.height));
    const cv::Rect r = cv::Rect(x, y, int(w), int(h)) & cv::Rect(0, 0, size.width, size.height);
    if (r.width < 4 || r.height < 4) continue;
    const int kind = rng.uniformInt(0, 2);
    if (kind == 0) {  // window: bright with bars
      cv::rectangle(img, r, cv::Scalar(245, 235, 220), -1);
      cv::rectangle(img, r, cv::Scalar(240, 240, 240), std::max(2, int(w / 20)));
      cv::line(img, cv::Point(x + r.width / 2, y), cv::Point(x + r.width / 2, y + r.height), cv::Scalar(230, 230, 230), std::max(2, int(w / 30)));
    } else {  // framed picture or poster
      cv::Mat art(r.size(), CV_8UC3);
      fillGradient(art, randomColour(rng), randomColour(rng), rng.uniform(0, 6.28));
      for (int k = 0; k < 4; ++k)
        cv::circle(art, cv::Point(rng.uniformInt(0, r.width), rng.uniformInt(0, r.height)),
                   rng.uniformInt(2, std::max(3, r.width / 3)), randomColour(rng), -1, cv::LINE_AA);
      art.copyTo(img(r));
      cv::rectangle(img, r, kind == 1 ? cv::Scalar(30, 30, 30) : randomColour(rng), std::max(2, int(w / 25)));
    }
  }
  // Skirting board along the bottom (the last rows).
  const int board = std::max(2, int(rng.uniform(0.06, 0.14) * px_per_m));
  cv::rectangle(img, cv::Rect(0, size.height - board, size.width, board),
                rng.chance(0.6) ? cv::Scalar(235, 235, 235) : paint * 0.6, -1);
  modulate(img, 0.08, 5, rng.childSeed());
  addPixelNoise(img, 2.5, rng.childSeed());
  return img;
}

cv::Mat makeCeilingTexture(cv::Size size, Rng& rng) {
  cv::Mat img(size, CV_8UC3, hsvColour(rng.uniform(0, 180), rng.uniform(0, 25), rng.uniform(215, 250)));
  modulate(img, 0.05, 4, rng.childSeed());
  return img;
}

}  // namespace render
}  // namespace centerpose_track
