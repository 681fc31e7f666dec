// Tests of the network input preparation (SPEC section 1): letterbox placement,
// normalisation, channel order, border value, buffer reuse, encodings.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "centerpose_track/core/model_description.h"
#include "centerpose_track/core/preprocess.h"

namespace centerpose_track {
namespace {

const std::array<double, 3> kMean{{0.408, 0.447, 0.470}};
const std::array<double, 3> kStd{{0.289, 0.274, 0.278}};

float blobAt(const cv::Mat& blob, int c, int y, int x) {
  return blob.ptr<float>()[(size_t(c) * blob.size[2] + y) * blob.size[3] + x];
}

double normalised(int value, int c) { return (value / 255.0 - kMean[c]) / kStd[c]; }

// 640x480 -> S: scale S / 640, centre (320, 240) -> (S/2, S/2), so image
// (x, y) -> (S/640 x, S/640 y + S/2 - 240 S/640). Pixel (100, 200) samples exactly.
void expectPixelLandsAt(int input_size, int expected_x, int expected_y) {
  cv::Mat image(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
  image.at<cv::Vec3b>(200, 100) = cv::Vec3b(200, 100, 50);  // B, G, R
  Preprocessor pre(cv::Size(input_size, input_size), 4, kMean, kStd);
  const cv::Mat& blob = pre.run(image);
  ASSERT_EQ(blob.dims, 4);
  EXPECT_EQ(blob.size[0], 1);
  EXPECT_EQ(blob.size[1], 3);
  EXPECT_EQ(blob.size[2], input_size);
  EXPECT_EQ(blob.size[3], input_size);
  EXPECT_EQ(blob.type(), CV_32F);
  const int values[3] = {200, 100, 50};
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(blobAt(blob, c, expected_y, expected_x), normalised(values[c], c), 1e-5) << "channel " << c;
    // Its neighbours interpolate between black pixels only.
    EXPECT_NEAR(blobAt(blob, c, expected_y, expected_x + 1), normalised(0, c), 1e-5);
    EXPECT_NEAR(blobAt(blob, c, expected_y - 1, expected_x), normalised(0, c), 1e-5);
  }
  // The letterbox the decoder will use agrees with the hand computation.
  const Eigen::Vector2d input_px = pre.letterbox().imageToInput(Eigen::Vector2d(100, 200));
  EXPECT_NEAR(input_px.x(), expected_x, 1e-9);
  EXPECT_NEAR(input_px.y(), expected_y, 1e-9);
}

// At 256 the 640x480 frame is halved by pyrDown first (scale 0.4 < 0.5): the
// single pixel is spread by the Gaussian, centred where the letterbox puts it.
TEST(PreprocessTest, PixelLandsAtLetterboxedPlaceBlurredAt256) {
  cv::Mat image(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
  image.at<cv::Vec3b>(200, 100) = cv::Vec3b(200, 100, 50);
  Preprocessor pre(cv::Size(256, 256), 4, kMean, kStd);
  const cv::Mat& blob = pre.run(image);
  const Eigen::Vector2d expected = pre.letterbox().imageToInput(Eigen::Vector2d(100, 200));
  EXPECT_NEAR(expected.x(), 40.0, 1e-9);
  EXPECT_NEAR(expected.y(), 112.0, 1e-9);
  for (int c = 0; c < 3; ++c) {
    double mass = 0.0, sx = 0.0, sy = 0.0;
    for (int y = 100; y < 125; ++y)
      for (int x = 28; x < 53; ++x) {
        const double w = blobAt(blob, c, y, x) - normalised(0, c);
        mass += w, sx += w * x, sy += w * y;
      }
    ASSERT_GT(mass, 0.0);
    EXPECT_NEAR(sx / mass, 40.0, 0.05) << "channel " << c;
    EXPECT_NEAR(sy / mass, 112.0, 0.05) << "channel " << c;
    // Spread out, not dropped or kept whole: below its value, above black.
    EXPECT_LT(blobAt(blob, c, 112, 40), normalised(std::array<int, 3>{200, 100, 50}[c], c) - 0.1);
    EXPECT_GT(blobAt(blob, c, 112, 40), normalised(0, c) + 0.01);
  }
}

// A frame more than twice the input is low-passed before the warp: 1-px
// stripes (the finest detail) average to grey instead of aliasing into a
// pattern of coarse bands, as a plain linear warp at scale 0.2 does.
TEST(PreprocessTest, LargeFramesAreNotAliased) {
  cv::Mat stripes(720, 1280, CV_8UC3);
  for (int x = 0; x < 1280; ++x) stripes.col(x).setTo(cv::Scalar::all(x % 2 ? 255 : 0));
  const Letterbox lb(1280, 720, 256);
  EXPECT_EQ(lb.pyramidLevels(), 2);
  const cv::Mat input = lb.warpToInput(stripes);
  cv::Mat plain;
  cv::warpAffine(stripes, plain, lb.imageToInputAffine(), cv::Size(256, 256), cv::INTER_LINEAR);
  const cv::Rect inside(8, 80, 240, 96);  // clear of the letterbox rows and the edges
  cv::Scalar mean, std_dev, plain_mean, plain_std;
  cv::meanStdDev(input(inside), mean, std_dev);
  cv::meanStdDev(plain(inside), plain_mean, plain_std);
  EXPECT_NEAR(mean[0], 127.5, 3.0);
  EXPECT_LT(std_dev[0], 3.0);
  EXPECT_GT(plain_std[0], 30.0);  // the aliasing the pyramid removes
}

// A 640x480 frame reaches the network as its 320x240 version (area-averaged)
// would: one pyrDown, then the same 0.8 warp.
TEST(PreprocessTest, ADoubleSizeFrameGivesTheInputOfTheFrameAtHalfSize) {
  cv::Mat small(240, 320, CV_8UC3);
  cv::randu(small, cv::Scalar::all(0), cv::Scalar::all(256));
  cv::GaussianBlur(small, small, cv::Size(0, 0), 1.5);  // image-like: no energy at the half-size Nyquist
  cv::Mat large;
  cv::resize(small, large, cv::Size(640, 480), 0, 0, cv::INTER_CUBIC);
  const cv::Mat from_small = Letterbox(320, 240, 256).warpToInput(small);
  const cv::Mat from_large = Letterbox(640, 480, 256).warpToInput(large);
  cv::Mat diff;
  cv::absdiff(from_small(cv::Rect(4, 36, 248, 184)), from_large(cv::Rect(4, 36, 248, 184)), diff);
  EXPECT_LT(cv::mean(diff)[0], 2.0);
  EXPECT_EQ(Letterbox(320, 240, 256).pyramidLevels(), 0);
  EXPECT_EQ(Letterbox(640, 480, 256).pyramidLevels(), 1);
  EXPECT_EQ(Letterbox(1920, 1080, 256).pyramidLevels(), 2);  // 0.133 x 4 = 0.53
}

TEST(PreprocessTest, PixelLandsAtLetterboxedPlaceWithNormalisedValueAt512) { expectPixelLandsAt(512, 80, 224); }

// 256 x 192 takes a 640x480 frame at scale 0.4 with no border: pixel (100, 200)
// lands at (40, 80), and a white frame is white everywhere in the blob. (A
// 13 x 13 patch, so that the pyrDown before the warp keeps its value there.)
TEST(PreprocessTest, ANonSquareInputHasNoBorderForAFrameOfItsShape) {
  cv::Mat image(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
  image(cv::Rect(94, 194, 13, 13)).setTo(cv::Scalar(200, 100, 50));
  Preprocessor pre(cv::Size(256, 192), 4, kMean, kStd);
  const cv::Mat& blob = pre.run(image);
  ASSERT_EQ(blob.size[2], 192);
  ASSERT_EQ(blob.size[3], 256);
  EXPECT_NEAR(blobAt(blob, 0, 80, 40), normalised(200, 0), 1e-5);
  EXPECT_NEAR(blobAt(blob, 2, 80, 40), normalised(50, 2), 1e-5);
  const cv::Mat& white = pre.run(cv::Mat(480, 640, CV_8UC3, cv::Scalar::all(255)));
  for (int c = 0; c < 3; ++c)
    for (int y : {0, 95, 191})
      for (int x : {0, 128, 255}) EXPECT_NEAR(blobAt(white, c, y, x), normalised(255, c), 1e-5) << x << "," << y;
}

TEST(PreprocessTest, BorderIsNormalisedBlack) {
  // A white 640x480 frame at 256: rows 0..31 and 224..255 are border.
  cv::Mat image(480, 640, CV_8UC3, cv::Scalar(255, 255, 255));
  Preprocessor pre(cv::Size(256, 256), 4, kMean, kStd);
  const cv::Mat& blob = pre.run(image);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(pre.borderValue(c), normalised(0, c), 1e-6);
    for (int y : {0, 10, 31, 224, 255}) {
      for (int x : {0, 128, 255}) EXPECT_NEAR(blobAt(blob, c, y, x), normalised(0, c), 1e-5) << y << "," << x;
    }
    EXPECT_NEAR(blobAt(blob, c, 128, 128), normalised(255, c), 1e-5);
    EXPECT_NEAR(blobAt(blob, c, 33, 5), normalised(255, c), 1e-5);
  }
}

TEST(PreprocessTest, MatchesLetterboxWarpToInputThenNormalise) {
  cv::Mat image(300, 410, CV_8UC3);
  cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(256));
  Preprocessor pre(cv::Size(128, 128), 4, kMean, kStd);
  const cv::Mat& blob = pre.run(image);
  const cv::Mat warped = Letterbox(410, 300, 128, 4).warpToInput(image);
  double max_error = 0.0;
  for (int y = 0; y < 128; ++y) {
    for (int x = 0; x < 128; ++x) {
      const cv::Vec3b p = warped.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) max_error = std::max(max_error, std::abs(blobAt(blob, c, y, x) - normalised(p[c], c)));
    }
  }
  EXPECT_LT(max_error, 1e-5);
}

TEST(PreprocessTest, RgbModelTakesRedAsChannelZero) {
  cv::Mat image(64, 64, CV_8UC3, cv::Scalar(10, 120, 240));  // B, G, R
  Preprocessor pre(cv::Size(64, 64), 4, kMean, kStd, /*rgb=*/true);
  const cv::Mat& blob = pre.run(image);
  EXPECT_NEAR(blobAt(blob, 0, 30, 30), normalised(240, 0), 1e-5);  // mean[0] applies to blob channel 0
  EXPECT_NEAR(blobAt(blob, 1, 30, 30), normalised(120, 1), 1e-5);
  EXPECT_NEAR(blobAt(blob, 2, 30, 30), normalised(10, 2), 1e-5);
}

TEST(PreprocessTest, ReusesBuffersAndReflectsEachNewFrame) {
  Preprocessor pre(cv::Size(64, 64), 4, kMean, kStd);
  const float* first = pre.run(cv::Mat(48, 64, CV_8UC3, cv::Scalar(0, 0, 0))).ptr<float>();
  const cv::Mat& blob = pre.run(cv::Mat(48, 64, CV_8UC3, cv::Scalar(255, 255, 255)));
  EXPECT_EQ(blob.ptr<float>(), first);
  EXPECT_NEAR(blobAt(blob, 1, 32, 32), normalised(255, 1), 1e-5);
  // Another frame size changes the letterbox, not the blob.
  pre.run(cv::Mat(100, 50, CV_8UC3, cv::Scalar(255, 255, 255)));
  EXPECT_EQ(pre.letterbox().imageWidth(), 50);
  EXPECT_EQ(pre.blob().ptr<float>(), first);
  EXPECT_NEAR(blobAt(pre.blob(), 1, 32, 5), normalised(0, 1), 1e-5);  // now the border is left / right
}

TEST(PreprocessTest, UsesTheModelDescriptionsNormalisation) {
  ModelDescription d;
  d.input_width = d.input_height = 32;
  d.output_stride = 4;
  d.mean = {{0.5, 0.5, 0.5}};
  d.std = {{0.25, 0.5, 1.0}};
  Preprocessor pre(d);
  const cv::Mat& blob = pre.run(cv::Mat(32, 32, CV_8UC3, cv::Scalar(255, 255, 255)));
  EXPECT_NEAR(blobAt(blob, 0, 16, 16), 2.0, 1e-5);
  EXPECT_NEAR(blobAt(blob, 1, 16, 16), 1.0, 1e-5);
  EXPECT_NEAR(blobAt(blob, 2, 16, 16), 0.5, 1e-5);
}

TEST(PreprocessTest, RejectsImagesThatAreNotBgr8) {
  Preprocessor pre(cv::Size(64, 64), 4, kMean, kStd);
  EXPECT_THROW(pre.run(cv::Mat(10, 10, CV_8UC1, cv::Scalar(0))), std::invalid_argument);
  EXPECT_THROW(pre.run(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(pre.run(cv::Mat(10, 10, CV_32FC3, cv::Scalar(0))), std::invalid_argument);
}

TEST(ConvertToBgr8Test, SwapsRgbAndReplicatesMono) {
  cv::Mat bgr;
  std::string error;
  ASSERT_TRUE(convertToBgr8(cv::Mat(4, 4, CV_8UC3, cv::Scalar(1, 2, 3)), "rgb8", &bgr, &error)) << error;
  EXPECT_EQ(bgr.at<cv::Vec3b>(0, 0), cv::Vec3b(3, 2, 1));
  ASSERT_TRUE(convertToBgr8(cv::Mat(4, 4, CV_8UC1, cv::Scalar(77)), "mono8", &bgr, &error)) << error;
  EXPECT_EQ(bgr.type(), CV_8UC3);
  EXPECT_EQ(bgr.at<cv::Vec3b>(3, 3), cv::Vec3b(77, 77, 77));
  ASSERT_TRUE(convertToBgr8(cv::Mat(4, 4, CV_8UC4, cv::Scalar(1, 2, 3, 4)), "rgba8", &bgr, &error)) << error;
  EXPECT_EQ(bgr.at<cv::Vec3b>(1, 1), cv::Vec3b(3, 2, 1));
}

TEST(ConvertToBgr8Test, Bgr8SharesTheData) {
  cv::Mat image(4, 4, CV_8UC3, cv::Scalar(1, 2, 3)), bgr;
  ASSERT_TRUE(convertToBgr8(image, "bgr8", &bgr, nullptr));
  EXPECT_EQ(bgr.data, image.data);
}

TEST(ConvertToBgr8Test, RejectsUnknownEncodingsAndMismatchedTypes) {
  cv::Mat bgr;
  std::string error;
  EXPECT_FALSE(convertToBgr8(cv::Mat(4, 4, CV_16UC1), "mono16", &bgr, &error));
  EXPECT_NE(error.find("mono16"), std::string::npos) << error;
  EXPECT_FALSE(convertToBgr8(cv::Mat(4, 4, CV_8UC1), "rgb8", &bgr, &error));
  EXPECT_NE(error.find("rgb8"), std::string::npos) << error;
  EXPECT_NE(error.find("CV_8UC3"), std::string::npos) << error;
}

}  // namespace
}  // namespace centerpose_track
