// Ground-truth cuboids -> network head targets, exactly as docs/head_targets.md
// defines them (the Python training targets implement the same page). Also the
// core of the SimulatedNetwork: its output is what the Decoder inverts.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "centerpose_track/core/cuboid.h"
#include "centerpose_track/core/heads.h"
#include "centerpose_track/core/letterbox.h"

namespace centerpose_track {

// One annotated object of one frame.
struct EncoderObject {
  int id = -1;        // matches objects across frames (tracking targets)
  int class_id = 0;   // hm channel
  Keypoints2d keypoints_px{};  // image pixels, index 0 = centre (unused), 1..8 corners
  Eigen::Vector3d dimensions_m{1, 1, 1};  // (width x, height y, depth z), any unit
  double visible_fraction = 1.0;          // < min_visible_fraction: skipped
};

struct HeadEncoderOptions {
  int num_classes = 1;
  double min_overlap = 0.7;           // CornerNet radius (step 4)
  double min_visible_fraction = 0.1;  // step 2
  bool tracking_heads = true;         // write tracking, tracking_hp (CenterPoseTrack)
  bool uncertainty_heads = true;      // write hps_uncertainty, scale_uncertainty
  // The uncertainty heads have no training target (step 10); for a decodable
  // output they are set to log(lambda sigma^2) with these sigmas.
  double hps_sigma_cells = 0.1;
  double scale_sigma = 0.01;
  // Also write the 0/1 masks as 1-channel tensors "<head>_mask".
  bool write_masks = true;
};

// Mask tensors (1 channel each, 1 where the head has a target, else 0) written
// when write_masks is set: wh_mask, reg_mask, hps_mask, scale_mask (all at the
// centre cells; hps_mask also covers hps_uncertainty, scale_mask covers
// scale_uncertainty), hp_offset_mask (at the drawn corner cells), tracking_mask
// (centre cells of objects present in the previous frame; covers tracking and
// tracking_hp). The Decoder ignores every tensor it does not know.
std::string maskName(const std::string& head_name);

// Where one object's targets went (head cells); `encoded` is false for a
// skipped object.
struct EncodedObject {
  bool encoded = false;
  int radius = 0;
  Eigen::Vector2i center_cell{0, 0};
  Eigen::Vector2d center_cells{0, 0};  // box centre c
  std::array<Eigen::Vector2d, kNumCorners> corner_cells{};  // q_1..q_8
  std::array<bool, kNumCorners> corner_drawn{};               // drawn into hm_hp
  bool has_previous = false;
};

class HeadEncoder {
 public:
  explicit HeadEncoder(const HeadEncoderOptions& options = HeadEncoderOptions());

  // All heads (and masks) for one frame. `previous`: the previous frame's
  // annotation for the tracking heads (objects matched by id); nullptr = none.
  Heads encode(const std::vector<EncoderObject>& objects, const Letterbox& letterbox,
               const std::vector<EncoderObject>* previous = nullptr) const;

  // Zero-filled heads of the letterbox's output size with every head enabled by
  // the options (reusing `heads`' buffers where the shapes already match).
  void allocate(const Letterbox& letterbox, Heads* heads) const;

  // Adds one object's targets to allocated heads (steps 1-9). The hm_hp corners
  // and hp_offset come from `heatmap_keypoints_px` when given (the
  // SimulatedNetwork's independent heatmap noise), else from the object.
  EncodedObject encodeObject(const EncoderObject& object, const Letterbox& letterbox,
                             const EncoderObject* previous, Heads* heads,
                             const Keypoints2d* heatmap_keypoints_px = nullptr) const;

  const HeadEncoderOptions& options() const { return options_; }

 private:
  HeadEncoderOptions options_;
};

}  // namespace centerpose_track
