%YAML:1.0
---
# Test fixture written by test/data/make_test_models.py (random weights).
name: tiny_cp
category: box
architecture: centerpose
input_size: 64
output_stride: 4
mean: [0.408, 0.447, 0.47]
std: [0.289, 0.274, 0.278]
channel_order: bgr
heatmaps_activated: 0
uncertainty_lambda: 0.25
inputs: [image]
outputs: {hm: 1, wh: 2, hps: 16, reg: 2, hm_hp: 8, hp_offset: 2, scale: 3}
