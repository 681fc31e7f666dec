// Reads an ONNX model's graph inputs and outputs with a minimal protobuf wire
// reader (ModelProto.graph = 7; GraphProto.initializer = 5, input = 11,
// output = 12; ValueInfoProto.name = 1, type = 2; TypeProto.tensor_type = 1;
// Tensor.shape = 2; TensorShapeProto.dim = 1; Dimension.dim_value = 1;
// TensorProto.dims = 1, data_type = 2, float_data = 4, name = 8, raw_data = 9).
#include "centerpose_track/core/onnx_graph_info.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>

namespace centerpose_track {
namespace {

// One length-delimited protobuf message being read field by field.
class WireReader {
 public:
  WireReader(const uint8_t* begin, const uint8_t* end) : p_(begin), end_(end) {}

  bool done() const { return p_ >= end_; }
  bool ok() const { return ok_; }

  bool varint(uint64_t* value) {
    uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (p_ >= end_) return ok_ = false;
      const uint8_t byte = *p_++;
      v |= uint64_t(byte & 0x7f) << shift;
      if (!(byte & 0x80)) {
        *value = v;
        return true;
      }
    }
    return ok_ = false;
  }

  // Reads the next field key; false at the end or on an error.
  bool next(uint32_t* field, uint32_t* wire_type) {
    if (done() || !ok_) return false;
    uint64_t key = 0;
    if (!varint(&key)) return false;
    *field = uint32_t(key >> 3);
    *wire_type = uint32_t(key & 7);
    return true;
  }

  // Length-delimited payload of the current field.
  bool bytes(WireReader* sub) {
    uint64_t length = 0;
    if (!varint(&length) || length > uint64_t(end_ - p_)) return ok_ = false;
    *sub = WireReader(p_, p_ + length);
    p_ += length;
    return true;
  }

  bool skip(uint32_t wire_type) {
    uint64_t ignored = 0;
    WireReader sub(nullptr, nullptr);
    switch (wire_type) {
      case 0: return varint(&ignored);
      case 1: return advance(8);
      case 2: return bytes(&sub);
      case 5: return advance(4);
      default: return ok_ = false;  // groups (3, 4) do not occur in ONNX
    }
  }

  std::string str() const { return std::string(reinterpret_cast<const char*>(p_), end_ - p_); }
  size_t size() const { return size_t(end_ - p_); }
  // A fixed 32-bit field (wire type 5).
  bool fixed32(uint32_t* value) {
    if (size_t(end_ - p_) < 4) return ok_ = false;
    *value = uint32_t(p_[0]) | uint32_t(p_[1]) << 8 | uint32_t(p_[2]) << 16 | uint32_t(p_[3]) << 24;
    p_ += 4;
    return true;
  }

