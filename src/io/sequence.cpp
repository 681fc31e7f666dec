// Reads and writes the annotated sequence format (docs/sequence_format.md) with
// nlohmann_json: the renderer's output, the evaluation's and bag writer's input.
#include "centerpose_track/io/sequence.h"

#include <algorithm>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

namespace centerpose_track {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kFormatName = "centerpose_track/sequence";
constexpr int kFormatVersion = 1;

// 4x4 row-major, 16 numbers.
json poseToJson(const Eigen::Isometry3d& T) {
  json out = json::array();
  const Eigen::Matrix4d M = T.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out.push_back(M(r, c));
  return out;
}

Eigen::Isometry3d poseFromJson(const json& j) {
  if (!j.is_array() || j.size() != 16) throw std::runtime_error("a pose needs 16 numbers");
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = j.at(r * 4 + c).get<double>();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = M.topLeftCorner<3, 3>();
  T.translation() = M.topRightCorner<3, 1>();
  return T;
}

json vecToJson(const Eigen::VectorXd& v) {
  json out = json::array();
  for (int i = 0; i < v.size(); ++i) out.push_back(v[i]);
  return out;
}

template <int N>
Eigen::Matrix<double, N, 1> vecFromJson(const json& j) {
  if (!j.is_array() || int(j.size()) != N) throw std::runtime_error("wrong vector length");
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) v[i] = j.at(i).get<double>();
  return v;
}

json frameObjectToJson(const FrameObject& o) {
  json j;
  j["id"] = o.id;
  j["T_camera_object"] = poseToJson(o.T_camera_object);
  json kps = json::array(), vis = json::array();
  for (int i = 0; i < kNumKeypoints; ++i) {
    kps.push_back({o.keypoints_px[i].x(), o.keypoints_px[i].y()});
    vis.push_back(bool(o.keypoint_visible[i]));
  }
  j["keypoints_px"] = kps;
  j["keypoint_visible"] = vis;
  j["box_px"] = vecToJson(o.box_px);
  j["visible_fraction"] = o.visible_fraction;
  return j;
}

FrameObject frameObjectFromJson(const json& j) {
  FrameObject o;
  o.id = j.at("id").get<int>();
  o.T_camera_object = poseFromJson(j.at("T_camera_object"));
  const json& kps = j.at("keypoints_px");
  if (!kps.is_array() || kps.size() != kNumKeypoints)
    throw std::runtime_error("keypoints_px needs 9 entries");
  for (int i = 0; i < kNumKeypoints; ++i) o.keypoints_px[i] = vecFromJson<2>(kps.at(i));
  const json& vis = j.at("keypoint_visible");
  if (!vis.is_array() || vis.size() != kNumKeypoints)
    throw std::runtime_error("keypoint_visible needs 9 entries");
  for (int i = 0; i < kNumKeypoints; ++i) o.keypoint_visible[i] = vis.at(i).get<bool>();
  o.box_px = vecFromJson<4>(j.at("box_px"));
  o.visible_fraction = j.at("visible_fraction").get<double>();
  return o;
}

json sequenceToJson(const Sequence& s) {
  json j;
  j["format"] = kFormatName;
  j["version"] = kFormatVersion;
  j["name"] = s.name;
  if (s.seed >= 0) j["seed"] = s.seed;
  j["category"] = s.category;
  j["image_width"] = s.camera.width;
  j["image_height"] = s.camera.height;
  j["frame_rate"] = s.frame_rate;
  j["camera"] = {{"fx", s.camera.fx}, {"fy", s.camera.fy}, {"cx", s.camera.cx},
                 {"cy", s.camera.cy}, {"distortion", s.camera.distortion}};
  json objects = json::array();
  for (const SequenceObject& o : s.objects) {
    json jo = {{"id", o.id},
               {"category", o.category},
               {"dimensions_m", vecToJson(o.dimensions_m)},
               {"T_world_object", poseToJson(o.T_world_object)}};
    if (o.symmetry == ObjectSymmetry::kCube) jo["symmetry"] = "cube";  // absent: none (the renders' files unchanged)
    objects.push_back(jo);
  }
  j["objects"] = objects;
  json frames = json::array();
  for (const SequenceFrame& f : s.frames) {
    json jf;
    jf["index"] = f.index;
    jf["image"] = f.image;
    jf["stamp"] = f.stamp;
    jf["T_world_camera"] = poseToJson(f.T_world_camera);
    json fo = json::array();
    for (const FrameObject& o : f.objects) fo.push_back(frameObjectToJson(o));
    jf["objects"] = fo;
    frames.push_back(jf);
  }
  j["frames"] = frames;
  return j;
}

