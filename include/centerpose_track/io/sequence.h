// The annotated sequence format of docs/sequence_format.md: what the renderer
// writes and the training code, the evaluation and the bag writer read.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "centerpose_track/core/camera.h"
#include "centerpose_track/core/cuboid.h"

namespace centerpose_track {

// Labellings of an object's corners that are the same object in space: a box
// has its front (none: one labelling, up to the half turns the metrics already
// allow); a cube has 24 (every rotation that maps it onto itself), so a real
// cube's corners can be labelled in any of them (docs/evaluation.md).
enum class ObjectSymmetry { kNone, kCube };

struct SequenceObject {
  int id = 0;
  std::string category;
  Eigen::Vector3d dimensions_m{1, 1, 1};  // width (x), height (y), depth (z)
  Eigen::Isometry3d T_world_object = Eigen::Isometry3d::Identity();
  ObjectSymmetry symmetry = ObjectSymmetry::kNone;  // JSON "symmetry": "none" (default) or "cube"
};

struct FrameObject {
  int id = 0;
  Eigen::Isometry3d T_camera_object = Eigen::Isometry3d::Identity();
  Keypoints2d keypoints_px{};                      // Objectron order
  std::array<bool, kNumKeypoints> keypoint_visible{};
  Eigen::Vector4d box_px{0, 0, 0, 0};              // clipped to the image
  double visible_fraction = 0.0;
};

struct SequenceFrame {
  int index = 0;
  std::string image;  // relative to the sequence folder
  double stamp = 0.0;  // seconds
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  std::vector<FrameObject> objects;
};

struct Sequence {
  std::string name;
  long long seed = -1;  // -1: not rendered by us
  std::string category;
  double frame_rate = 30.0;
  CameraIntrinsics camera;  // width/height are the image size
  std::vector<SequenceObject> objects;
  std::vector<SequenceFrame> frames;

  const SequenceObject* object(int id) const;
};

// Reads <folder>/annotation.json. Returns false and fills *error on failure.
bool loadSequence(const std::string& folder, Sequence* sequence, std::string* error);
// Writes <folder>/annotation.json (images are written by the caller).
bool saveSequence(const std::string& folder, const Sequence& sequence, std::string* error);
// Lists sequence folders (those holding annotation.json) directly below root,
// sorted by name; root itself if it is one.
std::vector<std::string> listSequences(const std::string& root);

}  // namespace centerpose_track
