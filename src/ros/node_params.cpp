// Reads the TrackerNodelet's parameters (config/tracker.yaml) into NodeParams,
// including every CoreParams threshold (SPEC 2, 4, 5), and checks their values.
#include "centerpose_track/ros/node_params.h"

#include <cmath>
#include <sstream>

namespace centerpose_track {
namespace {

// Reads ~<ns>/<name> into *value if present (keeps the default otherwise).
template <typename T>
void read(const ros::NodeHandle& nh, const std::string& name, T* value) {
  nh.param(name, *value, *value);
}

void readCoreParams(const ros::NodeHandle& core, CoreParams* p) {
  read(core, "max_detections", &p->max_detections);
  read(core, "vis_thresh", &p->vis_thresh);
  read(core, "hm_hp_thresh", &p->hm_hp_thresh);
  read(core, "hm_hp_window", &p->hm_hp_window);
  read(core, "hm_corner_max_dist", &p->hm_corner_max_dist);
  read(core, "box_nms_iou", &p->box_nms_iou);
  read(core, "soft_nms_sigma", &p->soft_nms_sigma);
  read(core, "default_disp_sigma_cells", &p->default_disp_sigma_cells);
  read(core, "default_scale_sigma", &p->default_scale_sigma);
  std::string association = p->association == AssociationMethod::kHungarian ? "hungarian" : "greedy";
  read(core, "association", &association);
  p->association = association == "hungarian" ? AssociationMethod::kHungarian : AssociationMethod::kGreedy;
  read(core, "use_kalman_filter", &p->use_kalman_filter);
  read(core, "use_dimension_filter", &p->use_dimension_filter);
  read(core, "relabel_half_turn", &p->relabel_half_turn);
  read(core, "relabel_quarter_turn", &p->relabel_quarter_turn);
  read(core, "half_turn_track_after", &p->half_turn_track_after);
  read(core, "new_thresh", &p->new_thresh);
  read(core, "max_age", &p->max_age);
  read(core, "confirm_hits", &p->confirm_hits);
  read(core, "velocity_variance_px2", &p->velocity_variance_px2);
  read(core, "process_noise_px2", &p->process_noise_px2);
  read(core, "confidence_a", &p->confidence_a);
  read(core, "confidence_b", &p->confidence_b);
  read(core, "confidence_c", &p->confidence_c);
  read(core, "pnp_min_confidence", &p->pnp_min_confidence);
  read(core, "output_min_mean_confidence", &p->output_min_mean_confidence);
  read(core, "output_min_score", &p->output_min_score);
  read(core, "confidence_w_score", &p->confidence.score);
  read(core, "confidence_w_shape", &p->confidence.shape);
  read(core, "confidence_w_fit", &p->confidence.fit);
  read(core, "confidence_w_hits", &p->confidence.hits);
  read(core, "confidence_bias", &p->confidence.bias);
  // Any of them set: the user's values, not the model description's.
  for (const char* name : {"confidence_w_score", "confidence_w_shape", "confidence_w_fit", "confidence_w_hits",
                           "confidence_bias"})
    if (core.hasParam(name)) p->from_model.confidence = false;
  if (core.hasParam("relabel_quarter_turn")) p->from_model.relabel_quarter_turn = false;
  if (core.hasParam("half_turn_track_after")) p->from_model.half_turn_track_after = false;
  if (core.hasParam("process_noise_px2")) p->from_model.process_noise = false;
  if (core.hasParam("confidence_a") || core.hasParam("confidence_b")) p->from_model.confidence_ab = false;
  if (core.hasParam("pnp_min_confidence")) p->from_model.pnp_min_confidence = false;
  if (core.hasParam("output_min_mean_confidence")) p->from_model.output_min_mean_confidence = false;
  if (core.hasParam("output_min_score")) p->from_model.output_min_score = false;
  read(core, "pnp_min_corners", &p->pnp_min_corners);
  read(core, "pnp_epnp_below", &p->pnp_epnp_below);
  read(core, "pnp_retry_rms_px", &p->pnp_retry_rms_px);
  read(core, "pnp_refine_dimensions", &p->pnp_refine_dimensions);
  read(core, "prior_min_score", &p->prior_min_score);
  read(core, "prior_min_overlap", &p->prior_min_overlap);
  read(core, "prior_at_filtered_corners", &p->prior_at_filtered_corners);
  read(core, "prior_every_n_frames", &p->prior_every_n_frames);
  read(core, "prior_corner_peak_scale", &p->prior_corner_peak_scale);
  if (core.hasParam("prior_corner_peak_scale")) p->from_model.prior_corner_peak_scale = false;
}

bool fail(std::string* error, const std::string& message) {
  if (error) *error = message;
  return false;
}

}  // namespace

bool loadNodeParams(const ros::NodeHandle& pnh, NodeParams* p, std::string* error) {
  read(pnh, "image_transport", &p->image_transport);
  read(pnh, "input_is_rectified", &p->input_is_rectified);
  read(pnh, "queue_size", &p->queue_size);
  read(pnh, "publish_tf", &p->publish_tf);
  read(pnh, "tf_prefix", &p->tf_prefix);
  read(pnh, "output_frame", &p->output_frame);
  read(pnh, "tf_timeout", &p->tf_timeout_s);
  read(pnh, "support_frame", &p->support_frame);
  read(pnh, "support_offset_m", &p->support_offset_m);
  read(pnh, "support_min_angle_deg", &p->support_min_angle_deg);
  read(pnh, "marker_lifetime", &p->marker_lifetime_s);
  read(pnh, "reset_on_time_jump", &p->reset_on_time_jump);
  read(pnh, "use_prior_heatmaps", &p->pipeline.use_prior_heatmaps);
  read(pnh, "sparse_heads", &p->pipeline.sparse_heads);
  // YAML 1.1 reads a bare off / on as a boolean: accept it (on = average).
  std::string flip_test = flipTestName(p->pipeline.flip_test);
  bool flip_test_bool = false;
  if (pnh.getParam("flip_test", flip_test_bool)) flip_test = flip_test_bool ? "average" : "off";
  else read(pnh, "flip_test", &flip_test);
  if (!parseFlipTest(flip_test, &p->pipeline.flip_test))
    return fail(error, "flip_test must be off, average or alternate, not '" + flip_test + "'");
  readCoreParams(ros::NodeHandle(pnh, "core"), &p->pipeline.core);

  // The category section: its values override the global ones above.
  read(pnh, "category", &p->category);
  const std::string section = "categories/" + p->category;
  if (pnh.hasParam("categories") && !pnh.hasParam(section)) {
    XmlRpc::XmlRpcValue all;
    std::ostringstream known;
    if (pnh.getParam("categories", all) && all.getType() == XmlRpc::XmlRpcValue::TypeStruct)
      for (auto it = all.begin(); it != all.end(); ++it) known << " " << it->first;
    return fail(error, "category '" + p->category + "' has no section ~" + section + " (known:" + known.str() + ")");
  }
  const ros::NodeHandle cat(pnh, section);
  read(cat, "model", &p->pipeline.model_path);
  read(cat, "model_description", &p->pipeline.description_path);
  read(cat, "object_height_m", &p->object_height_m);
  read(cat, "class_name", &p->class_name);
  readCoreParams(cat, &p->pipeline.core);  // per-category thresholds

  // Launch-file overrides.
  std::string model, description;
  const bool model_override = pnh.getParam("model", model) && !model.empty();
  const bool description_override = pnh.getParam("model_description", description) && !description.empty();
  if (model_override) p->pipeline.model_path = model;
  // Another model without its own description: the one beside it (below).
  if (description_override) p->pipeline.description_path = description;
  else if (model_override) p->pipeline.description_path.clear();
  if (p->class_name.empty()) p->class_name = p->category;

  if (p->pipeline.model_path.empty())
    return fail(error, "no model: set ~" + section + "/model (or ~model) to an ONNX file");
  if (p->pipeline.description_path.empty()) {
    // Default: the description beside the model, <model without .onnx>.yaml.
    std::string base = p->pipeline.model_path;
    const size_t dot = base.rfind(".onnx");
    if (dot != std::string::npos) base = base.substr(0, dot);
    p->pipeline.description_path = base + ".yaml";
  }
  if (!(p->object_height_m >= 0.0)) return fail(error, "object_height_m must be >= 0 (0 = up to scale)");
  if (p->queue_size < 1) return fail(error, "queue_size must be >= 1 (1: only the newest frame waits)");
  if (!(p->tf_timeout_s >= 0.0)) return fail(error, "tf_timeout must be >= 0 s");
  if (!std::isfinite(p->support_offset_m)) return fail(error, "support_offset_m must be finite (metres)");
  if (!(p->support_min_angle_deg >= 0.0 && p->support_min_angle_deg < 90.0))
    return fail(error, "support_min_angle_deg must be in [0, 90) deg");
  if (!(p->marker_lifetime_s >= 0.0)) return fail(error, "marker_lifetime must be >= 0 s");
  if (const char* core_error = coreParamsError(p->pipeline.core)) return fail(error, core_error);
  return true;
}

}  // namespace centerpose_track
