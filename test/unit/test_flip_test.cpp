// Test-time flip averaging (flip_test.h): the mirror of blobs, the mapping of
// every head back from the mirrored pass, and the network's flip test.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

#include "centerpose_track/core/cuboid.h"
#include "centerpose_track/core/flip_test.h"
#include "centerpose_track/core/head_encoder.h"
#include "centerpose_track/core/onnx_network.h"
#include "heads_testing.h"

using namespace centerpose_track;

namespace {

const std::string kData = std::string(CPT_SOURCE_DIR) + "/test/data/";

cv::Mat randomBlob(int channels, cv::Size size, int seed, float lo, float hi, float column0) {
  const int shape[] = {1, channels, size.height, size.width};
  cv::Mat blob(4, shape, CV_32F);
  cv::RNG rng(seed);
  rng.fill(blob, cv::RNG::UNIFORM, lo, hi);
  // Column 0 is what the mirror fills in: with the pad there the mirror is an involution.
  for (int c = 0; c < channels; ++c)
    for (int y = 0; y < size.height; ++y) blob.ptr<float>(0, c, y)[0] = column0;
  return blob;
}

// A perspective-looking cuboid: front face on the box, back face smaller and shifted.
EncoderObject object(int id, double x0, double y0, double x1, double y1, double back_dx) {
  EncoderObject o;
  o.id = id;
  o.dimensions_m = Eigen::Vector3d(0.4, 0.7, 0.25);
  const Eigen::Vector2d c(0.5 * (x0 + x1), 0.5 * (y0 + y1));
  for (int i = 1; i <= kNumKeypoints - 1; ++i) {
    const auto& s = kKeypointSigns[i];
    Eigen::Vector2d p(s[0] < 0 ? x0 : x1, s[1] < 0 ? y1 : y0);
    if (s[2] < 0) p = c + 0.7 * (p - c) + Eigen::Vector2d(back_dx, -3.1);
    o.keypoints_px[i] = p;
  }
  o.keypoints_px[0] = c;
  return o;
}

// The same object in the mirror image x' = S - x, its corners relabelled.
EncoderObject mirrored(const EncoderObject& o, int size) {
  EncoderObject m = o;
  for (int k = 0; k < kNumKeypoints; ++k) {
    const int src = k == 0 ? 0 : mirrorXCorner(k - 1) + 1;
    m.keypoints_px[k] = Eigen::Vector2d(size - o.keypoints_px[src].x(), o.keypoints_px[src].y());
  }
  return m;
}

// Random network inputs whose column 0 holds the pad (so that mirroring twice
// gives them back exactly), and their mirror.
void inputsAndMirror(const ModelDescription& d, NetworkInputs* in, NetworkInputs* in_m) {
  const cv::Size s(d.input_width, d.input_height);
  std::array<float, 3> pad;
  for (int c = 0; c < 3; ++c) pad[c] = float(-d.mean[c] / d.std[c]);
  in->image = randomBlob(3, s, 3, -2.f, 2.f, 0.f);
  in->pre_img = randomBlob(3, s, 4, -2.f, 2.f, 0.f);
  for (cv::Mat* blob : {&in->image, &in->pre_img})
    for (int c = 0; c < 3; ++c)
      for (int y = 0; y < s.height; ++y) blob->ptr<float>(0, c, y)[0] = pad[c];
  in->pre_hm = randomBlob(1, s, 5, 0.f, 1.f, 0.f);
  in->pre_hm_hp = randomBlob(8, s, 6, 0.f, 1.f, 0.f);
  in_m->image = mirrorBlob(in->image, pad);
  in_m->pre_img = mirrorBlob(in->pre_img, pad);
  in_m->pre_hm = mirrorBlob(in->pre_hm);
  in_m->pre_hm_hp = mirrorBlob(in->pre_hm_hp, {{0.f, 0.f, 0.f}}, mirroredCornerChannels());
}

// The tiny_cpt fixture with this flip-test mode (nullptr, with the error
// reported as a test failure, if it does not load).
std::unique_ptr<OnnxNetwork> loadTinyCpt(FlipTest mode) {
  std::string error;
  OnnxNetworkOptions options;
  options.flip_test = mode;
  auto net = OnnxNetwork::load(kData + "tiny_cpt.onnx", kData + "tiny_cpt.yaml", &error, options);
  EXPECT_TRUE(net) << error;
  return net;
}

}  // namespace

TEST(FlipTestTest, ModeNamesRoundTrip) {
  for (FlipTest m : {FlipTest::kOff, FlipTest::kAverage, FlipTest::kAlternate}) {
    FlipTest parsed = FlipTest::kOff;
    ASSERT_TRUE(parseFlipTest(flipTestName(m), &parsed));
    EXPECT_EQ(parsed, m);
  }
  FlipTest mode = FlipTest::kAverage;
  EXPECT_FALSE(parseFlipTest("true", &mode));
  EXPECT_EQ(mode, FlipTest::kAverage);
}

