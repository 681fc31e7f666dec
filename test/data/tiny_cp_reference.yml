%YAML:1.0
---
# value(c, y, x) = a + b * sin(fx (x+1) + fy (y+1) + fc (c+1) + phase), float32
input_size: 64
inputs:
  - { name: image, channels: 3, a: 0.0, b: 1.5, fx: 0.11, fy: 0.07, fc: 0.9, phase: 0.3 }
outputs:
  - { name: hm, channels: 1 }
  - { name: wh, channels: 2 }
  - { name: hps, channels: 16 }
  - { name: reg, channels: 2 }
  - { name: hm_hp, channels: 8 }
  - { name: hp_offset, channels: 2 }
  - { name: scale, channels: 3 }