 private:
  bool advance(size_t n) {
    if (n > size_t(end_ - p_)) return ok_ = false;
    p_ += n;
    return true;
  }
  const uint8_t* p_;
  const uint8_t* end_;
  bool ok_ = true;
};

bool readShape(WireReader shape, std::vector<int64_t>* dims) {
  uint32_t field, wire;
  while (shape.next(&field, &wire)) {
    if (field == 1 && wire == 2) {  // Dimension
      WireReader dim(nullptr, nullptr);
      if (!shape.bytes(&dim)) return false;
      int64_t size = -1;
      uint32_t f, w;
      while (dim.next(&f, &w)) {
        uint64_t v = 0;
        if (f == 1 && w == 0) {
          if (!dim.varint(&v)) return false;
          size = int64_t(v);
        } else if (!dim.skip(w)) {
          return false;
        }
      }
      if (!dim.ok()) return false;
      dims->push_back(size);
    } else if (!shape.skip(wire)) {
      return false;
    }
  }
  return shape.ok();
}

bool readValueInfo(WireReader value_info, OnnxValueInfo* out) {
  uint32_t field, wire;
  while (value_info.next(&field, &wire)) {
    WireReader sub(nullptr, nullptr);
    if (field == 1 && wire == 2) {
      if (!value_info.bytes(&sub)) return false;
      out->name = sub.str();
    } else if (field == 2 && wire == 2) {  // TypeProto
      if (!value_info.bytes(&sub)) return false;
      uint32_t f, w;
      while (sub.next(&f, &w)) {
        WireReader tensor(nullptr, nullptr);
        if (f == 1 && w == 2) {  // TypeProto.Tensor
          if (!sub.bytes(&tensor)) return false;
          uint32_t tf, tw;
          while (tensor.next(&tf, &tw)) {
            WireReader shape(nullptr, nullptr);
            if (tf == 2 && tw == 2) {
              if (!tensor.bytes(&shape) || !readShape(shape, &out->shape)) return false;
            } else if (!tensor.skip(tw)) {
              return false;
            }
          }
          if (!tensor.ok()) return false;
        } else if (!sub.skip(w)) {
          return false;
        }
      }
      if (!sub.ok()) return false;
    } else if (!value_info.skip(wire)) {
      return false;
    }
  }
  return value_info.ok();
}

// TensorProto.name = 8.
bool readInitializerName(WireReader tensor, std::string* name) {
  uint32_t field, wire;
  while (tensor.next(&field, &wire)) {
    WireReader sub(nullptr, nullptr);
    if (field == 8 && wire == 2) {
      if (!tensor.bytes(&sub)) return false;
      *name = sub.str();
    } else if (!tensor.skip(wire)) {
      return false;
    }
  }
  return tensor.ok();
}

float floatFromBits(uint32_t bits) {
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

// A float32 TensorProto: dims, then raw_data (little-endian) or float_data
// (packed or not). *type_ok is false for another data type.
bool readFloatTensor(WireReader tensor, OnnxTensor* out, bool* type_ok) {
  uint64_t data_type = 1;
  uint32_t field, wire;
  while (tensor.next(&field, &wire)) {
    WireReader sub(nullptr, nullptr);
    uint64_t v = 0;
    uint32_t bits = 0;
    if (field == 1 && wire == 0) {
      if (!tensor.varint(&v)) return false;
      out->dims.push_back(int64_t(v));
    } else if (field == 1 && wire == 2) {  // packed dims
      if (!tensor.bytes(&sub)) return false;
      while (!sub.done())
        if (sub.varint(&v)) out->dims.push_back(int64_t(v)); else return false;
    } else if (field == 2 && wire == 0) {
      if (!tensor.varint(&data_type)) return false;
    } else if (field == 4 && wire == 5) {
      if (!tensor.fixed32(&bits)) return false;
      out->values.push_back(floatFromBits(bits));
    } else if ((field == 4 || field == 9) && wire == 2) {  // packed float_data, or raw_data (never both)
      if (!tensor.bytes(&sub) || sub.size() % 4 != 0) return false;
      while (!sub.done())
        if (sub.fixed32(&bits)) out->values.push_back(floatFromBits(bits)); else return false;
    } else if (!tensor.skip(wire)) {
      return false;
    }
  }
  *type_ok = data_type == 1;  // TensorProto.FLOAT
  return tensor.ok();
}

}  // namespace

const OnnxValueInfo* OnnxGraphInfo::findInput(const std::string& name) const {
  for (const OnnxValueInfo& v : inputs)
    if (v.name == name) return &v;
  return nullptr;
}

const OnnxValueInfo* OnnxGraphInfo::findOutput(const std::string& name) const {
  for (const OnnxValueInfo& v : outputs)
    if (v.name == name) return &v;
  return nullptr;
}

bool readOnnxGraphInfo(const std::string& onnx_path, OnnxGraphInfo* info, std::string* error,
                       const std::vector<std::string>& tensor_names) {
  auto fail = [&](const std::string& why) {
    if (error) *error = onnx_path + ": " + why;
    return false;
  };
  std::ifstream file(onnx_path, std::ios::binary);
  if (!file) return fail("cannot open the file");
  const std::vector<uint8_t> data((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  if (data.empty()) return fail("the file is empty");

  WireReader model(data.data(), data.data() + data.size());
  std::vector<OnnxValueInfo> inputs, outputs;
  std::set<std::string> initializers;
  const std::set<std::string> wanted(tensor_names.begin(), tensor_names.end());
  std::map<std::string, OnnxTensor> tensors;
  bool found_graph = false;
  uint32_t field, wire;
  while (model.next(&field, &wire)) {
    if (field != 7 || wire != 2) {
      if (!model.skip(wire)) break;
      continue;
    }
    WireReader graph(nullptr, nullptr);
    if (!model.bytes(&graph)) break;
    found_graph = true;
    uint32_t f, w;
    while (graph.next(&f, &w)) {
      WireReader sub(nullptr, nullptr);
      if ((f == 11 || f == 12) && w == 2) {
        OnnxValueInfo value;
        if (!graph.bytes(&sub) || !readValueInfo(sub, &value)) return fail("malformed ONNX graph input/output");
        (f == 11 ? inputs : outputs).push_back(value);
      } else if (f == 5 && w == 2) {
        std::string name;
        if (!graph.bytes(&sub) || !readInitializerName(sub, &name)) return fail("malformed ONNX initializer");
        initializers.insert(name);
        if (wanted.count(name)) {
          OnnxTensor tensor;
          bool type_ok = false;
          if (!readFloatTensor(sub, &tensor, &type_ok)) return fail("malformed ONNX initializer '" + name + "'");
          if (!type_ok) return fail("initializer '" + name + "' is not float32");
          size_t count = 1;
          for (int64_t d : tensor.dims) count *= size_t(std::max<int64_t>(d, 0));
          if (count != tensor.values.size())
            return fail("initializer '" + name + "' holds " + std::to_string(tensor.values.size()) +
                        " values for shape " + shapeToString(tensor.dims));
          tensors[name] = std::move(tensor);
        }
      } else if (!graph.skip(w)) {
        return fail("malformed ONNX graph");
      }
    }
    if (!graph.ok()) return fail("malformed ONNX graph");
  }
  if (!model.ok() || !found_graph) return fail("not an ONNX model (no graph found)");

  info->inputs.clear();
  // Old exporters list the weights among the inputs too: those are not fed.
  for (const OnnxValueInfo& v : inputs)
    if (!initializers.count(v.name)) info->inputs.push_back(v);
  info->outputs = outputs;
  info->tensors = std::move(tensors);
  return true;
}

std::string shapeToString(const std::vector<int64_t>& shape) {
  std::ostringstream out;
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i) out << "x";
    if (shape[i] < 0) {
      out << "?";
    } else {
      out << shape[i];
    }
  }
  return out.str();
}

}  // namespace centerpose_track
