// Reading and validating the model description (docs/model_description.md):
// cv::FileStorage YAML, every rule checked with one message naming the file.
#include "centerpose_track/core/model_description.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <utility>

#include <opencv2/core.hpp>

#include "centerpose_track/core/heads.h"

namespace centerpose_track {
namespace {

struct HeadRule {
  const char* name;
  int channels;  // 0: one per category (>= 1)
  bool tracking_only;
  bool required;
};

// SPEC section 1. The uncertainty heads are optional but come as a pair.
const HeadRule kHeadRules[] = {
    {head::kHm, 0, false, true},          {head::kWh, 2, false, true},
    {head::kHps, 16, false, true},        {head::kReg, 2, false, true},
    {head::kHmHp, 8, false, true},        {head::kHpOffset, 2, false, true},
    {head::kScale, 3, false, true},       {head::kTracking, 2, true, true},
    {head::kTrackingHp, 16, true, true},  {head::kHpsUncertainty, 16, false, false},
    {head::kScaleUncertainty, 3, false, false},
};

const HeadRule* findHeadRule(const std::string& name) {
  for (const HeadRule& rule : kHeadRules)
    if (name == rule.name) return &rule;
  return nullptr;
}

std::string knownHeadList() {
  std::string list;
  for (const HeadRule& rule : kHeadRules) list += (list.empty() ? "" : ", ") + std::string(rule.name);
  return list;
}

// cv::FileStorage keeps a trailing "# comment" in plain strings: drop it.
std::string plainString(const cv::FileNode& node) {
  std::string s = node.string();
  const size_t hash = s.find(" #");
  if (hash != std::string::npos) s = s.substr(0, hash);
  if (!s.empty() && s[0] == '#') s.clear();
  const size_t last = s.find_last_not_of(" \t");
  return last == std::string::npos ? std::string() : s.substr(0, last + 1);
}

// Reads the file's fields; type errors are reported, the rules come later.
class Reader {
 public:
  explicit Reader(const cv::FileStorage& fs) : fs_(fs) {}
  const std::string& problem() const { return problem_; }

  cv::FileNode need(const char* key) {
    cv::FileNode node = fs_[key];
    if (node.empty() && problem_.empty()) problem_ = std::string("missing key '") + key + "'";
    return node;
  }
  bool has(const char* key) const { return !fs_[key].empty(); }

  std::string text(const char* key) {
    cv::FileNode node = need(key);
    if (node.empty()) return "";
    if (!node.isString()) return setProblem(std::string("'") + key + "' must be a string"), "";
    return plainString(node);
  }
  int integer(const char* key) {
    cv::FileNode node = need(key);
    if (node.empty()) return 0;
    if (!node.isInt()) return setProblem(std::string("'") + key + "' must be an integer"), 0;
    return int(node);
  }
  double number(const char* key) {
    cv::FileNode node = need(key);
    if (node.empty()) return 0.0;
    if (!node.isInt() && !node.isReal()) return setProblem(std::string("'") + key + "' must be a number"), 0.0;
    return double(node);
  }
  // A list of exactly `count` numbers (empty on a problem).
  std::vector<double> numbers(const char* key, size_t count) {
    std::vector<double> v;
    cv::FileNode node = need(key);
    if (node.empty()) return v;
    const std::string why = std::string("'") + key + "' must be a list of " + std::to_string(count) + " numbers";
    if (!node.isSeq() || node.size() != count) return setProblem(why), v;
    for (const cv::FileNode& item : node) {
      if (!item.isInt() && !item.isReal()) return setProblem(why), std::vector<double>();
      v.push_back(double(item));
    }
    return v;
  }
  std::array<double, 3> triple(const char* key) {
    const std::vector<double> v = numbers(key, 3);
    return v.size() == 3 ? std::array<double, 3>{{v[0], v[1], v[2]}} : std::array<double, 3>{{0.0, 0.0, 0.0}};
  }
  std::vector<std::string> names(const char* key) {
    std::vector<std::string> out;
    cv::FileNode node = need(key);
    if (node.empty()) return out;
    if (!node.isSeq()) return setProblem(std::string("'") + key + "' must be a list of names"), out;
    for (const cv::FileNode& item : node) {
      if (!item.isString()) return setProblem(std::string("'") + key + "' must be a list of names"), out;
      out.push_back(plainString(item));
    }
    return out;
  }
  std::vector<std::pair<std::string, int>> heads(const char* key) {
    std::vector<std::pair<std::string, int>> out;
    cv::FileNode node = need(key);
    if (node.empty()) return out;
    if (!node.isMap()) return setProblem(std::string("'") + key + "' must be a map {head: channels, ...}"), out;
    for (const cv::FileNode& item : node) {
      if (!item.isInt()) return setProblem("output '" + item.name() + "' must have an integer channel count"), out;
      out.emplace_back(item.name(), int(item));
    }
    return out;
  }

