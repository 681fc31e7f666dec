// Every threshold and constant of the tracking core in one struct, with the
// defaults of SPEC sections 2, 4 and 5. The nodelet and the tools fill it from
// their configuration; nothing in the core hard-codes these numbers.
//
// One pixel unit (SPEC 4.7): every pixel constant here is in NETWORK-INPUT
// pixels ([input px]), the pixels of the letterboxed image the network sees, so
// that a scene gives the same tracks whatever the camera's resolution. The
// tracker converts them once per image size (inImagePx) to the image pixels its
// corners live in. Head-map constants are in head cells (4 input px); the rest
// are fractions or counts. The defaults were tuned on 320 x 240 frames into a
// 256 px input (0.8 input px per image px), and are those image-px values x 0.8.
#pragma once

#include <cmath>

namespace centerpose_track {

enum class AssociationMethod { kGreedy = 0, kHungarian = 1 };

// logit(confidence) = score x logit(detection score) + shape x log(shape std / value)
//   + fit x log(PnP RMS error / 2D box diagonal) + hits x log(matched frames) + bias.
// hits < 0: the dimension filter's std shrinks with every fused view as if the
// views' errors were independent, and the term takes back part of that.
// {1, 0, 0, 0, 0}: the detection score alone.
struct ConfidenceWeights {
  double score = 0.553;
  double shape = -2.602;
  double fit = -1.155;
  double hits = -1.029;
  double bias = -7.602;
};

struct CoreParams {
  // --- Decoder (SPEC 2) ---
  int max_detections = 100;          // K: centre peaks kept after NMS
  double vis_thresh = 0.3;           // keep detections with score above this
  double hm_hp_thresh = 0.1;         // heatmap corner valid above this score
  int hm_hp_window = 11;             // window side [cells] for heatmap-corner moments
  double hm_corner_max_dist = 0.5;   // [x max(w, h) of the 2D box]: heatmap corner near displacement corner
  double box_nms_iou = 0.5;          // soft-NMS IoU scale on 2D boxes [IoU]
  double soft_nms_sigma = 0.5;       // Gaussian soft-NMS
  // Std (cells) given to displacement corners of models without an uncertainty
  // head ("CenterPose w/ filtering": the heatmap std stands in for it).
  double default_disp_sigma_cells = 1.0;  // [cells]
  double default_scale_sigma = 0.1;  // relative dims std without an uncertainty head

  // --- Tracker (SPEC 4) ---
  AssociationMethod association = AssociationMethod::kGreedy;
  // Paper Table I ablations: "w/o filtering" turns both off (the network's
  // fused corners and dimensions are used directly, tracks still associate).
  bool use_kalman_filter = true;
  bool use_dimension_filter = true;
  // A matched detection closer to its track after a half turn about up (front
  // and back confused) is relabelled before the update (not in the paper).
  bool relabel_half_turn = true;
  // Likewise a quarter turn (its x and z dimensions swapped): the labels of a
  // network trained on canonical ones turn so as the camera goes round the box.
  // Off for annotated labels, where only noise triggers it (0.008 AP@0.5 lost on
  // the 48 held-out renders); a canonical model turns it on (paramsForModel).
  bool relabel_quarter_turn = false;
  // ... unless that many matched detections in a row needed it: then the track
  // was the one born with front and back swapped, and the track is turned
  // instead (its corner filter, corners and pose). 0: never.
  int half_turn_track_after = 3;
  double new_thresh = 0.3;           // births above this score
  int max_age = 5;                   // frames a track may coast unmatched
  int confirm_hits = 2;              // hits before a tentative track is confirmed
  // R_velocity [input px^2]: SPEC's 20 image px^2, tuned at 0.8 input px per image px.
  double velocity_variance_px2 = 12.8;
  // Q diagonal (position and velocity). SPEC 4.5 starts from Q = I and says tune
  // it: on held-out rendered hand-held sequences with the simulated network,
  // 1.0 / 0.1 / 0.05 / 0.01 image px^2 at 320 x 240 gave 2D error 0.0047 /
  // 0.0044 / 0.0046 / 0.0064 and consistency 0.78 / 0.83 / 0.84 / 0.87: 0.05
  // balances smoothing and lag. [input px^2]: 0.05 x 0.8^2. A model description
  // may carry its own (models/README.md, "Tracker constants": the shipped
  // network's carries 0.32, which follows its corners on fast camera motions).
  double process_noise_px2 = 0.032;
  // Corner confidence k = max(1 - c^((a - sigma)/(a - b)), 0) (SPEC 4.7), sigma
  // the filter's corner std. a, b [input px]: SPEC's 9 and 3 image px x 0.8.
  // A model description may carry its own pair (a network's corner stds).
  double confidence_a = 7.2;
  double confidence_b = 2.4;
  double confidence_c = 0.15;        // [0..1]
  // The next two may come from the model description too: a network whose
  // corner stds are honest but larger keeps a new track out for more frames.
  double pnp_min_confidence = 0.15;  // corners with k below are left out of PnP [k]
  double output_min_mean_confidence = 0.25;  // tracks output only above this mean k
  // ... or, up to its confirming frame or while out the frame before, while
  // matched to a detection scoring at least this, its mean corner std within
  // 2 x confidence_a (Tracker::refresh)
  // [score, 0..1; above 1: never].
  double output_min_score = 1.01;
  // Track::confidence (boxConfidence; not in the paper): how likely the box is
  // right, from what the tracker knows of it, since a high score alone does not
  // make a good 3D box. Fitted by scripts/fit_confidence.py on the 48 tuning
  // scenes (seeds 800000-800047; shipped model, flip_test alternate): AP@0.5
  // there 0.7135 (score x exp(-shape std)) -> 0.7299; on the 48 held-out scenes
  // 0.6976 -> 0.7224 (models/box_synthetic.md).
  ConfidenceWeights confidence;
  // Which of the above a model description may set (paramsForModel): true
  // until the user sets them (node parameter present, or a command-line flag).
  struct FromModel {
    bool confidence = true;             // its confidence_weights, fitted for that network
    bool relabel_quarter_turn = true;   // on for canonical corner labels
    bool half_turn_track_after = true;  // 0 for canonical corner labels
    // Tracker constants the description tuned for its network (they depend on
    // how good and how calibrated its corners and tracking offsets are).
    bool process_noise = true;
    bool confidence_ab = true;  // confidence_a and confidence_b together
    bool pnp_min_confidence = true;
    bool output_min_mean_confidence = true;
    bool output_min_score = true;
    bool prior_corner_peak_scale = true;
  } from_model;