void sequenceFromJson(const json& j, Sequence* s) {
  if (j.value("format", std::string()) != kFormatName)
    throw std::runtime_error("not a centerpose_track/sequence file");
  if (j.value("version", 0) != kFormatVersion)
    throw std::runtime_error("unsupported version " + std::to_string(j.value("version", 0)));
  s->name = j.value("name", std::string());
  s->seed = j.contains("seed") ? j.at("seed").get<long long>() : -1;
  s->category = j.value("category", std::string());
  s->frame_rate = j.value("frame_rate", 30.0);
  s->camera = CameraIntrinsics();
  s->camera.width = j.at("image_width").get<int>();
  s->camera.height = j.at("image_height").get<int>();
  const json& cam = j.at("camera");
  s->camera.fx = cam.at("fx").get<double>();
  s->camera.fy = cam.at("fy").get<double>();
  s->camera.cx = cam.at("cx").get<double>();
  s->camera.cy = cam.at("cy").get<double>();
  if (cam.contains("distortion"))
    s->camera.distortion = cam.at("distortion").get<std::vector<double>>();
  if (!s->camera.isValid()) throw std::runtime_error("invalid camera intrinsics");
  s->objects.clear();
  for (const json& jo : j.at("objects")) {
    SequenceObject o;
    o.id = jo.at("id").get<int>();
    o.category = jo.value("category", s->category);
    o.dimensions_m = vecFromJson<3>(jo.at("dimensions_m"));
    o.T_world_object = poseFromJson(jo.at("T_world_object"));
    const std::string symmetry = jo.value("symmetry", std::string("none"));
    if (symmetry == "cube") o.symmetry = ObjectSymmetry::kCube;
    else if (symmetry != "none") throw std::runtime_error("unknown object symmetry '" + symmetry + "' (none, cube)");
    s->objects.push_back(o);
  }
  s->frames.clear();
  for (const json& jf : j.at("frames")) {
    SequenceFrame f;
    f.index = jf.at("index").get<int>();
    f.image = jf.at("image").get<std::string>();
    f.stamp = jf.contains("stamp") ? jf.at("stamp").get<double>() : f.index / s->frame_rate;
    f.T_world_camera = poseFromJson(jf.at("T_world_camera"));
    for (const json& jo : jf.at("objects")) f.objects.push_back(frameObjectFromJson(jo));
    s->frames.push_back(std::move(f));
  }
}

}  // namespace

const SequenceObject* Sequence::object(int id) const {
  for (const SequenceObject& o : objects)
    if (o.id == id) return &o;
  return nullptr;
}

bool loadSequence(const std::string& folder, Sequence* sequence, std::string* error) {
  const fs::path file = fs::path(folder) / "annotation.json";
  std::ifstream in(file);
  if (!in) {
    if (error) *error = "cannot open " + file.string();
    return false;
  }
  try {
    const json j = json::parse(in);
    sequenceFromJson(j, sequence);
  } catch (const std::exception& e) {
    if (error) *error = file.string() + ": " + e.what();
    return false;
  }
  return true;
}

bool saveSequence(const std::string& folder, const Sequence& sequence, std::string* error) {
  std::error_code ec;
  fs::create_directories(folder, ec);
  const fs::path file = fs::path(folder) / "annotation.json";
  std::ofstream out(file);
  if (!out) {
    if (error) *error = "cannot write " + file.string();
    return false;
  }
  out << sequenceToJson(sequence).dump(1) << "\n";
  if (!out) {
    if (error) *error = "write failed: " + file.string();
    return false;
  }
  return true;
}

std::vector<std::string> listSequences(const std::string& root) {
  std::vector<std::string> folders;
  std::error_code ec;
  if (fs::exists(fs::path(root) / "annotation.json", ec)) return {root};
  if (!fs::is_directory(root, ec)) return folders;
  for (const auto& entry : fs::directory_iterator(root, ec))
    if (entry.is_directory() && fs::exists(entry.path() / "annotation.json"))
      folders.push_back(entry.path().string());
  std::sort(folders.begin(), folders.end());
  return folders;
}

}  // namespace centerpose_track
