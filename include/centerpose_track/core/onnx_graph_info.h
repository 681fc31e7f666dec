// The declared inputs and outputs (names, shapes) of an ONNX model, read from the
// file's protobuf without the onnx library. OnnxNetwork uses it to check a model
// against its description (docs/model_description.md): OpenCV DNN 4.6 neither
// lists its inputs nor rejects an input of another size than the one declared.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace centerpose_track {

struct OnnxValueInfo {
  std::string name;
  // One entry per dimension: the fixed size, or -1 for a symbolic / unknown one.
  std::vector<int64_t> shape;
};

// A float32 initializer (weights) of the graph.
struct OnnxTensor {
  std::vector<int64_t> dims;
  std::vector<float> values;  // row-major, the product of dims
};

struct OnnxGraphInfo {
  std::vector<OnnxValueInfo> inputs;   // graph inputs that are not initializers
  std::vector<OnnxValueInfo> outputs;
  std::map<std::string, OnnxTensor> tensors;  // the initializers asked for by name

  const OnnxValueInfo* findInput(const std::string& name) const;
  const OnnxValueInfo* findOutput(const std::string& name) const;
};

// Parses the model file, and the float32 initializers named in tensor_names
// (raw_data or float_data; one of another type is an error, a missing one is
// just absent from info->tensors). Returns false and sets *error on an
// unreadable file or malformed protobuf.
bool readOnnxGraphInfo(const std::string& onnx_path, OnnxGraphInfo* info, std::string* error,
                       const std::vector<std::string>& tensor_names = {});

// "1x3x256x256" ("?" for unknown dimensions).
std::string shapeToString(const std::vector<int64_t>& shape);

}  // namespace centerpose_track
