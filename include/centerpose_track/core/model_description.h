// The model description: the small YAML file shipped beside every ONNX model
// (docs/model_description.md) that says how to feed it and what it emits
// (SPEC section 1: input size, stride, normalisation, inputs, heads).
// Read with cv::FileStorage, validated with one message naming the file.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "centerpose_track/core/params.h"

namespace centerpose_track {

enum class Architecture {
  kCenterPose,       // one input (image); no tracking heads
  kCenterPoseTrack,  // image, pre_img, pre_hm, pre_hm_hp; adds tracking heads
};

// Network input names (docs/model_description.md).
namespace input {
constexpr const char* kImage = "image";          // 3 x H x W, normalised frame
constexpr const char* kPreImg = "pre_img";       // 3 x H x W, previous normalised frame
constexpr const char* kPreHm = "pre_hm";         // 1 x H x W, 0..1 prior centres
constexpr const char* kPreHmHp = "pre_hm_hp";    // 8 x H x W, 0..1 prior corners
}  // namespace input

// How a model names a box's corners (docs/model_description.md): as annotated
// (the renderer's object frame), or canonically, by the view (y up, the face
// towards the camera the front; training/centerpose_track_training/labelling.py).
enum class CornerLabels { kAnnotated, kCanonical };

struct ModelDescription {
  std::string name;
  std::string category;  // free text ("box", "cup"...); may be empty
  Architecture architecture = Architecture::kCenterPoseTrack;
  // Network input width W and height H, px ('input_size: S' in the file sets both).
  int input_width = 0, input_height = 0;
  int output_stride = 4;  // input px per head cell
  // Per network input channel, in channel_order: x_c = (pixel_c / 255 - mean[c]) / std[c].
  std::array<double, 3> mean{{0.408, 0.447, 0.470}};
  std::array<double, 3> std{{0.289, 0.274, 0.278}};
  bool channel_order_rgb = false;  // false: channel 0 is blue (BGR, the reference)
  bool heatmaps_activated = true;  // true: hm / hm_hp leave the graph as probabilities
  double uncertainty_lambda = 0.25;
  std::vector<std::string> inputs;                    // ONNX input names, as listed
  std::vector<std::pair<std::string, int>> outputs;   // head name -> channels, as listed
  // Optional sparse-heads form (docs/model_description.md): a second ONNX file,
  // beside the description, whose graph emits only hm, hm_hp and the decoder's
  // feature map, and carries the weights of the heads listed in sparse_heads,
  // which are then evaluated only at the cells the decoder reads (sparse_heads.h).
  std::string front_model;                // file name, relative to the description
  std::vector<std::string> sparse_heads;  // in the order of the weights' rows
  CornerLabels corner_labels = CornerLabels::kAnnotated;  // 'corner_labels: canonical'
  // The published confidence's weights fitted for this network
  // ('confidence_weights: [score, shape, fit, hits, bias]', scripts/fit_confidence.py).
  std::optional<ConfidenceWeights> confidence_weights;
  // Tracker constants tuned for this network on tuning scenes (optional keys of
  // the same names as CoreParams' fields and the node's core/ parameters).
  std::optional<double> process_noise_px2;           // [input px^2], > 0
  std::optional<double> confidence_a, confidence_b;  // [input px], a > b > 0, both or neither
  std::optional<double> pnp_min_confidence;          // [k], 0..1
  std::optional<double> output_min_mean_confidence;  // [k], 0..1
  std::optional<double> output_min_score;            // [score], 0..1
  std::optional<double> prior_corner_peak_scale;     // [x k], (0, 1]

  bool hasSparseHeads() const { return !front_model.empty() && !sparse_heads.empty(); }

  int outputWidth() const { return output_stride > 0 ? input_width / output_stride : 0; }
  int outputHeight() const { return output_stride > 0 ? input_height / output_stride : 0; }
  bool isTracking() const { return architecture == Architecture::kCenterPoseTrack; }
  // Channels of a head, or 0 when the model does not emit it.
  int channels(const std::string& head_name) const;
  // Channels every input must have (image 3, pre_img 3, pre_hm 1, pre_hm_hp 8), 0 if unknown.
  static int inputChannels(const std::string& input_name);
};

// The core parameters as a model needs them. Canonical corner labels name the
// front by the view, so a detection a half turn from its track means the camera
// went round the box, not that the track was born turned: the track is never
// turned to agree (half_turn_track_after = 0); detections are relabelled to the
// track's labels, a quarter turn too (relabel_quarter_turn), so its frame stays
// on the box. The description's confidence_weights replace params.confidence,
// and its tuned tracker constants (process_noise_px2, confidence_a and _b,
// pnp_min_confidence, output_min_mean_confidence, output_min_score, prior_corner_peak_scale) the
// defaults. Each only where the user did not set it (params.from_model).
CoreParams paramsForModel(CoreParams params, const ModelDescription& description);

// Checks every rule of docs/model_description.md. Returns "" when valid, else the
// first problem in words (no file name: the caller adds it).
std::string validateModelDescription(const ModelDescription& description);

// Reads and validates a description file. On failure returns false and sets
// *error (when non-null) to "<path>: <problem>".
bool loadModelDescription(const std::string& path, ModelDescription* description, std::string* error);

const char* architectureName(Architecture architecture);

}  // namespace centerpose_track