TEST(FlipTestTest, MirrorXCornerNegatesXOnly) {
  for (int i = 0; i < kNumCorners; ++i) {
    const auto& a = kKeypointSigns[i + 1];
    const auto& b = kKeypointSigns[mirrorXCorner(i) + 1];
    EXPECT_EQ(b[0], -a[0]);
    EXPECT_EQ(b[1], a[1]);
    EXPECT_EQ(b[2], a[2]);
    EXPECT_EQ(mirrorXCorner(mirrorXCorner(i)), i);
    EXPECT_EQ(mirroredCornerChannels()[i], mirrorXCorner(i));
  }
}

TEST(FlipTestTest, MirrorBlobIsWMinusXWithThePadInColumnZero) {
  const int W = 8, H = 5;  // not square: the mirror is across the width only
  const cv::Mat blob = randomBlob(3, cv::Size(W, H), 1, 0.f, 1.f, 0.5f);
  const cv::Mat m = mirrorBlob(blob, {{-1.f, -2.f, -3.f}});
  ASSERT_EQ(m.size[2], H);
  ASSERT_EQ(m.size[3], W);
  for (int c = 0; c < 3; ++c) {
    for (int y = 0; y < H; ++y) {
      EXPECT_EQ(m.ptr<float>(0, c, y)[0], -1.f - c);
      for (int x = 1; x < W; ++x) EXPECT_EQ(m.ptr<float>(0, c, y)[x], blob.ptr<float>(0, c, y)[W - x]);
    }
  }
  // Corner channels are relabelled: output channel c reads input channel mirrorXCorner(c).
  const cv::Mat hp = randomBlob(8, cv::Size(W, H), 2, 0.f, 1.f, 0.f);
  const cv::Mat mh = mirrorBlob(hp, {{0.f, 0.f, 0.f}}, mirroredCornerChannels());
  for (int c = 0; c < 8; ++c) EXPECT_EQ(mh.ptr<float>(0, c, 3)[2], hp.ptr<float>(0, mirrorXCorner(c), 3)[W - 2]);
  EXPECT_THROW(mirrorBlob(cv::Mat(4, 4, CV_32F)), std::invalid_argument);
}

// The targets of the mirror image, mapped back, are the targets of the image:
// the alignment (cell j <-> W - 1 - j), the sub-cell rule (o -> 1 - o), the sign
// of x differences and the corner relabelling all have to be right for that.
TEST(FlipTestTest, TheMirrorImagesTargetsMapBackOntoTheImagesTargets) {
  const int S = 256;
  const Letterbox letterbox(S, S, S);
  const std::vector<EncoderObject> now = {object(1, 40.3, 60.7, 121.9, 150.2, 9.4),
                                          object(2, 150.6, 30.1, 221.3, 101.8, -6.2)};
  std::vector<EncoderObject> before = now;
  for (auto& o : before)
    for (auto& p : o.keypoints_px) p += Eigen::Vector2d(-5.3, 2.2);
  std::vector<EncoderObject> now_m, before_m;
  for (const auto& o : now) now_m.push_back(mirrored(o, S));
  for (const auto& o : before) before_m.push_back(mirrored(o, S));

  const HeadEncoder encoder;
  const Heads original = encoder.encode(now, letterbox, &before);
  Heads averaged = original;
  averageWithMirrored(&averaged, encoder.encode(now_m, letterbox, &before_m));

  const std::vector<std::pair<std::string, std::string>> masked = {
      {head::kWh, "wh_mask"},         {head::kReg, "reg_mask"},           {head::kHps, "hps_mask"},
      {head::kHpsUncertainty, "hps_mask"}, {head::kScale, "scale_mask"}, {head::kScaleUncertainty, "scale_mask"},
      {head::kHpOffset, "hp_offset_mask"}, {head::kTracking, "tracking_mask"},
      {head::kTrackingHp, "tracking_mask"}};
  int checked = 0;
  for (const auto& [name, mask_name] : masked) {
    SCOPED_TRACE(name);
    const HeadTensor& mask = original.get(mask_name);
    const HeadTensor& a = original.get(name);
    const HeadTensor& b = averaged.get(name);
    for (int y = 0; y < original.height; ++y) {
      for (int x = 0; x < original.width; ++x) {
        if (mask.at(0, y, x) == 0.f) continue;
        for (int c = 0; c < a.channels; ++c) {
          ASSERT_NEAR(b.at(c, y, x), a.at(c, y, x), 1e-5) << "channel " << c << " cell " << x << "," << y;
          ++checked;
        }
      }
    }
  }
  EXPECT_GT(checked, 100);
  for (const char* name : {head::kHm, head::kHmHp}) {
    const HeadTensor& a = original.get(name);
    const HeadTensor& b = averaged.get(name);
    for (size_t i = 0; i < a.data.size(); ++i) ASSERT_NEAR(b.data[i], a.data[i], 1e-6) << name << " " << i;
  }
}

