// Network input preparation, SPEC section 1: one warpAffine (the Letterbox's
// affine, linear, black border; after pyrDown halvings for frames over twice
// the input size) and one fused pass that normalises and
// transposes HWC uint8 into the NCHW float blob.
#include "centerpose_track/core/preprocess.h"

#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "centerpose_track/core/model_description.h"

namespace centerpose_track {

bool convertToBgr8(const cv::Mat& image, const std::string& encoding, cv::Mat* image_bgr, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (image.empty()) return fail("empty image");
  struct Conversion { const char* encoding; int type; int code; };
  static const Conversion kConversions[] = {
      {"bgr8", CV_8UC3, -1},
      {"rgb8", CV_8UC3, cv::COLOR_RGB2BGR},
      {"mono8", CV_8UC1, cv::COLOR_GRAY2BGR},
      {"bgra8", CV_8UC4, cv::COLOR_BGRA2BGR},
      {"rgba8", CV_8UC4, cv::COLOR_RGBA2BGR},
  };
  for (const Conversion& c : kConversions) {
    if (encoding != c.encoding) continue;
    if (image.type() != c.type) {
      return fail("encoding " + encoding + " needs " + cv::typeToString(c.type) + " but the image is " +
                  cv::typeToString(image.type()));
    }
    if (c.code < 0) {
      *image_bgr = image;  // shares the data: the network only reads it
    } else {
      cv::cvtColor(image, *image_bgr, c.code);
    }
    return true;
  }
  return fail("unsupported image encoding '" + encoding + "' (expected bgr8, rgb8, mono8, bgra8 or rgba8)");
}

Preprocessor::Preprocessor(cv::Size input_px, int output_stride, const std::array<double, 3>& mean,
                           const std::array<double, 3>& std, bool rgb)
    : input_px_(input_px), output_stride_(output_stride), rgb_(rgb) {
  if (input_px.width <= 0 || input_px.height <= 0 || output_stride <= 0)
    throw std::invalid_argument("Preprocessor: input size and stride must be > 0");
  for (int c = 0; c < 3; ++c) {
    if (!(std[c] > 0.0)) throw std::invalid_argument("Preprocessor: std must be > 0");
    // x = (p / 255 - mean) / std = p * gain + offset.
    gain_[c] = static_cast<float>(1.0 / (255.0 * std[c]));
    offset_[c] = static_cast<float>(-mean[c] / std[c]);
  }
}

Preprocessor::Preprocessor(const ModelDescription& description)
    : Preprocessor(cv::Size(description.input_width, description.input_height), description.output_stride,
                   description.mean, description.std, description.channel_order_rgb) {}

const cv::Mat& Preprocessor::run(const cv::Mat& image_bgr) {
  run(image_bgr, &blob_);
  return blob_;
}

void Preprocessor::run(const cv::Mat& image_bgr, cv::Mat* blob) {
  if (input_px_.width <= 0) throw std::invalid_argument("Preprocessor: not configured");
  if (image_bgr.empty() || image_bgr.type() != CV_8UC3) {
    throw std::invalid_argument("Preprocessor: expected a non-empty 8-bit BGR image (CV_8UC3), got " +
                                cv::typeToString(image_bgr.type()) + (image_bgr.empty() ? " (empty)" : ""));
  }
  // 1. Letterbox (SPEC 1): the same affine the decoder inverts.
  if (letterbox_.imageWidth() != image_bgr.cols || letterbox_.imageHeight() != image_bgr.rows) {
    letterbox_ = letterboxFor(image_bgr.cols, image_bgr.rows);
  }
  // Anti-aliased for large frames (Letterbox::warpToInput), into reused buffers.
  letterbox_.warpToInput(image_bgr, &warped_, &pyramid_);

  // 2. Normalise + HWC -> CHW in one pass.
  const int width = input_px_.width, height = input_px_.height;
  const int sizes[4] = {1, 3, height, width};
  if (blob->dims != 4 || blob->type() != CV_32F || blob->size[2] != height || blob->size[3] != width ||
      blob->size[1] != 3) {
    blob->create(4, sizes, CV_32F);
  }
  const size_t plane = size_t(height) * width;
  float* out[3];
  for (int s = 0; s < 3; ++s) {
    // out[s]: the blob plane of source (BGR) channel s; RGB models take it reversed.
    out[s] = blob->ptr<float>() + plane * size_t(rgb_ ? 2 - s : s);
  }
  // gain_ / offset_ are per blob channel: pick them per source channel.
  const int b = rgb_ ? 2 : 0, r = rgb_ ? 0 : 2;
  const float g0 = gain_[b], g1 = gain_[1], g2 = gain_[r];
  const float o0 = offset_[b], o1 = offset_[1], o2 = offset_[r];
  cv::parallel_for_(cv::Range(0, height), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const uint8_t* src = warped_.ptr<uint8_t>(y);
      const size_t row = size_t(y) * width;
      float* d0 = out[0] + row;
      float* d1 = out[1] + row;
      float* d2 = out[2] + row;
      for (int x = 0; x < width; ++x, src += 3) {
        d0[x] = src[0] * g0 + o0;
        d1[x] = src[1] * g1 + o1;
        d2[x] = src[2] * g2 + o2;
      }
    }
  });
}

}  // namespace centerpose_track
