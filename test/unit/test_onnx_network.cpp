// Tests of the network stage (SPEC section 1): loading and running the tiny
// ONNX fixtures of test/data against their torch reference, pre_img / prior
// bookkeeping, clear load errors, the NaN scrub, and a load-and-run of every
// shipped models/*.onnx (the description's own rules: test_model_description).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <opencv2/core.hpp>

#include "centerpose_track/core/model_description.h"
#include "centerpose_track/core/onnx_graph_info.h"
#include "centerpose_track/core/onnx_network.h"
#include "description_testing.h"
#include "heads_testing.h"

namespace centerpose_track {
namespace {

namespace fs = std::filesystem;

// -------------------------------------------------------------- the fixtures

// Builds the blobs of a *_reference.yml input recipe (see make_test_models.py).
NetworkInputs recipeInputs(const std::string& fixture) {
  cv::FileStorage fs(kData + fixture + "_reference.yml", cv::FileStorage::READ);
  const bool square = !fs["input_size"].empty();
  const int width = int(fs[square ? "input_size" : "input_width"]);
  const int height = int(fs[square ? "input_size" : "input_height"]);
  NetworkInputs inputs;
  for (const cv::FileNode& r : fs["inputs"]) {
    const int channels = int(r["channels"]);
    const double a = r["a"], b = r["b"], fx = r["fx"], fy = r["fy"], fc = r["fc"], phase = r["phase"];
    const int sizes[4] = {1, channels, height, width};
    cv::Mat blob(4, sizes, CV_32F);
    float* p = blob.ptr<float>();
    for (int c = 0; c < channels; ++c)
      for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
          *p++ = float(a + b * std::sin(fx * (x + 1) + fy * (y + 1) + fc * (c + 1) + phase));
    const std::string name = r["name"];
    (name == "image" ? inputs.image : name == "pre_img" ? inputs.pre_img : name == "pre_hm" ? inputs.pre_hm
                                                                                             : inputs.pre_hm_hp) = blob;
  }
  return inputs;
}

std::vector<float> readReference(const std::string& fixture) {
  std::ifstream in(kData + fixture + "_reference.bin", std::ios::binary);
  std::vector<float> values;
  float v;
  while (in.read(reinterpret_cast<char*>(&v), sizeof v)) values.push_back(v);
  return values;
}

std::unique_ptr<OnnxNetwork> loadFixture(const std::string& fixture, std::string* error) {
  return OnnxNetwork::load(kData + fixture + ".onnx", kData + fixture + ".yaml", error);
}

cv::Mat testFrame(int seed) {
  cv::Mat image(480, 640, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  return image;
}

class FixtureParity : public ::testing::TestWithParam<std::string> {};

TEST_P(FixtureParity, OutputsMatchTheTorchReference) {
  std::string error;
  auto net = loadFixture(GetParam(), &error);
  ASSERT_TRUE(net) << error;
  InferenceStats stats;
  const Heads heads = net->forward(recipeInputs(GetParam()), &stats);
  const std::vector<float> reference = readReference(GetParam());
  size_t offset = 0;
  for (const auto& [name, channels] : net->description().outputs) {
    ASSERT_TRUE(heads.has(name)) << name;
    const HeadTensor& t = heads.get(name);
    ASSERT_EQ(t.channels, channels);
    ASSERT_EQ(t.height, net->description().outputHeight());
    ASSERT_EQ(t.width, 16);
    ASSERT_LE(offset + t.data.size(), reference.size());
    double worst = 0.0;
    for (size_t i = 0; i < t.data.size(); ++i) worst = std::max(worst, double(std::abs(t.data[i] - reference[offset + i])));
    EXPECT_LT(worst, 1e-4) << name;
    offset += t.data.size();
  }
  EXPECT_EQ(offset, reference.size());
  EXPECT_EQ(stats.nonfinite_count, 0);
}

INSTANTIATE_TEST_SUITE_P(Fixtures, FixtureParity, ::testing::Values("tiny_cpt", "tiny_cp", "tiny_cpt_wide"));

TEST(OnnxNetworkTest, RunsTheTrackingFixtureOnAFrame) {
  std::string error;
  auto net = loadFixture("tiny_cpt", &error);
  ASSERT_TRUE(net) << error;
  EXPECT_TRUE(net->isTracking());
  InferenceStats stats;
  const Heads heads = net->infer(testFrame(1), nullptr, &stats);
  EXPECT_EQ(heads.height, 16);
  EXPECT_EQ(heads.tensors.size(), 11u);
  EXPECT_TRUE(heads.hasTracking());
  EXPECT_TRUE(heads.hasUncertainty());
  for (float p : heads.get(head::kHmHp).data) {
    EXPECT_GE(p, 0.f);
    EXPECT_LE(p, 1.f);
  }
  EXPECT_GE(stats.forward_ms, 0.0);
  EXPECT_EQ(net->letterboxFor(640, 480).inputWidth(), 64);
  EXPECT_EQ(net->letterboxFor(640, 480).inputHeight(), 64);
}

// A 4:3 frame fills a 4:3 input: no letterbox rows, heads H/4 x W/4, and the
// priors must have the input's shape, not a square one.
TEST(OnnxNetworkTest, RunsTheNonSquareFixtureOnAFrame) {
  std::string error;
  auto net = loadFixture("tiny_cpt_wide", &error);
  ASSERT_TRUE(net) << error;
  EXPECT_EQ(net->inputPx(), cv::Size(64, 48));
  const Letterbox L = net->letterboxFor(640, 480);
  EXPECT_DOUBLE_EQ(L.inputPerImagePx(), 0.1);
  EXPECT_TRUE(L.imageToInput(Eigen::Vector2d(0, 0)).isApprox(Eigen::Vector2d(0, 0)));
  PriorHeatmaps prior{HeadTensor(1, 48, 64), HeadTensor(8, 48, 64)};
  const Heads heads = net->infer(testFrame(2), &prior);
  EXPECT_EQ(heads.height, 12);
  EXPECT_EQ(heads.width, 16);
  EXPECT_EQ(heads.get(head::kHps).data.size(), size_t(16 * 12 * 16));
  // The whole blob is image: no pixel of a 4:3 frame is border.
  const cv::Mat& blob = net->lastInputBlob();
  ASSERT_EQ(blob.size[2], 48);
  ASSERT_EQ(blob.size[3], 64);
  const PriorHeatmaps square{HeadTensor(1, 64, 64), HeadTensor(8, 64, 64)};
  EXPECT_THROW(net->infer(testFrame(3), &square), std::invalid_argument);
}

TEST(OnnxNetworkTest, PlainCenterPoseAppliesSigmoidAndIgnoresThePrior) {
  std::string error;
  auto net = loadFixture("tiny_cp", &error);
  ASSERT_TRUE(net) << error;
  EXPECT_FALSE(net->isTracking());
  const cv::Mat frame = testFrame(2);
  const Heads without = net->infer(frame, nullptr);
  PriorHeatmaps prior{HeadTensor(1, 64, 64, 0.8f), HeadTensor(8, 64, 64, 0.5f)};
  const Heads with = net->infer(frame, &prior);
  EXPECT_EQ(maxDifference(without, with), 0.0);
  EXPECT_FALSE(without.hasTracking());
  EXPECT_EQ(without.tensors.size(), 7u);
  for (float p : without.get(head::kHm).data) {  // the graph emits logits here
    EXPECT_GT(p, 0.f);
    EXPECT_LT(p, 1.f);
  }
}

TEST(OnnxNetworkTest, PreImgIsThePreviousFrameAndTheCurrentOneAfterReset) {
  std::string error;
  auto net = loadFixture("tiny_cpt", &error);
  ASSERT_TRUE(net) << error;
  Preprocessor pre(net->description());
  const cv::Mat frame_a = testFrame(3), frame_b = testFrame(4);
  const cv::Mat blob_a = pre.run(frame_a).clone(), blob_b = pre.run(frame_b).clone();
  auto direct = [&](const cv::Mat& image, const cv::Mat& pre_img) {
    NetworkInputs in;
    in.image = image;
    in.pre_img = pre_img;
    return net->forward(in);
  };
  const Heads b_after_a = direct(blob_b, blob_a);
  const Heads b_after_b = direct(blob_b, blob_b);
  ASSERT_GT(maxDifference(b_after_a, b_after_b), 1e-4);  // pre_img matters to this model

  EXPECT_LT(maxDifference(net->infer(frame_a), direct(blob_a, blob_a)), 1e-6);  // first frame
  EXPECT_LT(maxDifference(net->infer(frame_b), b_after_a), 1e-6);
  net->reset();
  EXPECT_LT(maxDifference(net->infer(frame_b), b_after_b), 1e-6);
}

TEST(OnnxNetworkTest, PriorHeatmapsReachTheNetworkAndNullMeansZeros) {
  std::string error;
  auto net = loadFixture("tiny_cpt", &error);
  ASSERT_TRUE(net) << error;
  const cv::Mat frame = testFrame(5);
  const Heads none = net->infer(frame, nullptr);
  net->reset();
  PriorHeatmaps zeros{HeadTensor(1, 64, 64), HeadTensor(8, 64, 64)};
  EXPECT_LT(maxDifference(none, net->infer(frame, &zeros)), 1e-6);
  net->reset();
  PriorHeatmaps blobs = zeros;
  for (int y = 20; y < 30; ++y)
    for (int x = 20; x < 30; ++x) blobs.pre_hm.at(0, y, x) = blobs.pre_hm_hp.at(3, y, x) = 1.f;
  EXPECT_GT(maxDifference(none, net->infer(frame, &blobs)), 1e-4);
}

TEST(OnnxNetworkTest, RejectsAPriorOfTheWrongSizeAndAWrongImage) {
  std::string error;
  auto net = loadFixture("tiny_cpt", &error);
  ASSERT_TRUE(net) << error;
  PriorHeatmaps prior{HeadTensor(1, 32, 32), HeadTensor(8, 64, 64)};
  try {
    net->infer(testFrame(6), &prior);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    expectContains(e.what(), "pre_hm must be 1x64x64, got 1x32x32");
  }
  EXPECT_THROW(net->infer(cv::Mat(10, 10, CV_8UC1)), std::invalid_argument);
}

TEST(OnnxGraphInfoTest, ReadsInputAndOutputNamesAndShapes) {
  OnnxGraphInfo info;
  std::string error;
  ASSERT_TRUE(readOnnxGraphInfo(kData + "tiny_cpt.onnx", &info, &error)) << error;
  ASSERT_EQ(info.inputs.size(), 4u);  // weights are initializers, not inputs
  EXPECT_EQ(info.inputs[1].name, "pre_img");
  EXPECT_EQ(shapeToString(info.findInput("pre_hm_hp")->shape), "1x8x64x64");
  ASSERT_EQ(info.outputs.size(), 11u);
  EXPECT_EQ(info.outputs[8].name, "tracking_hp");  // ONNX order, not sorted
  EXPECT_EQ(shapeToString(info.findOutput("hm")->shape), "1x1x16x16");
  EXPECT_EQ(info.findInput("hm"), nullptr);
}

// ------------------------------------------------------------ load failures

std::string loadError(const std::string& onnx, const std::string& yaml) {
  std::string error;
  EXPECT_FALSE(OnnxNetwork::load(onnx, yaml, &error));
  return error;
}

// Float initializers by name: raw_data (what the onnx package writes, in the
// shipped front graph) and packed float_data (a message written out by hand).
TEST(OnnxGraphInfoTest, ReadsFloatInitializersByName) {
  OnnxGraphInfo info;
  std::string error;
  const std::string front = std::string(CPT_SOURCE_DIR) + "/models/box_front.onnx";
  ASSERT_TRUE(readOnnxGraphInfo(front, &info, &error, {"sparse_heads.out.bias", "no_such_tensor"})) << error;
  ASSERT_EQ(info.tensors.size(), 1u);
  const OnnxTensor& bias = info.tensors.at("sparse_heads.out.bias");
  EXPECT_EQ(bias.dims, std::vector<int64_t>{144});
  ASSERT_EQ(bias.values.size(), 144u);
  EXPECT_EQ(bias.values[2 * 16 + 15], 0.0f);  // hps has 16 rows, reg (group 2) only 2: its padding is 0

  // ModelProto{graph{initializer{dims: 2, 1; data_type: FLOAT; float_data: [1.5, -2]; name: "w"}}}.
  const float values[2] = {1.5f, -2.0f};
  std::string tensor = std::string("\x08\x02\x08\x01\x10\x01\x22\x08", 8);
  tensor.append(reinterpret_cast<const char*>(values), 8);  // little-endian, as protobuf's fixed32
  tensor += std::string("\x42\x01w", 3);
  const std::string graph = std::string("\x2a", 1) + char(tensor.size()) + tensor;
  const std::string model = std::string("\x3a", 1) + char(graph.size()) + graph;
  const std::string path = (fs::temp_directory_path() / "cpt_float_data.onnx").string();
  std::ofstream(path, std::ios::binary) << model;
  OnnxGraphInfo hand;
  ASSERT_TRUE(readOnnxGraphInfo(path, &hand, &error, {"w"})) << error;
  ASSERT_EQ(hand.tensors.count("w"), 1u);
  EXPECT_EQ(hand.tensors.at("w").dims, (std::vector<int64_t>{2, 1}));
  EXPECT_EQ(hand.tensors.at("w").values, (std::vector<float>{1.5f, -2.0f}));
  fs::remove(path);
}

TEST(OnnxNetworkLoadTest, MissingFilesAreNamed) {
  const std::string missing = kData + "no_such_model.onnx";
  std::string error = loadError(missing, kData + "tiny_cpt.yaml");
  expectContains(error, missing + ": cannot open");
  error = loadError(kData + "tiny_cpt.onnx", kData + "no_such_model.yaml");
  expectContains(error, kData + "no_such_model.yaml: ");
}

TEST(OnnxNetworkLoadTest, ACorruptModelIsNamed) {
  const std::string path = writeTemp("corrupt.onnx", "this is not a protobuf at all \xff\xff\xff\xff");
  expectContains(loadError(path, kData + "tiny_cpt.yaml"), path + ": ");
}

TEST(OnnxNetworkLoadTest, MoreCategoriesThanTheModelHasFailsAtTheShapeCheck) {
  // hm: 3 is a valid description, but the model emits one channel.
  const std::string yaml = writeTemp(
      "three_classes.yaml",
      mutated("tiny_cp", "outputs", "outputs: {hm: 3, wh: 2, hps: 16, reg: 2, hm_hp: 8, hp_offset: 2, scale: 3}"));
  const std::string error = loadError(kData + "tiny_cp.onnx", yaml);
  expectContains(error, kData + "tiny_cp.onnx: ");
  expectContains(error, "output 'hm' should be 1x3x16x16");
  expectContains(error, "gives 1x1x16x16");
}

TEST(OnnxNetworkLoadTest, AChannelCountOtherThanTheSpecsIsNamed) {
  const std::string yaml = writeTemp(
      "five_wh.yaml",
      mutated("tiny_cp", "outputs", "outputs: {hm: 1, wh: 5, hps: 16, reg: 2, hm_hp: 8, hp_offset: 2, scale: 3}"));
  const std::string error = loadError(kData + "tiny_cp.onnx", yaml);
  expectContains(error, yaml + ": ");
  expectContains(error, "head 'wh' must have 2 channels, found 5");
}

TEST(OnnxNetworkLoadTest, AnInputSizeOtherThanTheModelsIsNamed) {
  const std::string yaml = writeTemp("size128.yaml", mutated("tiny_cpt", "input_size", "input_size: 128"));
  const std::string error = loadError(kData + "tiny_cpt.onnx", yaml);
  expectContains(error, kData + "tiny_cpt.onnx: ");
  expectContains(error, "input 'image' should be 1x3x128x128");
  expectContains(error, "declares 1x3x64x64");
}

TEST(OnnxNetworkLoadTest, ATrackingModelDescribedAsPlainIsNamed) {
  std::string text = mutated("tiny_cpt", "architecture", "architecture: centerpose");
  std::istringstream in(text);
  std::string out, line;
  while (std::getline(in, line)) {
    if (line.rfind("inputs:", 0) == 0) line = "inputs: [image]";
    if (line.rfind("outputs:", 0) == 0) line = "outputs: {hm: 1, wh: 2, hps: 16, reg: 2, hm_hp: 8, hp_offset: 2, scale: 3}";
    out += line + "\n";
  }
  const std::string yaml = writeTemp("tracking_as_plain.yaml", out);
  const std::string error = loadError(kData + "tiny_cpt.onnx", yaml);
  expectContains(error, "the model has input 'pre_img' that the description does not list");
}

TEST(OnnxNetworkLoadTest, AHeadTheModelLacksIsNamed) {
  const std::string yaml = writeTemp(
      "extra_heads.yaml",
      mutated("tiny_cp", "outputs",
              "outputs: {hm: 1, wh: 2, hps: 16, reg: 2, hm_hp: 8, hp_offset: 2, scale: 3, hps_uncertainty: 16, "
              "scale_uncertainty: 3}"));
  const std::string error = loadError(kData + "tiny_cp.onnx", yaml);
  expectContains(error, kData + "tiny_cp.onnx: the model has no output 'hps_uncertainty'");
}

TEST(OnnxNetworkLoadTest, DescriptionPathIsTheOnnxPathWithYaml) {
  EXPECT_EQ(OnnxNetwork::descriptionPathFor("models/box.v1.onnx"), "models/box.v1.yaml");
  EXPECT_EQ(OnnxNetwork::descriptionPathFor("a.dir/model"), "a.dir/model.yaml");
}

// ------------------------------------------------------------------ scrubbing

TEST(ScrubNonFiniteTest, ReplacesAndCountsNanAndInfOnly) {
  HeadTensor t(1, 1, 6);
  t.data = {1.5f, NAN, INFINITY, -INFINITY, -2.0f, 0.0f};
  EXPECT_EQ(scrubNonFinite(&t), 3);
  EXPECT_EQ(t.data, (std::vector<float>{1.5f, 0.f, 0.f, 0.f, -2.0f, 0.f}));
  EXPECT_EQ(scrubNonFinite(&t), 0);
}

TEST(ScrubNonFiniteTest, AScrubbedLogitBecomesZeroProbability) {
  HeadTensor t(1, 1, 3);
  t.data = {NAN, 0.0f, 2.0f};
  EXPECT_EQ(scrubNonFinite(&t, -100.0f), 1);
  sigmoidInPlace(&t);
  EXPECT_LT(t.data[0], 1e-30f);
  EXPECT_FLOAT_EQ(t.data[1], 0.5f);
  EXPECT_NEAR(t.data[2], 1.0 / (1.0 + std::exp(-2.0)), 1e-6);
}

// ------------------------------------------------------------ shipped models

// Every models/<name>.onnx with its models/<name>.yaml must load and run: the
// CI check that the shipped model and its description agree.
TEST(ShippedModelTest, EveryShippedModelLoadsAndRuns) {
  const fs::path models = fs::path(CPT_SOURCE_DIR) / "models";
  std::vector<fs::path> onnx_files;
  if (fs::is_directory(models)) {
    for (const auto& entry : fs::directory_iterator(models))
      if (entry.path().extension() == ".onnx") onnx_files.push_back(entry.path());
  }
  // A front graph (ModelDescription::front_model) is part of the model whose
  // description names it, not a model of its own.
  std::set<fs::path> fronts;
  for (const fs::path& onnx : onnx_files) {
    ModelDescription d;
    if (loadModelDescription(OnnxNetwork::descriptionPathFor(onnx.string()), &d, nullptr) && d.hasSparseHeads())
      fronts.insert(models / d.front_model);
  }
  onnx_files.erase(std::remove_if(onnx_files.begin(), onnx_files.end(),
                                  [&](const fs::path& p) { return fronts.count(p) > 0; }),
                   onnx_files.end());
  if (onnx_files.empty()) GTEST_SKIP() << "no models/*.onnx shipped yet";
  for (const fs::path& onnx : onnx_files) {
    SCOPED_TRACE(onnx.string());
    const std::string yaml = OnnxNetwork::descriptionPathFor(onnx.string());
    ASSERT_TRUE(fs::exists(yaml)) << "a shipped model needs its description " << yaml;
    std::string error;
    auto net = OnnxNetwork::load(onnx.string(), yaml, &error);
    ASSERT_TRUE(net) << error;
    EXPECT_EQ(net->usesSparseHeads(), net->description().hasSparseHeads());
    const cv::Size s = net->inputPx();
    PriorHeatmaps prior{HeadTensor(1, s.height, s.width), HeadTensor(8, s.height, s.width)};
    for (int frame = 0; frame < 2; ++frame) {
      InferenceStats stats;
      const Heads heads = net->infer(testFrame(10 + frame), frame == 0 ? nullptr : &prior, &stats);
      EXPECT_EQ(stats.nonfinite_count, 0);
      EXPECT_EQ(heads.tensors.size(), net->description().outputs.size());
      EXPECT_EQ(heads.height, s.height / net->description().output_stride);
      EXPECT_EQ(heads.width, s.width / net->description().output_stride);
      // With sparse heads, the others hold NaN where the decoder never reads.
      for (const char* name : {head::kHm, head::kHmHp}) {
        for (float p : heads.get(name).data) {
          ASSERT_GE(p, 0.f) << name;
          ASSERT_LE(p, 1.f) << name;
        }
      }
    }
  }
}

}  // namespace
}  // namespace centerpose_track