TEST(FlipTestTest, AveragingHeadsOfDifferentSizesThrows) {
  Heads a, b;
  a.height = a.width = 4;
  b.height = b.width = 8;
  EXPECT_THROW(averageWithMirrored(&a, b), std::invalid_argument);
}

// With the flip test on, the network's output for the mirror of an input is the
// mirror of its output for the input (each is the average of the same two passes),
// for a square and a non-square input.
class FlipTestFixture : public ::testing::TestWithParam<std::string> {};

TEST_P(FlipTestFixture, TheNetworksFlipTestIsMirrorEquivariant) {
  const std::string onnx = kData + GetParam() + ".onnx", yaml = kData + GetParam() + ".yaml";
  std::string error;
  OnnxNetworkOptions options;
  options.flip_test = FlipTest::kAverage;
  auto net = OnnxNetwork::load(onnx, yaml, &error, options);
  ASSERT_TRUE(net) << error;
  ASSERT_EQ(net->flipTest(), FlipTest::kAverage);
  NetworkInputs in, in_m;
  inputsAndMirror(net->description(), &in, &in_m);

  const Heads out = net->forward(in);
  Heads mapped = out;
  averageWithMirrored(&mapped, net->forward(in_m));
  int compared = 0;
  for (const auto& [name, t] : out.tensors) {
    for (size_t i = 0; i < t.data.size(); ++i, ++compared)
      ASSERT_NEAR(mapped.get(name).data[i], t.data[i], 2e-5) << name << " " << i;
  }
  EXPECT_GT(compared, 1000);

  // ... and it is not the plain pass (the second pass did run and count).
  auto plain = OnnxNetwork::load(onnx, yaml, &error);
  ASSERT_TRUE(plain) << error;
  EXPECT_GT(maxDifference(plain->forward(in), out), 1e-3);
}

INSTANTIATE_TEST_SUITE_P(Fixtures, FlipTestFixture, ::testing::Values("tiny_cpt", "tiny_cpt_wide"));

// Average runs its two passes side by side on two copies of the net: frame after
// frame (and for different inputs in turn) the result is exactly the plain pass
// averaged with the mirrored one, run one after the other on a single net.
TEST(FlipTestTest, AverageIsBothPassesAveragedFrameAfterFrame) {
  const auto plain = loadTinyCpt(FlipTest::kOff), net = loadTinyCpt(FlipTest::kAverage);
  ASSERT_TRUE(plain && net);
  NetworkInputs in, in_m;
  inputsAndMirror(net->description(), &in, &in_m);
  Heads expected = plain->forward(in), expected_m = plain->forward(in_m);
  ASSERT_GT(maxDifference(expected, expected_m), 1e-3);
  averageWithMirrored(&expected, plain->forward(in_m));
  averageWithMirrored(&expected_m, plain->forward(in));
  for (int frame = 0; frame < 4; ++frame) {
    InferenceStats stats;
    EXPECT_LT(maxDifference(net->forward(in, &stats), expected), 1e-6) << "frame " << frame;
    EXPECT_GT(stats.forward_ms, 0.0);
    EXPECT_LT(maxDifference(net->forward(in_m), expected_m), 1e-6) << "frame " << frame;
  }
}

// Alternate: even passes are the plain network, odd ones the mirrored pass
// mapped back; reset() starts again with a plain one.
TEST(FlipTestTest, AlternateMirrorsEveryOtherPassAndRestartsAtReset) {
  const auto plain = loadTinyCpt(FlipTest::kOff), net = loadTinyCpt(FlipTest::kAlternate);
  ASSERT_TRUE(plain && net);
  NetworkInputs in, in_m;
  inputsAndMirror(net->description(), &in, &in_m);
  const Heads direct = plain->forward(in);
  const Heads via_mirror = unmirrorHeads(plain->forward(in_m));
  ASSERT_GT(maxDifference(direct, via_mirror), 1e-3);  // the two passes differ

  EXPECT_LT(maxDifference(net->forward(in), direct), 1e-6);
  EXPECT_LT(maxDifference(net->forward(in), via_mirror), 1e-6);
  EXPECT_LT(maxDifference(net->forward(in), direct), 1e-6);
  net->forward(in);
  net->reset();
  EXPECT_LT(maxDifference(net->forward(in), direct), 1e-6);
  EXPECT_LT(maxDifference(net->forward(in), via_mirror), 1e-6);
}
