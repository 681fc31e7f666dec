%YAML:1.0
---
# value(c, y, x) = a + b * sin(fx (x+1) + fy (y+1) + fc (c+1) + phase), float32
input_width: 64
input_height: 48
inputs:
  - { name: image, channels: 3, a: 0.0, b: 1.5, fx: 0.11, fy: 0.07, fc: 0.9, phase: 0.3 }
  - { name: pre_img, channels: 3, a: 0.1, b: 1.4, fx: 0.05, fy: 0.13, fc: 1.7, phase: -0.4 }
  - { name: pre_hm, channels: 1, a: 0.5, b: 0.5, fx: 0.21, fy: 0.17, fc: 0.0, phase: 1.1 }
  - { name: pre_hm_hp, channels: 8, a: 0.5, b: 0.5, fx: 0.09, fy: 0.23, fc: 0.61, phase: 0.2 }
outputs:
  - { name: hm, channels: 1 }
  - { name: wh, channels: 2 }
  - { name: hps, channels: 16 }
  - { name: reg, channels: 2 }
  - { name: hm_hp, channels: 8 }
  - { name: hp_offset, channels: 2 }
  - { name: scale, channels: 3 }
  - { name: tracking, channels: 2 }
  - { name: tracking_hp, channels: 16 }
  - { name: hps_uncertainty, channels: 16 }
  - { name: scale_uncertainty, channels: 3 }
