// Tests of the network stage (SPEC section 1): model description parsing and
// validation, loading and running the tiny ONNX fixtures of test/data against
// their torch reference, pre_img / prior bookkeeping, clear load errors, the
// NaN scrub, and a load-and-run of every shipped models/*.onnx.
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
#include "heads_testing.h"

namespace centerpose_track {
namespace {

namespace fs = std::filesystem;

const std::string kData = std::string(CPT_SOURCE_DIR) + "/test/data/";

std::string readText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Writes `text` to a fresh file in the test temp dir and returns its path.
std::string writeTemp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "cpt_onnx_test_" + name;
  std::ofstream(path) << text;
  return path;
}

// The fixture description with one line replaced (or removed when `replacement` is empty).
std::string mutated(const std::string& fixture, const std::string& key, const std::string& replacement) {
  std::istringstream in(readText(kData + fixture + ".yaml"));
  std::string out, line;
  bool found = false;
  while (std::getline(in, line)) {
    if (line.rfind(key + ":", 0) == 0) {
      found = true;
      if (!replacement.empty()) out += replacement + "\n";
    } else {
      out += line + "\n";
    }
  }
  EXPECT_TRUE(found) << key;
  return out;
}

void expectContains(const std::string& text, const std::string& part) {
  EXPECT_NE(text.find(part), std::string::npos) << "'" << part << "' not in: " << text;
}

// ---------------------------------------------------------------- description

TEST(ModelDescriptionTest, ReadsTheTrackingFixture) {
  ModelDescription d;
  std::string error;
  ASSERT_TRUE(loadModelDescription(kData + "tiny_cpt.yaml", &d, &error)) << error;
  EXPECT_EQ(d.name, "tiny_cpt");
  EXPECT_EQ(d.category, "box");
  EXPECT_TRUE(d.isTracking());
  EXPECT_EQ(d.input_width, 64);
  EXPECT_EQ(d.input_height, 64);
  EXPECT_EQ(d.outputWidth(), 16);
  EXPECT_EQ(d.outputHeight(), 16);
  EXPECT_NEAR(d.mean[2], 0.47, 1e-12);
  EXPECT_NEAR(d.std[0], 0.289, 1e-12);
  EXPECT_FALSE(d.channel_order_rgb);
  EXPECT_TRUE(d.heatmaps_activated);
  ASSERT_EQ(d.inputs.size(), 4u);
  EXPECT_EQ(d.inputs[3], "pre_hm_hp");
  ASSERT_EQ(d.outputs.size(), 11u);
  EXPECT_EQ(d.outputs.front().first, "hm");  // file order is kept
  EXPECT_EQ(d.outputs.back().first, "scale_uncertainty");
  EXPECT_EQ(d.channels("tracking_hp"), 16);
  EXPECT_EQ(d.channels("nope"), 0);
  EXPECT_EQ(d.corner_labels, CornerLabels::kAnnotated);  // no key: as annotated
}

// 'corner_labels: canonical' is read, and it keeps the tracker from turning
// tracks to agree with their detections (and nothing else).
TEST(ModelDescriptionTest, CanonicalCornerLabelsStopTheTrackTurning) {
  const std::string path =
      writeTemp("canonical.yaml", mutated("tiny_cpt", "channel_order", "channel_order: bgr\ncorner_labels: canonical"));
  ModelDescription d;
  std::string error;
  ASSERT_TRUE(loadModelDescription(path, &d, &error)) << error;
  EXPECT_EQ(d.corner_labels, CornerLabels::kCanonical);
  CoreParams params;
  ASSERT_GT(params.half_turn_track_after, 0);
  const CoreParams canonical = paramsForModel(params, d);
  EXPECT_EQ(canonical.half_turn_track_after, 0);
  EXPECT_TRUE(canonical.relabel_half_turn && canonical.relabel_quarter_turn);
  EXPECT_FALSE(params.relabel_quarter_turn);  // annotated labels: only noise would turn them
  d.corner_labels = CornerLabels::kAnnotated;
  const CoreParams annotated = paramsForModel(params, d);
  EXPECT_EQ(annotated.half_turn_track_after, params.half_turn_track_after);
  EXPECT_FALSE(annotated.relabel_quarter_turn);

  // What the user set stays, each field on its own.
  d.corner_labels = CornerLabels::kCanonical;
  CoreParams user = params;
  user.relabel_quarter_turn = false;
  user.from_model.relabel_quarter_turn = false;
  const CoreParams kept = paramsForModel(user, d);
  EXPECT_FALSE(kept.relabel_quarter_turn);
  EXPECT_EQ(kept.half_turn_track_after, 0);
  user.half_turn_track_after = 5;
  user.from_model.half_turn_track_after = false;
  EXPECT_EQ(paramsForModel(user, d).half_turn_track_after, 5);
}

// 'confidence_weights' (fitted for the network) replace the tracker's weights,
// unless the user set them; a wrong count or a non-number is refused.
TEST(ModelDescriptionTest, ConfidenceWeightsComeWithTheModelUnlessTheUserSetsThem) {
  ModelDescription plain;
  std::string error;
  ASSERT_TRUE(loadModelDescription(kData + "tiny_cpt.yaml", &plain, &error)) << error;
  EXPECT_FALSE(plain.confidence_weights.has_value());
  const CoreParams defaults;
  EXPECT_DOUBLE_EQ(paramsForModel(defaults, plain).confidence.bias, defaults.confidence.bias);

  const std::string path =
      writeTemp("weights.yaml", mutated("tiny_cpt", "channel_order",
                                        "channel_order: bgr\nconfidence_weights: [0.5, -2, -1.25, -1, -6.5]"));
  ModelDescription d;
  ASSERT_TRUE(loadModelDescription(path, &d, &error)) << error;
  ASSERT_TRUE(d.confidence_weights.has_value());
  const CoreParams model = paramsForModel(defaults, d);
  EXPECT_DOUBLE_EQ(model.confidence.score, 0.5);
  EXPECT_DOUBLE_EQ(model.confidence.shape, -2.0);
  EXPECT_DOUBLE_EQ(model.confidence.fit, -1.25);
  EXPECT_DOUBLE_EQ(model.confidence.hits, -1.0);
  EXPECT_DOUBLE_EQ(model.confidence.bias, -6.5);
  CoreParams user;
  user.confidence = ConfidenceWeights{1, 0, 0, 0, 0};
  user.from_model.confidence = false;
  EXPECT_DOUBLE_EQ(paramsForModel(user, d).confidence.score, 1.0);
  EXPECT_DOUBLE_EQ(paramsForModel(user, d).confidence.bias, 0.0);

  for (const char* bad : {"confidence_weights: [0.5, -2, -1, -1]", "confidence_weights: [0.5, -2, -1, -1, x]",
                          "confidence_weights: 3"}) {
    const std::string bad_path =
        writeTemp("bad_weights.yaml", mutated("tiny_cpt", "channel_order", std::string("channel_order: bgr\n") + bad));
    ModelDescription b;
    EXPECT_FALSE(loadModelDescription(bad_path, &b, &error)) << bad;
    expectContains(error, "'confidence_weights' must be a list of 5 numbers");
  }
}

// The tracker constants a description tuned for its network replace the
// defaults, each unless the user set it; out-of-range values are refused.
TEST(ModelDescriptionTest, TunedTrackerConstantsComeWithTheModelUnlessTheUserSetsThem) {
  std::string error;
  const CoreParams defaults;
  ModelDescription plain;
  ASSERT_TRUE(loadModelDescription(kData + "tiny_cpt.yaml", &plain, &error)) << error;
  const CoreParams untouched = paramsForModel(defaults, plain);
  EXPECT_DOUBLE_EQ(untouched.process_noise_px2, defaults.process_noise_px2);
  EXPECT_DOUBLE_EQ(untouched.output_min_mean_confidence, defaults.output_min_mean_confidence);
  EXPECT_DOUBLE_EQ(untouched.output_min_score, defaults.output_min_score);

  const std::string path = writeTemp(
      "tuned.yaml", mutated("tiny_cpt", "channel_order",
                            "channel_order: bgr\nprocess_noise_px2: 0.32\npnp_min_confidence: 0.05\n"
                            "output_min_mean_confidence: 0.1\nconfidence_a: 10.8\nconfidence_b: 3.6\n"
                            "output_min_score: 0.6"));
  ModelDescription d;
  ASSERT_TRUE(loadModelDescription(path, &d, &error)) << error;
  const CoreParams model = paramsForModel(defaults, d);
  EXPECT_DOUBLE_EQ(model.process_noise_px2, 0.32);
  EXPECT_DOUBLE_EQ(model.pnp_min_confidence, 0.05);
  EXPECT_DOUBLE_EQ(model.output_min_mean_confidence, 0.1);
  EXPECT_DOUBLE_EQ(model.confidence_a, 10.8);
  EXPECT_DOUBLE_EQ(model.confidence_b, 3.6);
  EXPECT_DOUBLE_EQ(model.output_min_score, 0.6);
  CoreParams user;
  user.process_noise_px2 = 2.0;
  user.from_model.process_noise = false;
  user.output_min_mean_confidence = 0.5;
  user.from_model.output_min_mean_confidence = false;
  user.output_min_score = 1.01;
  user.from_model.output_min_score = false;
  const CoreParams kept = paramsForModel(user, d);
  EXPECT_DOUBLE_EQ(kept.process_noise_px2, 2.0);
  EXPECT_DOUBLE_EQ(kept.output_min_mean_confidence, 0.5);
  EXPECT_DOUBLE_EQ(kept.pnp_min_confidence, 0.05);  // not set by the user: the model's
  EXPECT_DOUBLE_EQ(kept.confidence_a, 10.8);
  EXPECT_DOUBLE_EQ(kept.output_min_score, 1.01);

  for (const auto& bad : {std::make_pair("process_noise_px2: 0", "'process_noise_px2' must be a finite number > 0"),
                          std::make_pair("process_noise_px2: x", "'process_noise_px2' must be a number"),
                          std::make_pair("pnp_min_confidence: 1.5", "'pnp_min_confidence' must lie in [0, 1]"),
                          std::make_pair("confidence_a: 10", "'confidence_a' and 'confidence_b' come together"),
                          std::make_pair("confidence_a: 3\nconfidence_b: 4",
                                         "must be finite with confidence_a > confidence_b > 0"),
                          std::make_pair("output_min_mean_confidence: -0.1",
                                         "'output_min_mean_confidence' must lie in [0, 1]"),
                          std::make_pair("output_min_score: 1.2", "'output_min_score' must lie in [0, 1]")}) {
    const std::string bad_path =
        writeTemp("bad_tuned.yaml", mutated("tiny_cpt", "channel_order", std::string("channel_order: bgr\n") + bad.first));
    ModelDescription b;
    EXPECT_FALSE(loadModelDescription(bad_path, &b, &error)) << bad.first;
    expectContains(error, bad.second);
  }
}

TEST(ModelDescriptionTest, ReadsANonSquareInput) {
  ModelDescription d;
  std::string error;
  ASSERT_TRUE(loadModelDescription(kData + "tiny_cpt_wide.yaml", &d, &error)) << error;
  EXPECT_EQ(d.input_width, 64);
  EXPECT_EQ(d.input_height, 48);
  EXPECT_EQ(d.outputWidth(), 16);
  EXPECT_EQ(d.outputHeight(), 12);
}

TEST(ModelDescriptionTest, ReadsTheDocumentedExampleWithComments) {
  const std::string path = writeTemp("example.yaml",
                                     "%YAML 1.0\n---\n# a comment line\nname: box_cpt_v1\ncategory: box\n"
                                     "architecture: centerpose   # or centerpose_track\ninput_size: 512\n"
                                     "output_stride: 4\nmean: [0.408, 0.447, 0.470]\nstd: [0.289, 0.274, 0.278]\n"
                                     "channel_order: rgb\nheatmaps_activated: 0   # sigmoid in C++\n"
                                     "inputs: [image]\noutputs: {hm: 2, wh: 2, hps: 16, reg: 2, hm_hp: 8, "
                                     "hp_offset: 2, scale: 3}\n");
  ModelDescription d;
  std::string error;
  ASSERT_TRUE(loadModelDescription(path, &d, &error)) << error;
  EXPECT_FALSE(d.isTracking());
  EXPECT_TRUE(d.channel_order_rgb);
  EXPECT_FALSE(d.heatmaps_activated);
  EXPECT_EQ(d.channels("hm"), 2);
  EXPECT_DOUBLE_EQ(d.uncertainty_lambda, 0.25);  // optional key, SPEC default
}

struct BadDescription {
  const char* label;
  const char* key;          // line of tiny_cpt.yaml to replace
  const char* replacement;  // "" removes it
  const char* problem;      // part of the expected message
};

class ModelDescriptionRejects : public ::testing::TestWithParam<BadDescription> {};

TEST_P(ModelDescriptionRejects, NamingTheFileAndTheProblem) {
  const BadDescription& bad = GetParam();
  const std::string path = writeTemp(std::string(bad.label) + ".yaml", mutated("tiny_cpt", bad.key, bad.replacement));
  ModelDescription d;
  std::string error;
  EXPECT_FALSE(loadModelDescription(path, &d, &error));
  expectContains(error, path + ": ");
  expectContains(error, bad.problem);
}

INSTANTIATE_TEST_SUITE_P(
    BadFiles, ModelDescriptionRejects,
    ::testing::Values(
        BadDescription{"missing_input_size", "input_size", "", "missing key 'input_size'"},
        BadDescription{"missing_outputs", "outputs", "", "missing key 'outputs'"},
        BadDescription{"unknown_head", "outputs", "outputs: {hm: 1, wh: 2, foo: 3}", "unknown head 'foo'"},
        BadDescription{"wrong_channels", "outputs",
                       "outputs: {hm: 1, wh: 5, hps: 16, reg: 2, hm_hp: 8, hp_offset: 2, scale: 3, tracking: 2, "
                       "tracking_hp: 16}",
                       "head 'wh' must have 2 channels, found 5"},
        BadDescription{"missing_head", "outputs",
                       "outputs: {hm: 1, wh: 2, hps: 16, reg: 2, hm_hp: 8, hp_offset: 2, scale: 3, tracking: 2}",
                       "needs head 'tracking_hp'"},
        BadDescription{"half_uncertainty", "outputs",
                       "outputs: {hm: 1, wh: 2, hps: 16, reg: 2, hm_hp: 8, hp_offset: 2, scale: 3, tracking: 2, "
                       "tracking_hp: 16, hps_uncertainty: 16}",
                       "'hps_uncertainty' and 'scale_uncertainty' come together"},
        BadDescription{"not_multiple", "input_size", "input_size: 66", "must be a multiple of 'output_stride'"},
        BadDescription{"bad_architecture", "architecture", "architecture: centernet", "unknown architecture 'centernet'"},
        BadDescription{"missing_input", "inputs", "inputs: [image, pre_img, pre_hm]", "needs input 'pre_hm_hp'"},
        BadDescription{"foreign_input", "inputs", "inputs: [image, pre_img, pre_hm, pre_hm_hp, depth]",
                       "input 'depth' is not an input"},
        BadDescription{"tracking_head_plain", "architecture", "architecture: centerpose",
                       "input 'pre_img' is not an input of a centerpose model"},
        BadDescription{"zero_std", "std", "std: [0.289, 0.0, 0.278]", "'std' must hold 3 numbers > 0"},
        BadDescription{"short_mean", "mean", "mean: [0.4, 0.4]", "'mean' must be a list of 3 numbers"},
        BadDescription{"bad_order", "channel_order", "channel_order: bgra", "unknown channel_order 'bgra'"},
        BadDescription{"bad_activated", "heatmaps_activated", "heatmaps_activated: 2", "must be 0 or 1"},
        BadDescription{"bad_corner_labels", "channel_order", "channel_order: bgr\ncorner_labels: upright",
                       "'corner_labels' is annotated or canonical, found 'upright'"},
        BadDescription{"string_size", "input_size", "input_size: big", "'input_size' must be an integer"},
        BadDescription{"size_and_width", "input_size", "input_size: 64\ninput_width: 64",
                       "either 'input_size' (a square input) or 'input_width' and 'input_height'"},
        BadDescription{"width_only", "input_size", "input_width: 64", "missing key 'input_height'"},
        BadDescription{"zero_height", "input_size", "input_width: 64\ninput_height: 0",
                       "'input_height' must be > 0, found 0"},
        BadDescription{"height_not_multiple", "input_size", "input_width: 64\ninput_height: 50",
                       "'input_height' (50) must be a multiple of 'output_stride'"}),
    [](const ::testing::TestParamInfo<BadDescription>& info) { return std::string(info.param.label); });

TEST(ModelDescriptionTest, RejectsAMissingFileAndAFileWithoutHeader) {
  ModelDescription d;
  std::string error;
  EXPECT_FALSE(loadModelDescription(kData + "no_such_model.yaml", &d, &error));
  expectContains(error, kData + "no_such_model.yaml: ");
  const std::string path = writeTemp("no_header.yaml", "name: x\ninput_size: 64\n");
  EXPECT_FALSE(loadModelDescription(path, &d, &error));
  expectContains(error, path + ": ");
  expectContains(error, "%YAML");
}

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
