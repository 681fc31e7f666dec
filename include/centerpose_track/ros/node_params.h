// The TrackerNodelet's parameters (config/tracker.yaml documents each one) and
// the one function that reads and checks them.
#pragma once

#include <string>

#include <ros/node_handle.h>

#include "centerpose_track/core/pipeline.h"

namespace centerpose_track {

struct NodeParams {
  // Input.
  std::string image_transport = "raw";
  bool input_is_rectified = false;  // true: intrinsics from P, no distortion
  int queue_size = 1;               // frames waiting for the worker; when full, the oldest is dropped
  // Outputs.
  bool publish_tf = true;
  std::string tf_prefix;            // tf child frame = <tf_prefix><class>_<track_id>
  std::string output_frame;         // empty: no ~cuboids_output_frame
  double tf_timeout_s = 0.05;       // tf2 lookup wait for output_frame
  double marker_lifetime_s = 0.5;   // 0 = markers never expire
  bool reset_on_time_jump = true;   // stamp going back (bag loop): reset tracks
  // Category.
  std::string category = "box";
  std::string class_name;           // name in messages and tf; default = category
  double object_height_m = 0.0;     // > 0: metric poses (height in metres); 0 = up to scale
  // Metric scale from the plane the objects stand on: support_frame's
  // z = support_offset_m plane (normal +z); empty = off.
  std::string support_frame;
  double support_offset_m = 0.0;
  double support_min_angle_deg = 3.0;  // camera rays closer to the plane than this give no scale
  PipelineConfig pipeline;
};

// Reads every parameter from the private node handle: top level, ~core/<field>
// for CoreParams, then the section categories/<category> (model,
// model_description, object_height_m, and any CoreParams key as a per-category
// threshold), then the top-level `model` / `model_description` overrides (the
// launch file's args; a `model` alone takes the <stem>.yaml beside it).
// Returns false with *error on a bad value (unknown category, negative height...).
bool loadNodeParams(const ros::NodeHandle& pnh, NodeParams* params, std::string* error);

}  // namespace centerpose_track