  // --- PnP (SPEC 3) ---
  int pnp_min_corners = 4;
  int pnp_epnp_below = 6;            // EPnP start with fewer corners than this
  // A PnP result with an RMS reprojection error above max(this, 3 x the corners'
  // RMS std) is retried from other starts [input px]: 2 image px x 0.8.
  double pnp_retry_rms_px = 1.6;
  // Width and depth estimated with the pose from the corners, the network's or
  // the filter's dimensions as the prior (CuboidPnP::refineDimensions).
  // Off: with the simulated network (3 px corners, 25 % dimension noise) it
  // lifts AP@0.5 from 0.02 to 0.31 frame by frame and 0.71 to 0.82 tracked, but
  // the shipped model's corners are not cuboid-shaped enough (its IoU drops).
  bool pnp_refine_dimensions = false;

  // --- Prior renderer (SPEC 5) ---
  double prior_min_score = 0.1;      // tracks drawn at or above this score
  double prior_min_overlap = 0.7;    // CornerNet radius overlap
  // Corner blobs at the Kalman-filtered corners, not at the corners reprojected
  // from the pose (SPEC 5). The reprojection carries the filtered dimensions
  // into the next frame's input: once they drift, the network follows its own
  // wrong cuboid (a feedback loop). Tuning scenes, box_movenet_dr7, full AP@0.5:
  // 640 x 480 blur + noise (48 scenes) 0.688 -> 0.702, 1280 x 720 (16) 0.686 ->
  // 0.698, 640 x 480 (16) 0.675 -> 0.673, 320 x 240 (48) 0.645 -> 0.645.
  bool prior_at_filtered_corners = true;
  // Corner blob peak = this x the corner's confidence k (1: SPEC 5). The
  // network takes a corner prior that looks right, right or wrong; a weaker
  // blob lets its own reading of the image weigh more. Tuned per network, so
  // the model description may set it. box_movenet_op2, tuning scenes, full
  // AP@0.5 at 1 / 0.75 / 0.5 / 0.25: 640 x 480 0.716 / 0.723 / 0.736 / 0.742;
  // 0.5 at 1280 x 720 0.681 -> 0.703, 320 x 240 0.710 -> 0.718
  // (models/README.md, "The corner blobs' peak as a tracker constant").
  double prior_corner_peak_scale = 1.0;
  // The prior heatmaps fed on one frame in n, zeros on the others (1: every
  // frame, the paper; not in it otherwise). The network follows its own prior
  // in part, so a track's corner error can grow from frame to frame; a frame
  // without it reads the corners from the image alone and breaks that loop.
  // Tuning scenes, box_movenet_ft1, full AP@0.5, n = 1 -> 2 (paired 95 % over
  // resampled scenes): 640 x 480 0.673 -> 0.706 (+0.013..+0.053), 1280 x 720
  // 0.660 -> 0.691 (+0.006..+0.058), 320 x 240 0.691 -> 0.701 (+0.001..+0.019);
  // held out, renders +0.007 to +0.025, but on the real cube the same AP with
  // a mean IoU of 0.687 against 0.717, so 1 stays the default (models/README.md).
  int prior_every_n_frames = 1;
  // Whether the prior goes into the network on the k-th frame since the tracker's reset (k from 0).
  bool priorOnFrame(int k) const { return k % prior_every_n_frames == prior_every_n_frames - 1; }
};

// The same parameters with their pixel constants in image pixels, for a frame
// that the letterbox maps at image_px_per_input_px (Letterbox::inputPerImagePx
// inverted). Every other field is copied as it is.
inline CoreParams inImagePx(const CoreParams& input_px_params, double image_px_per_input_px) {
  CoreParams p = input_px_params;
  const double s = image_px_per_input_px;
  p.velocity_variance_px2 *= s * s;
  p.process_noise_px2 *= s * s;
  p.confidence_a *= s;
  p.confidence_b *= s;
  p.pnp_retry_rms_px *= s;
  return p;
}

// What every front end (the node, the tools) checks before running: nullptr
// when the values can run, else the one message to show (named as the node's
// core/ parameters). NaN fails every range. Sentinels documented above stay
// allowed: hm_hp_thresh above 1, box_nms_iou above 1, output_min_score above
// 1, output_min_mean_confidence below 0 (no gate).
inline const char* coreParamsError(const CoreParams& c) {
  const auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  const auto unit = [](double v) { return v >= 0.0 && v <= 1.0; };
  // Decoder.
  if (c.max_detections < 1 || c.max_age < 0 || c.pnp_min_corners < 4 || c.hm_hp_window < 1)
    return "core: max_detections >= 1, max_age >= 0, pnp_min_corners >= 4, hm_hp_window >= 1 required";
  if (!unit(c.vis_thresh) || !unit(c.new_thresh)) return "core: vis_thresh and new_thresh must lie in [0, 1]";
  if (!(c.hm_hp_thresh >= 0.0 && std::isfinite(c.hm_hp_thresh)))
    return "core: hm_hp_thresh must be finite and >= 0 (above 1: displacement corners only)";
  if (!positive(c.hm_corner_max_dist)) return "core: hm_corner_max_dist must be finite and > 0 (x the 2D box side)";
  if (!(c.box_nms_iou >= 0.0 && std::isfinite(c.box_nms_iou)) || !positive(c.soft_nms_sigma))
    return "core: box_nms_iou must be finite and >= 0, soft_nms_sigma finite and > 0";
  if (!positive(c.default_disp_sigma_cells) || !positive(c.default_scale_sigma))
    return "core: default_disp_sigma_cells and default_scale_sigma must be finite and > 0";
  // Tracker and Kalman filter.
  if (c.confirm_hits < 1) return "core: confirm_hits must be >= 1";
  if (c.half_turn_track_after < 0) return "core: half_turn_track_after must be >= 0 (0: never)";
  if (!positive(c.process_noise_px2) || !positive(c.velocity_variance_px2))
    return "core: process_noise_px2 and velocity_variance_px2 must be finite and > 0 [input px^2]";
  if (!(c.confidence_b > 0.0 && c.confidence_a > c.confidence_b && std::isfinite(c.confidence_a)))
    return "core: confidence_a > confidence_b > 0 required (the corner std at k = 0 and at k = 1 - c)";
  if (!(c.confidence_c > 0.0 && c.confidence_c < 1.0)) return "core: confidence_c must lie in (0, 1)";
  if (!unit(c.pnp_min_confidence)) return "core: pnp_min_confidence must lie in [0, 1]";
  if (!(c.output_min_mean_confidence <= 1.0 && std::isfinite(c.output_min_mean_confidence)))
    return "core: output_min_mean_confidence must be finite and <= 1 (below 0: no gate)";
  if (!(c.output_min_score >= 0.0 && std::isfinite(c.output_min_score)))
    return "core: output_min_score must be finite and >= 0 (above 1: never)";
  const ConfidenceWeights& w = c.confidence;
  if (!(std::isfinite(w.score) && std::isfinite(w.shape) && std::isfinite(w.fit) && std::isfinite(w.hits) &&
        std::isfinite(w.bias)))
    return "core: confidence_w_score, _shape, _fit, _hits and confidence_bias must be finite";
  // PnP and prior renderer.
  if (c.pnp_epnp_below < 0 || !(c.pnp_retry_rms_px >= 0.0 && std::isfinite(c.pnp_retry_rms_px)))
    return "core: pnp_epnp_below >= 0 and a finite pnp_retry_rms_px >= 0 required";
  if (!unit(c.prior_min_score) || !(c.prior_min_overlap > 0.0 && c.prior_min_overlap < 1.0))
    return "core: prior_min_score must lie in [0, 1] and prior_min_overlap in (0, 1)";
  if (c.prior_every_n_frames < 1) return "core: prior_every_n_frames must be >= 1";
  if (!(c.prior_corner_peak_scale > 0.0 && c.prior_corner_peak_scale <= 1.0))
    return "core: prior_corner_peak_scale must lie in (0, 1]";
  return nullptr;
}

}  // namespace centerpose_track
