// The network stage on OpenCV DNN (SPEC section 1, paper sec. III-A): model and
// description checked against each other at load; per frame: preprocess, feed
// image (+ pre_img, pre_hm, pre_hm_hp), forward by output name, copy into Heads.
#include "centerpose_track/core/onnx_network.h"

#include <chrono>
#include <cmath>
#include <fstream>
#include <future>
#include <stdexcept>

#include "centerpose_track/core/flip_test.h"
#include "centerpose_track/core/onnx_graph_info.h"

namespace centerpose_track {
namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// cv::Exception::msg ends with a newline.
std::string trimmed(const std::string& s) {
  const size_t last = s.find_last_not_of(" \n\r\t");
  return last == std::string::npos ? std::string() : s.substr(0, last + 1);
}

bool isHeatmap(const std::string& name) { return name == head::kHm || name == head::kHmHp; }

// The front graph's output that the sparse heads read (docs/model_description.md).
constexpr const char* kFeatures = "features";

cv::Mat zerosBlob(int channels, cv::Size size) {
  const int sizes[4] = {1, channels, size.height, size.width};
  return cv::Mat(4, sizes, CV_32F, cv::Scalar(0));
}

// The model on OpenCV's own CPU backend (throws cv::Exception if unreadable).
cv::dnn::Net readCpuNet(const std::string& onnx_path) {
  cv::dnn::Net net = cv::dnn::readNetFromONNX(onnx_path);
  net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  return net;
}

std::string blobShape(const cv::Mat& m) {
  std::string s;
  for (int i = 0; i < m.dims; ++i) s += (i ? "x" : "") + std::to_string(m.size[i]);
  return s.empty() ? "empty" : s;
}

// A 1 x C x H x W view of a prior HeadTensor (no copy: setInput copies).
cv::Mat priorBlob(const HeadTensor& t, int channels, cv::Size size, const char* what) {
  if (t.channels != channels || t.height != size.height || t.width != size.width ||
      t.data.size() != size_t(channels) * size.area()) {
    throw std::invalid_argument(std::string("OnnxNetwork: ") + what + " must be " + std::to_string(channels) + "x" +
                                std::to_string(size.height) + "x" + std::to_string(size.width) + ", got " +
                                std::to_string(t.channels) + "x" + std::to_string(t.height) + "x" +
                                std::to_string(t.width));
  }
  const int sizes[4] = {1, channels, size.height, size.width};
  return cv::Mat(4, sizes, CV_32F, const_cast<float*>(t.data.data()));
}

void checkBlob(const cv::Mat& m, int channels, cv::Size size, const char* what) {
  if (m.dims != 4 || m.type() != CV_32F || m.size[0] != 1 || m.size[1] != channels || m.size[2] != size.height ||
      m.size[3] != size.width) {
    throw std::invalid_argument(std::string("OnnxNetwork: input ") + what + " must be a 1x" +
                                std::to_string(channels) + "x" + std::to_string(size.height) + "x" +
                                std::to_string(size.width) + " CV_32F blob, got " + blobShape(m));
  }
}

// Inputs and outputs of the graph against the description (names, shapes):
// every one of `outputs` must be a graph output.
std::string checkGraph(const OnnxGraphInfo& graph, const ModelDescription& d,
                       const std::vector<std::pair<std::string, int>>& outputs) {
  for (const std::string& name : d.inputs) {
    const OnnxValueInfo* in = graph.findInput(name);
    if (!in) {
      std::string found;
      for (const OnnxValueInfo& v : graph.inputs) found += (found.empty() ? "" : ", ") + v.name;
      return "the model has no input '" + name + "' (its inputs: " + found + ")";
    }
    const std::vector<int64_t> expected = {1, ModelDescription::inputChannels(name), d.input_height, d.input_width};
    bool ok = in->shape.size() == 4;
    for (size_t i = 0; ok && i < 4; ++i) ok = in->shape[i] < 0 || in->shape[i] == expected[i];
    if (!ok) {
      return "input '" + name + "' should be " + shapeToString(expected) + " (input " + std::to_string(d.input_width) +
             " x " + std::to_string(d.input_height) + " px) but the model declares " + shapeToString(in->shape);
    }
  }
  for (const OnnxValueInfo& in : graph.inputs) {
    bool listed = false;
    for (const std::string& name : d.inputs) listed = listed || name == in.name;
    if (!listed) {
      return "the model has input '" + in.name + "' that the description does not list (a " +
             architectureName(d.architecture) + " model takes only the inputs listed there)";
    }
  }
  for (const auto& output : outputs) {
    if (!graph.findOutput(output.first)) {
      std::string found;
      for (const OnnxValueInfo& v : graph.outputs) found += (found.empty() ? "" : ", ") + v.name;
      return "the model has no output '" + output.first + "' (its outputs: " + found + ")";
    }
  }
  return "";
}

// The directory part of a path, with its slash ("" for a bare file name).
std::string directoryOf(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

}  // namespace

int scrubNonFinite(float* data, size_t count, float replacement) {
  int replaced = 0;
  for (size_t i = 0; i < count; ++i) {
    if (!std::isfinite(data[i])) {
      data[i] = replacement;
      ++replaced;
    }
  }
  return replaced;
}

int scrubNonFinite(HeadTensor* tensor, float replacement) {
  return scrubNonFinite(tensor->data.data(), tensor->data.size(), replacement);
}

void sigmoidInPlace(HeadTensor* tensor) {
  for (float& v : tensor->data) v = 1.0f / (1.0f + std::exp(-v));
}

std::string OnnxNetwork::descriptionPathFor(const std::string& onnx_path) {
  const size_t slash = onnx_path.find_last_of('/');
  const size_t dot = onnx_path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return onnx_path + ".yaml";
  return onnx_path.substr(0, dot) + ".yaml";
}

std::unique_ptr<OnnxNetwork> OnnxNetwork::load(const std::string& onnx_path, const std::string& description_path,
                                               std::string* error, const OnnxNetworkOptions& options) {
  auto fail = [&](const std::string& file, const std::string& why) -> std::unique_ptr<OnnxNetwork> {
    if (error) *error = file + ": " + why;
    return nullptr;
  };
  // 1. The description, then the ONNX file's declared inputs and outputs.
  std::unique_ptr<OnnxNetwork> network(new OnnxNetwork());
  std::string why;
  if (!loadModelDescription(description_path, &network->description_, &why)) {
    if (error) *error = why;
    return nullptr;
  }
  const ModelDescription& d = network->description_;
  if (!std::ifstream(onnx_path, std::ios::binary).good()) return fail(onnx_path, "cannot open the file");
  OnnxGraphInfo graph;
  if (!readOnnxGraphInfo(onnx_path, &graph, &why)) {
    if (error) *error = why;
    return nullptr;
  }
  why = checkGraph(graph, d, d.outputs);
  if (!why.empty()) return fail(onnx_path, why + " [description: " + description_path + "]");
  // The front graph instead, when the description has one and it is wanted:
  // its inputs as the model's, hm / hm_hp / features out, the sparse weights.
  std::string net_path = onnx_path;
  std::vector<std::pair<std::string, int>> outputs = d.outputs;
  if (options.sparse_heads && d.hasSparseHeads()) {
    net_path = directoryOf(description_path) + d.front_model;
    OnnxGraphInfo front;
    if (!std::ifstream(net_path, std::ios::binary).good())
      return fail(net_path, "cannot open the front graph that " + description_path + " names");
    if (!readOnnxGraphInfo(net_path, &front, &why, SparseHeads::tensorNames())) {
      if (error) *error = why;
      return nullptr;
    }
    why = network->sparse_.load(front, d);
    if (!why.empty()) return fail(net_path, why + " [description: " + description_path + "]");
    outputs = {{head::kHm, d.channels(head::kHm)},
               {head::kHmHp, d.channels(head::kHmHp)},
               {kFeatures, network->sparse_.featureChannels()}};
    why = checkGraph(front, d, outputs);
    if (!why.empty()) return fail(net_path, why + " [description: " + description_path + "]");
    network->sparse_cells_ = options.sparse_cells;
  }

  // 2. OpenCV DNN on the CPU.
  if (options.num_threads > 0) cv::setNumThreads(options.num_threads);
  try {
    network->net_ = readCpuNet(net_path);
  } catch (const cv::Exception& e) {
    return fail(net_path, "OpenCV DNN cannot read the model: " + trimmed(e.msg));
  }
  if (network->net_.empty()) return fail(net_path, "OpenCV DNN read an empty network");
  network->onnx_path_ = net_path;
  network->outputs_ = outputs;
  for (const auto& output : outputs) network->output_names_.push_back(output.first);
  network->preprocessor_ = Preprocessor(d);
  network->flip_test_ = options.flip_test;
  for (int c = 0; c < 3; ++c) network->image_pad_[c] = float(-d.mean[c] / d.std[c]);
  const cv::Size input_px = network->preprocessor_.inputPx();
  network->zeros_pre_hm_ = zerosBlob(1, input_px);
  network->zeros_pre_hm_hp_ = zerosBlob(8, input_px);

  // 3. One forward pass on zeros: every head must come out 1 x C x H/stride x W/stride.
  NetworkInputs zeros;
  zeros.image = zerosBlob(3, input_px);
  std::vector<cv::Mat> outs;
  try {
    network->net_.setInput(zeros.image, input::kImage);
    if (d.isTracking()) {
      network->net_.setInput(zeros.image, input::kPreImg);
      network->net_.setInput(network->zeros_pre_hm_, input::kPreHm);
      network->net_.setInput(network->zeros_pre_hm_hp_, input::kPreHmHp);
    }
    network->net_.forward(outs, network->output_names_);
  } catch (const cv::Exception& e) {
    return fail(net_path, "forward pass on zeros failed: " + trimmed(e.msg));
  }
  if (outs.size() != outputs.size()) {
    return fail(net_path, "OpenCV DNN returned " + std::to_string(outs.size()) + " outputs for " +
                              std::to_string(outputs.size()) + " requested");
  }
  const int rows = d.outputHeight(), cols = d.outputWidth();
  for (size_t i = 0; i < outs.size(); ++i) {
    const cv::Mat& m = outs[i];
    const int channels = outputs[i].second;
    if (m.dims != 4 || m.size[0] != 1 || m.size[1] != channels || m.size[2] != rows || m.size[3] != cols) {
      return fail(net_path, "output '" + outputs[i].first + "' should be 1x" + std::to_string(channels) + "x" +
                                 std::to_string(rows) + "x" + std::to_string(cols) + " (description " +
                                 description_path + ") but the model gives " + blobShape(m));
    }
  }
  if (options.flip_test == FlipTest::kAverage) {
    // 4. The mirrored pass's own copy of the net, warmed up here so that the
    // first frame does not pay for its allocations.
    try {
      network->mirror_net_ = readCpuNet(net_path);
      InferenceStats ignored;
      network->runNetOnce(network->mirror_net_, zeros, &ignored);
    } catch (const std::exception& e) {  // cv::Exception is one too
      return fail(net_path, std::string("the mirrored pass's copy failed: ") + e.what());
    }
  }
  return network;
}

Heads OnnxNetwork::infer(const cv::Mat& image_bgr, const PriorHeatmaps* prior, InferenceStats* stats) {
  // Check everything before any state changes, so a bad call leaves pre_img alone.
  if (image_bgr.empty() || image_bgr.type() != CV_8UC3) {
    throw std::invalid_argument("OnnxNetwork::infer: expected a non-empty 8-bit BGR image (CV_8UC3), got " +
                                cv::typeToString(image_bgr.type()) + (image_bgr.empty() ? " (empty)" : ""));
  }
  NetworkInputs inputs;
  if (isTracking() && prior) {
    const cv::Size s = preprocessor_.inputPx();
    inputs.pre_hm = priorBlob(prior->pre_hm, 1, s, "pre_hm");
    inputs.pre_hm_hp = priorBlob(prior->pre_hm_hp, 8, s, "pre_hm_hp");
  }

  InferenceStats local;
  const Clock::time_point start = Clock::now();
  // The previous frame's blob becomes pre_img; this frame's goes to current_blob_.
  std::swap(current_blob_, previous_blob_);
  preprocessor_.run(image_bgr, &current_blob_);
  local.preprocess_ms = msSince(start);

  inputs.image = current_blob_;
  if (isTracking()) inputs.pre_img = has_previous_ ? previous_blob_ : current_blob_;
  has_previous_ = true;
  Heads heads = runNet(inputs, &local);
  last_stats_ = local;
  if (stats) *stats = local;
  return heads;
}

Heads OnnxNetwork::forward(const NetworkInputs& inputs, InferenceStats* stats) {
  InferenceStats local;
  Heads heads = runNet(inputs, &local);
  last_stats_ = local;
  if (stats) *stats = local;
  return heads;
}

Heads OnnxNetwork::runNet(const NetworkInputs& in, InferenceStats* stats) {
  checkInputs(in);
  const bool mirror_only = flip_test_ == FlipTest::kAlternate && passes_++ % 2 == 1;
  const bool both = flip_test_ == FlipTest::kAverage;
  cv::Mat features, features_mirrored;  // filled by the front graph only
  if (!mirror_only && !both) {
    Heads heads = runNetOnce(net_, in, stats, &features);
    const Clock::time_point sparse_start = Clock::now();
    addSparseHeads(&heads, features);
    stats->copy_ms += msSince(sparse_start);
    return heads;
  }
  // The mirrored pass: every input mirrored the same way, the corner priors
  // relabelled, into buffers kept from frame to frame.
  const Clock::time_point start = Clock::now();
  NetworkInputs& mirrored = mirrored_inputs_;
  mirrorBlob(in.image, &mirrored.image, image_pad_);
  if (isTracking()) {
    mirrorBlob(in.pre_img.empty() ? in.image : in.pre_img, &mirrored.pre_img, image_pad_);
    mirrorBlob(in.pre_hm.empty() ? zeros_pre_hm_ : in.pre_hm, &mirrored.pre_hm);
    mirrorBlob(in.pre_hm_hp.empty() ? zeros_pre_hm_hp_ : in.pre_hm_hp, &mirrored.pre_hm_hp, {{0.f, 0.f, 0.f}},
               mirroredCornerChannels());
  }
  const double mirror_ms = msSince(start);
  if (mirror_only) {
    Heads heads_mirrored = runNetOnce(net_, mirrored, stats, &features);
    addSparseHeads(&heads_mirrored, features);
    Heads heads = unmirrorHeads(heads_mirrored);
    stats->copy_ms = msSince(start) - stats->forward_ms;  // mirror, copy, sparse heads, map back
    return heads;
  }
  // Both passes side by side, each on its own copy of the net: one 256 x 256
  // pass leaves part of a second core idle, so together they take less than one
  // after the other (models/box_synthetic.md: 0.93 of it on 2 cores). If the plain
  // pass throws, the future's destructor still waits for the mirrored one.
  const Clock::time_point forward_start = Clock::now();
  InferenceStats second;
  std::future<Heads> pending =
      std::async(std::launch::async, [&] { return runNetOnce(mirror_net_, mirrored, &second, &features_mirrored); });
  Heads heads = runNetOnce(net_, in, stats, &features);
  Heads heads_mirrored = pending.get();
  const double both_ms = msSince(forward_start);
  const Clock::time_point merge_start = Clock::now();
  addSparseHeads(&heads, features, &heads_mirrored, features_mirrored);
  averageWithMirrored(&heads, heads_mirrored);
  stats->forward_ms = both_ms - stats->copy_ms;  // wall clock of the two passes
  stats->copy_ms += mirror_ms + msSince(merge_start);
  stats->nonfinite_count += second.nonfinite_count;
  return heads;
}

void OnnxNetwork::addSparseHeads(Heads* heads, const cv::Mat& features, Heads* mirrored,
                                 const cv::Mat& mirrored_features) {
  if (!usesSparseHeads()) return;
  cell_mask_.assign(size_t(heads->height) * heads->width, kCellNone);
  SparseHeads::markCells(*heads, sparse_cells_, false, &cell_mask_);
  if (mirrored) SparseHeads::markCells(*mirrored, sparse_cells_, true, &cell_mask_);
  sparse_.evaluate(features, cell_mask_, false, heads);
  if (mirrored) sparse_.evaluate(mirrored_features, cell_mask_, true, mirrored);
}

void OnnxNetwork::checkInputs(const NetworkInputs& in) const {
  const cv::Size s = preprocessor_.inputPx();
  checkBlob(in.image, 3, s, input::kImage);
  if (isTracking()) {
    checkBlob(in.pre_img.empty() ? in.image : in.pre_img, 3, s, input::kPreImg);
    checkBlob(in.pre_hm.empty() ? zeros_pre_hm_ : in.pre_hm, 1, s, input::kPreHm);
    checkBlob(in.pre_hm_hp.empty() ? zeros_pre_hm_hp_ : in.pre_hm_hp, 8, s, input::kPreHmHp);
  }
}

Heads OnnxNetwork::runNetOnce(cv::dnn::Net& net, const NetworkInputs& in, InferenceStats* stats,
                              cv::Mat* features) const {
  const cv::Mat& pre_img = in.pre_img.empty() ? in.image : in.pre_img;
  const cv::Mat& pre_hm = in.pre_hm.empty() ? zeros_pre_hm_ : in.pre_hm;
  const cv::Mat& pre_hm_hp = in.pre_hm_hp.empty() ? zeros_pre_hm_hp_ : in.pre_hm_hp;

  Clock::time_point start = Clock::now();
  std::vector<cv::Mat> outs;
  try {
    net.setInput(in.image, input::kImage);
    if (isTracking()) {
      net.setInput(pre_img, input::kPreImg);
      net.setInput(pre_hm, input::kPreHm);
      net.setInput(pre_hm_hp, input::kPreHmHp);
    }
    // By name: getUnconnectedOutLayersNames() is sorted, not in ONNX order.
    net.forward(outs, output_names_);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(onnx_path_ + ": forward failed: " + trimmed(e.msg));
  }
  stats->forward_ms = msSince(start);

  start = Clock::now();
  Heads heads;
  heads.height = description_.outputHeight();
  heads.width = description_.outputWidth();
  stats->nonfinite_count = 0;
  for (size_t i = 0; i < output_names_.size(); ++i) {
    const std::string& name = output_names_[i];
    const int channels = outputs_[i].second;
    cv::Mat& m = outs.at(i);
    if (m.total() != size_t(channels) * heads.height * heads.width || m.type() != CV_32F) {
      throw std::runtime_error(onnx_path_ + ": output '" + name + "' came out as " + blobShape(m));
    }
    if (name == kFeatures) {
      // Kept as it is (the sparse heads read it next); NaN counted and zeroed.
      if (!features) continue;
      if (!m.isContinuous()) m = m.clone();
      stats->nonfinite_count += scrubNonFinite(m.ptr<float>(), m.total(), 0.0f);
      *features = m;
      continue;
    }
    HeadTensor& t = heads.add(name, channels);
    if (m.isContinuous()) {
      std::copy(m.ptr<float>(), m.ptr<float>() + t.data.size(), t.data.begin());
    } else {
      cv::Mat(m.clone()).reshape(1, 1).copyTo(cv::Mat(1, int(t.data.size()), CV_32F, t.data.data()));
    }
    if (isHeatmap(name) && !description_.heatmaps_activated) {
      // Logits: a non-finite one means "no object" (sigmoid of -100 is 0 in float).
      stats->nonfinite_count += scrubNonFinite(&t, -100.0f);
      sigmoidInPlace(&t);
    } else {
      stats->nonfinite_count += scrubNonFinite(&t, 0.0f);
    }
  }
  stats->copy_ms = msSince(start);
  return heads;
}

}  // namespace centerpose_track