 private:
  void setProblem(const std::string& why) {
    if (problem_.empty()) problem_ = why;
  }
  const cv::FileStorage& fs_;
  std::string problem_;
};

// The tracker constants a description may tune for its network: one row each,
// read, checked and applied by the loops below (docs/model_description.md).
enum class TunedRange { kPositive, kUnitInterval, kPositiveUnit, kPair };  // kPositiveUnit: (0, 1]; kPair: a > b > 0
struct TunedConstant {
  const char* key;  // the description key = the CoreParams field = the node's core/ parameter
  std::optional<double> ModelDescription::*in_description;
  double CoreParams::*in_params;
  bool CoreParams::FromModel::*from_model;  // false once the user set it
  TunedRange range;
};
const TunedConstant kTunedConstants[] = {
    {"process_noise_px2", &ModelDescription::process_noise_px2, &CoreParams::process_noise_px2,
     &CoreParams::FromModel::process_noise, TunedRange::kPositive},
    {"confidence_a", &ModelDescription::confidence_a, &CoreParams::confidence_a, &CoreParams::FromModel::confidence_ab,
     TunedRange::kPair},
    {"confidence_b", &ModelDescription::confidence_b, &CoreParams::confidence_b, &CoreParams::FromModel::confidence_ab,
     TunedRange::kPair},
    {"pnp_min_confidence", &ModelDescription::pnp_min_confidence, &CoreParams::pnp_min_confidence,
     &CoreParams::FromModel::pnp_min_confidence, TunedRange::kUnitInterval},
    {"output_min_mean_confidence", &ModelDescription::output_min_mean_confidence,
     &CoreParams::output_min_mean_confidence, &CoreParams::FromModel::output_min_mean_confidence,
     TunedRange::kUnitInterval},
    {"output_min_score", &ModelDescription::output_min_score, &CoreParams::output_min_score,
     &CoreParams::FromModel::output_min_score, TunedRange::kUnitInterval},
    {"prior_corner_peak_scale", &ModelDescription::prior_corner_peak_scale, &CoreParams::prior_corner_peak_scale,
     &CoreParams::FromModel::prior_corner_peak_scale, TunedRange::kPositiveUnit},
};

}  // namespace

const char* architectureName(Architecture architecture) {
  return architecture == Architecture::kCenterPoseTrack ? "centerpose_track" : "centerpose";
}

int ModelDescription::channels(const std::string& head_name) const {
  for (const auto& output : outputs)
    if (output.first == head_name) return output.second;
  return 0;
}

int ModelDescription::inputChannels(const std::string& input_name) {
  if (input_name == input::kImage || input_name == input::kPreImg) return 3;
  if (input_name == input::kPreHm) return 1;
  if (input_name == input::kPreHmHp) return 8;
  return 0;
}

CoreParams paramsForModel(CoreParams params, const ModelDescription& description) {
  if (description.corner_labels == CornerLabels::kCanonical) {
    if (params.from_model.half_turn_track_after) params.half_turn_track_after = 0;
    if (params.from_model.relabel_quarter_turn) params.relabel_quarter_turn = true;
  }
  if (params.from_model.confidence && description.confidence_weights)
    params.confidence = *description.confidence_weights;
  // confidence_a and _b only as the pair they are validated as.
  const bool pair = description.confidence_a.has_value() && description.confidence_b.has_value();
  for (const TunedConstant& c : kTunedConstants) {
    const std::optional<double>& value = description.*c.in_description;
    if (value && params.from_model.*c.from_model && (c.range != TunedRange::kPair || pair))
      params.*c.in_params = *value;
  }
  return params;
}

std::string validateModelDescription(const ModelDescription& d) {
  if (d.name.empty()) return "'name' is empty";
  if (d.output_stride <= 0) return "'output_stride' must be > 0, found " + std::to_string(d.output_stride);
  const std::pair<const char*, int> sides[] = {{"input_width", d.input_width}, {"input_height", d.input_height}};
  for (const auto& side : sides) {
    const std::string key = std::string("'") + side.first + "'";
    if (side.second <= 0) return key + " must be > 0, found " + std::to_string(side.second);
    if (side.second % d.output_stride != 0) {
      return key + " (" + std::to_string(side.second) + ") must be a multiple of 'output_stride' (" +
             std::to_string(d.output_stride) + ")";
    }
  }
  for (int c = 0; c < 3; ++c) {
    if (!std::isfinite(d.mean[c])) return "'mean' must hold finite numbers";
    if (!(d.std[c] > 0.0) || !std::isfinite(d.std[c])) return "'std' must hold 3 numbers > 0";
  }
  if (!(d.uncertainty_lambda > 0.0)) return "'uncertainty_lambda' must be > 0";
  if (const auto& w = d.confidence_weights;
      w && !(std::isfinite(w->score) && std::isfinite(w->shape) && std::isfinite(w->fit) && std::isfinite(w->hits) &&
             std::isfinite(w->bias)))
    return "'confidence_weights' must hold finite numbers";
  for (const TunedConstant& c : kTunedConstants) {
    const std::optional<double>& value = d.*c.in_description;
    if (!value) continue;
    const std::string key = std::string("'") + c.key + "'";
    if (c.range == TunedRange::kPositive && !(*value > 0.0 && std::isfinite(*value)))
      return key + " must be a finite number > 0";
    if (c.range == TunedRange::kUnitInterval && !(*value >= 0.0 && *value <= 1.0))
      return key + " must lie in [0, 1]";
    if (c.range == TunedRange::kPositiveUnit && !(*value > 0.0 && *value <= 1.0)) return key + " must lie in (0, 1]";
  }
  if (d.confidence_a.has_value() != d.confidence_b.has_value())
    return "'confidence_a' and 'confidence_b' come together";
  if (d.confidence_a && !(*d.confidence_b > 0.0 && *d.confidence_a > *d.confidence_b && std::isfinite(*d.confidence_a)))
    return "'confidence_a' and 'confidence_b' must be finite with confidence_a > confidence_b > 0";

  // Inputs: exactly the architecture's set, each once.
  std::vector<std::string> expected = {input::kImage};
  if (d.isTracking()) expected = {input::kImage, input::kPreImg, input::kPreHm, input::kPreHmHp};
  std::set<std::string> seen;
  for (const std::string& name : d.inputs) {
    if (!seen.insert(name).second) return "input '" + name + "' is listed twice";
    if (std::find(expected.begin(), expected.end(), name) == expected.end()) {
      return "input '" + name + "' is not an input of a " + architectureName(d.architecture) + " model (expected " +
             (d.isTracking() ? "image, pre_img, pre_hm, pre_hm_hp" : "image") + ")";
    }
  }
  for (const std::string& name : expected) {
    if (!seen.count(name)) return std::string("a ") + architectureName(d.architecture) + " model needs input '" + name + "'";
  }

  // Outputs: known heads, the right channel counts, the architecture's required set.
  std::set<std::string> heads;
  for (const auto& output : d.outputs) {
    const HeadRule* rule = findHeadRule(output.first);
    if (!rule) return "unknown head '" + output.first + "' (known heads: " + knownHeadList() + ")";
    if (!heads.insert(output.first).second) return "head '" + output.first + "' is listed twice";
    if (rule->channels == 0 ? output.second < 1 : output.second != rule->channels) {
      return "head '" + output.first + "' must have " +
             (rule->channels == 0 ? std::string("at least 1 channel (one per category)")
                                  : std::to_string(rule->channels) + " channels") +
             ", found " + std::to_string(output.second);
    }
    if (rule->tracking_only && !d.isTracking()) {
      return "head '" + output.first + "' needs architecture centerpose_track (the file says centerpose)";
    }
  }
  for (const HeadRule& rule : kHeadRules) {
    if (rule.required && (!rule.tracking_only || d.isTracking()) && !heads.count(rule.name)) {
      return std::string("a ") + architectureName(d.architecture) + " model needs head '" + rule.name + "'";
    }
  }
  if (heads.count(head::kHpsUncertainty) != heads.count(head::kScaleUncertainty)) {
    return "heads 'hps_uncertainty' and 'scale_uncertainty' come together: list both or neither";
  }

  // Sparse heads: both keys or neither; listed outputs other than the heatmaps, each once.
  if (d.front_model.empty() != d.sparse_heads.empty())
    return "'front_model' and 'sparse_heads' come together: give both or neither";
  std::set<std::string> sparse;
  for (const std::string& name : d.sparse_heads) {
    if (!sparse.insert(name).second) return "sparse head '" + name + "' is listed twice";
    if (!heads.count(name)) return "sparse head '" + name + "' is not among the outputs";
    if (name == head::kHm || name == head::kHmHp)
      return "sparse head '" + name + "' is a heatmap: the front graph emits the heatmaps whole";
  }
  if (!d.sparse_heads.empty() && sparse.size() + 2 != heads.size())
    return "'sparse_heads' must list every output except hm and hm_hp";
  if (d.front_model.find('/') != std::string::npos)
    return "'front_model' must be a file name beside the description, found '" + d.front_model + "'";
  return "";
}

bool loadModelDescription(const std::string& path, ModelDescription* description, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = path + ": " + why;
    return false;
  };
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_YAML)) return fail("cannot open the file");
  } catch (const cv::Exception& e) {
    return fail("not a valid OpenCV YAML file (the first line must be %YAML:1.0 or %YAML 1.0): " + e.err);
  }

  ModelDescription d;
  Reader read(fs);
  d.name = read.text("name");
  if (read.has("category")) d.category = read.text("category");
  const std::string architecture = read.text("architecture");
  // Either one square side or both sides, never a mixture.
  const bool sides = read.has("input_width") || read.has("input_height");
  if (sides && read.has("input_size")) {
    return fail("give either 'input_size' (a square input) or 'input_width' and 'input_height', not both");
  }
  if (sides) {
    d.input_width = read.integer("input_width");
    d.input_height = read.integer("input_height");
  } else {
    d.input_width = d.input_height = read.integer("input_size");
  }
  d.output_stride = read.integer("output_stride");
  d.mean = read.triple("mean");
  d.std = read.triple("std");
  std::string channel_order = "bgr";
  if (read.has("channel_order")) channel_order = read.text("channel_order");
  const int activated = read.integer("heatmaps_activated");
  if (read.has("uncertainty_lambda")) d.uncertainty_lambda = read.number("uncertainty_lambda");
  d.inputs = read.names("inputs");
  d.outputs = read.heads("outputs");
  if (read.has("front_model")) d.front_model = read.text("front_model");
  if (read.has("sparse_heads")) d.sparse_heads = read.names("sparse_heads");
  if (read.has("corner_labels")) {
    const std::string labels = read.text("corner_labels");
    if (labels != "annotated" && labels != "canonical")
      return fail("'corner_labels' is annotated or canonical, found '" + labels + "'");
    d.corner_labels = labels == "canonical" ? CornerLabels::kCanonical : CornerLabels::kAnnotated;
  }
  if (read.has("confidence_weights")) {
    const std::vector<double> w = read.numbers("confidence_weights", 5);  // score, shape, fit, hits, bias
    if (w.size() == 5) d.confidence_weights = ConfidenceWeights{w[0], w[1], w[2], w[3], w[4]};
  }
  for (const TunedConstant& c : kTunedConstants)
    if (read.has(c.key)) d.*c.in_description = read.number(c.key);
  if (!read.problem().empty()) return fail(read.problem());

  if (architecture == "centerpose_track") {
    d.architecture = Architecture::kCenterPoseTrack;
  } else if (architecture == "centerpose") {
    d.architecture = Architecture::kCenterPose;
  } else {
    return fail("unknown architecture '" + architecture + "' (expected centerpose_track or centerpose)");
  }
  if (channel_order == "bgr" || channel_order == "rgb") {
    d.channel_order_rgb = channel_order == "rgb";
  } else {
    return fail("unknown channel_order '" + channel_order + "' (expected bgr or rgb)");
  }
  if (activated != 0 && activated != 1) {
    return fail("'heatmaps_activated' must be 0 or 1, found " + std::to_string(activated));
  }
  d.heatmaps_activated = activated == 1;

  const std::string problem = validateModelDescription(d);
  if (!problem.empty()) return fail(problem);
  *description = d;
  return true;
}

}  // namespace centerpose_track
