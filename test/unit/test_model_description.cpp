// Tests of the model description (docs/model_description.md): reading the
// fixtures and the documented example, every rule of validateModelDescription
// with a message naming the file and the problem, and paramsForModel (what a
// description sets in the tracker unless the user did).
#include <gtest/gtest.h>

#include <string>

#include "centerpose_track/core/model_description.h"
#include "description_testing.h"

namespace centerpose_track {
namespace {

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
  EXPECT_DOUBLE_EQ(untouched.prior_corner_peak_scale, 1.0);

  const std::string path = writeTemp(
      "tuned.yaml", mutated("tiny_cpt", "channel_order",
                            "channel_order: bgr\nprocess_noise_px2: 0.32\npnp_min_confidence: 0.05\n"
                            "output_min_mean_confidence: 0.1\nconfidence_a: 10.8\nconfidence_b: 3.6\n"
                            "output_min_score: 0.6\nprior_corner_peak_scale: 0.5"));
  ModelDescription d;
  ASSERT_TRUE(loadModelDescription(path, &d, &error)) << error;
  const CoreParams model = paramsForModel(defaults, d);
  EXPECT_DOUBLE_EQ(model.process_noise_px2, 0.32);
  EXPECT_DOUBLE_EQ(model.pnp_min_confidence, 0.05);
  EXPECT_DOUBLE_EQ(model.output_min_mean_confidence, 0.1);
  EXPECT_DOUBLE_EQ(model.confidence_a, 10.8);
  EXPECT_DOUBLE_EQ(model.confidence_b, 3.6);
  EXPECT_DOUBLE_EQ(model.output_min_score, 0.6);
  EXPECT_DOUBLE_EQ(model.prior_corner_peak_scale, 0.5);
  CoreParams user;
  user.process_noise_px2 = 2.0;
  user.from_model.process_noise = false;
  user.output_min_mean_confidence = 0.5;
  user.from_model.output_min_mean_confidence = false;
  user.output_min_score = 1.01;
  user.from_model.output_min_score = false;
  user.prior_corner_peak_scale = 0.75;
  user.from_model.prior_corner_peak_scale = false;
  const CoreParams kept = paramsForModel(user, d);
  EXPECT_DOUBLE_EQ(kept.process_noise_px2, 2.0);
  EXPECT_DOUBLE_EQ(kept.output_min_mean_confidence, 0.5);
  EXPECT_DOUBLE_EQ(kept.pnp_min_confidence, 0.05);  // not set by the user: the model's
  EXPECT_DOUBLE_EQ(kept.confidence_a, 10.8);
  EXPECT_DOUBLE_EQ(kept.output_min_score, 1.01);
  EXPECT_DOUBLE_EQ(kept.prior_corner_peak_scale, 0.75);

  for (const auto& bad : {std::make_pair("process_noise_px2: 0", "'process_noise_px2' must be a finite number > 0"),
                          std::make_pair("process_noise_px2: x", "'process_noise_px2' must be a number"),
                          std::make_pair("pnp_min_confidence: 1.5", "'pnp_min_confidence' must lie in [0, 1]"),
                          std::make_pair("confidence_a: 10", "'confidence_a' and 'confidence_b' come together"),
                          std::make_pair("confidence_a: 3\nconfidence_b: 4",
                                         "must be finite with confidence_a > confidence_b > 0"),
                          std::make_pair("output_min_mean_confidence: -0.1",
                                         "'output_min_mean_confidence' must lie in [0, 1]"),
                          std::make_pair("output_min_score: 1.2", "'output_min_score' must lie in [0, 1]"),
                          std::make_pair("prior_corner_peak_scale: 0", "'prior_corner_peak_scale' must lie in (0, 1]"),
                          std::make_pair("prior_corner_peak_scale: 1.5",
                                         "'prior_corner_peak_scale' must lie in (0, 1]")}) {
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

}  // namespace
}  // namespace centerpose_track
