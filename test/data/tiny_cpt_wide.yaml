%YAML:1.0
---
# Test fixture written by test/data/make_test_models.py (random weights).
name: tiny_cpt_wide
category: box
architecture: centerpose_track
input_width: 64
input_height: 48
output_stride: 4
mean: [0.408, 0.447, 0.47]
std: [0.289, 0.274, 0.278]
channel_order: bgr
heatmaps_activated: 1
uncertainty_lambda: 0.25
inputs: [image, pre_img, pre_hm, pre_hm_hp]
outputs: {hm: 1, wh: 2, hps: 16, reg: 2, hm_hp: 8, hp_offset: 2, scale: 3, tracking: 2, tracking_hp: 16, hps_uncertainty: 16, scale_uncertainty: 3}
