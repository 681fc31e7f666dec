%YAML:1.0
---
# Written by centerpose_track_training.export (backbone movenet): run box_movenet_op5, step 80000 (weights: moving average, decay 0.999 per step).
name: box
category: box
architecture: centerpose_track
input_width: 256
input_height: 192
output_stride: 4
mean: [0.408, 0.447, 0.47]
std: [0.289, 0.274, 0.278]
channel_order: bgr
heatmaps_activated: 1
uncertainty_lambda: 0.25
inputs: [image, pre_img, pre_hm, pre_hm_hp]
outputs: {hm: 1, wh: 2, hps: 16, reg: 2, hm_hp: 8, hp_offset: 2, scale: 3, tracking: 2, tracking_hp: 16, hps_uncertainty: 16, scale_uncertainty: 3}
front_model: box_front.onnx
sparse_heads: [wh, hps, reg, hp_offset, scale, tracking, tracking_hp, hps_uncertainty, scale_uncertainty]
corner_labels: canonical
# Tracker constants tuned for this network on tuning scenes only (models/README.md, "Tracker constants").
process_noise_px2: 0.32
output_min_score: 0.6
prior_corner_peak_scale: 0.5
