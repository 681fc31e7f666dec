#!/usr/bin/python3
"""Builds the tiny random-weight ONNX fixtures of test_onnx_network (SPEC section 1).

Two models at input 64 x 64 (heads 16 x 16): `tiny_cpt` (CenterPoseTrack: inputs
image, pre_img, pre_hm, pre_hm_hp; all 11 heads; sigmoid inside the graph) and
`tiny_cp` (plain CenterPose: image only; 7 heads; heatmap logits, sigmoid left to
C++); and `tiny_cpt_wide`, the tracking model at a non-square input 64 wide x 48
high (heads 16 x 12), written with input_width / input_height.
For each it writes <name>.onnx, <name>.yaml (docs/model_description.md) and a
torch reference: <name>_reference.yml (the input recipe and output list) plus
<name>_reference.bin (float32 little-endian, the expected Heads content, heads in
the description's order, each C x H x W). Run from anywhere:
    /usr/bin/python3 test/data/make_test_models.py [--out DIR]
"""
import argparse
import os

import numpy as np
import onnx
import torch
import torch.nn as nn

STRIDE = 4
MEAN = [0.408, 0.447, 0.470]
STD = [0.289, 0.274, 0.278]
OPSET = 11  # OpenCV DNN 4.6 reads it; the models contain no Clip / TopK.

BASE_HEADS = [("hm", 1), ("wh", 2), ("hps", 16), ("reg", 2), ("hm_hp", 8), ("hp_offset", 2), ("scale", 3)]
TRACK_HEADS = [("tracking", 2), ("tracking_hp", 16), ("hps_uncertainty", 16), ("scale_uncertainty", 3)]
HEATMAP_HEADS = {"hm", "hm_hp"}

# Input recipe shared with the C++ test: value(c, y, x) = a + b * sin(fx (x+1) + fy (y+1) + fc (c+1) + phase),
# computed in double and rounded to float32. pre_* inputs stay in 0..1 as the renderer's would.
RECIPES = {
    "image": dict(channels=3, a=0.0, b=1.5, fx=0.11, fy=0.07, fc=0.9, phase=0.3),
    "pre_img": dict(channels=3, a=0.1, b=1.4, fx=0.05, fy=0.13, fc=1.7, phase=-0.4),
    "pre_hm": dict(channels=1, a=0.5, b=0.5, fx=0.21, fy=0.17, fc=0.0, phase=1.1),
    "pre_hm_hp": dict(channels=8, a=0.5, b=0.5, fx=0.09, fy=0.23, fc=0.61, phase=0.2),
}


def recipe_tensor(r, width, height):
    c, y, x = np.meshgrid(np.arange(r["channels"]), np.arange(height), np.arange(width), indexing="ij")
    v = r["a"] + r["b"] * np.sin(r["fx"] * (x + 1) + r["fy"] * (y + 1) + r["fc"] * (c + 1) + r["phase"])
    return v.astype(np.float32)[None]


def conv_bn(cin, cout, stride):
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, 1, bias=False), nn.BatchNorm2d(cout))


class TinyCenterPose(nn.Module):
    """Stride-4 encoder-decoder: 64 -> 32 -> 16 -> 8, nearest upsample back to 16 + skip
    (rows 48 -> 24 -> 12 -> 6 -> 12 for the wide fixture)."""

    def __init__(self, heads, tracking, sigmoid_in_graph):
        super().__init__()
        self.tracking = tracking
        self.sigmoid_in_graph = sigmoid_in_graph
        self.stem = conv_bn(3, 8, 2)
        if tracking:  # CenterTrack-style: the prior inputs join at the stem.
            self.pre_img = conv_bn(3, 8, 2)
            self.pre_hm = conv_bn(1, 8, 2)
            self.pre_hm_hp = conv_bn(8, 8, 2)
        self.down1 = conv_bn(8, 16, 2)
        self.down2 = conv_bn(16, 16, 2)
        self.up = nn.Upsample(scale_factor=2, mode="nearest")
        self.head_names = [h for h, _ in heads]
        self.heads = nn.ModuleList()
        for name, channels in heads:
            last = nn.Conv2d(8, channels, 1)
            if name in HEATMAP_HEADS:
                nn.init.constant_(last.bias, -2.19)
            self.heads.append(nn.Sequential(nn.Conv2d(16, 8, 3, 1, 1), nn.ReLU(), last))

    def forward(self, image, pre_img=None, pre_hm=None, pre_hm_hp=None):
        x = self.stem(image)
        if self.tracking:
            x = x + self.pre_img(pre_img) + self.pre_hm(pre_hm) + self.pre_hm_hp(pre_hm_hp)
        x = torch.relu(x)
        f16 = torch.relu(self.down1(x))
        f8 = torch.relu(self.down2(f16))
        f = f16 + self.up(f8)
        outs = []
        for name, head in zip(self.head_names, self.heads):
            y = head(f)
            if self.sigmoid_in_graph and name in HEATMAP_HEADS:
                y = torch.sigmoid(y)
            outs.append(y)
        return tuple(outs)


def randomise_batchnorm(model, gen):
    for m in model.modules():
        if isinstance(m, nn.BatchNorm2d):
            n = m.num_features
            m.running_mean.copy_(0.2 * torch.randn(n, generator=gen))
            m.running_var.copy_(0.5 + torch.rand(n, generator=gen))
            m.weight.data.copy_(0.5 + torch.rand(n, generator=gen))
            m.bias.data.copy_(0.1 * torch.randn(n, generator=gen))


def strip_identity(path):
    """Removes Identity nodes (torch 1.13 emits them for shared constants; OpenCV 4.6 rejects them)."""
    model = onnx.load(path)
    graph = model.graph
    graph_outputs = {o.name for o in graph.output}
    for node in [n for n in graph.node if n.op_type == "Identity"]:
        src, dst = node.input[0], node.output[0]
        if dst in graph_outputs:  # keep the output's name: rename the producer's output instead.
            for other in graph.node:
                other.output[:] = [dst if o == src else o for o in other.output]
                other.input[:] = [dst if i == src else i for i in other.input]
        else:
            for other in graph.node:
                other.input[:] = [src if i == dst else i for i in other.input]
        graph.node.remove(node)
    onnx.checker.check_model(model)
    onnx.save(model, path)
    return [n.op_type for n in graph.node]


def size_keys(width, height):
    if width == height:
        return f"input_size: {width}\n"
    return f"input_width: {width}\ninput_height: {height}\n"


def write_description(path, name, architecture, inputs, heads, heatmaps_activated, width, height):
    outputs = ", ".join(f"{h}: {c}" for h, c in heads)
    with open(path, "w") as f:
        f.write("%YAML:1.0\n---\n")
        f.write("# Test fixture written by test/data/make_test_models.py (random weights).\n")
        f.write(f"name: {name}\ncategory: box\narchitecture: {architecture}\n")
        f.write(size_keys(width, height) + f"output_stride: {STRIDE}\n")
        f.write(f"mean: [{', '.join(map(str, MEAN))}]\nstd: [{', '.join(map(str, STD))}]\n")
        f.write("channel_order: bgr\n")
        f.write(f"heatmaps_activated: {heatmaps_activated}\nuncertainty_lambda: 0.25\n")
        f.write(f"inputs: [{', '.join(inputs)}]\noutputs: {{{outputs}}}\n")


def write_reference(out_dir, name, inputs, heads, outputs, width, height):
    with open(os.path.join(out_dir, name + "_reference.yml"), "w") as f:
        f.write("%YAML:1.0\n---\n")
        f.write("# value(c, y, x) = a + b * sin(fx (x+1) + fy (y+1) + fc (c+1) + phase), float32\n")
        f.write(size_keys(width, height) + "inputs:\n")
        for inp in inputs:
            r = RECIPES[inp]
            f.write(f"  - {{ name: {inp}, channels: {r['channels']}, a: {r['a']}, b: {r['b']}, fx: {r['fx']}, "
                    f"fy: {r['fy']}, fc: {r['fc']}, phase: {r['phase']} }}\n")
        f.write("outputs:\n")
        for (h, c), _ in zip(heads, outputs):
            f.write(f"  - {{ name: {h}, channels: {c} }}\n")
    blob = np.concatenate([o[0].astype("<f4").ravel() for o in outputs])
    blob.tofile(os.path.join(out_dir, name + "_reference.bin"))


def build(out_dir, name, tracking, seed, width=64, height=64):
    gen = torch.Generator().manual_seed(seed)
    torch.manual_seed(seed)
    heads = BASE_HEADS + (TRACK_HEADS if tracking else [])
    inputs = ["image", "pre_img", "pre_hm", "pre_hm_hp"] if tracking else ["image"]
    sigmoid_in_graph = tracking  # one fixture per heatmaps_activated value
    model = TinyCenterPose(heads, tracking, sigmoid_in_graph)
    randomise_batchnorm(model, gen)
    model.eval()
    example = tuple(torch.from_numpy(recipe_tensor(RECIPES[i], width, height)) for i in inputs)
    onnx_path = os.path.join(out_dir, name + ".onnx")
    torch.onnx.export(model, example, onnx_path, input_names=inputs, output_names=[h for h, _ in heads],
                      opset_version=OPSET, do_constant_folding=True)
    ops = strip_identity(onnx_path)
    with torch.no_grad():
        outputs = [o.numpy() for o in model(*example)]
    if not sigmoid_in_graph:  # the reference is what Heads must hold: probabilities.
        outputs = [1.0 / (1.0 + np.exp(-o)) if h in HEATMAP_HEADS else o for (h, _), o in zip(heads, outputs)]
    write_description(os.path.join(out_dir, name + ".yaml"), name, "centerpose_track" if tracking else "centerpose",
                      inputs, heads, 1 if sigmoid_in_graph else 0, width, height)
    write_reference(out_dir, name, inputs, heads, outputs, width, height)
    print(f"{name}: ops {sorted(set(ops))}, {os.path.getsize(onnx_path)} bytes")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=os.path.dirname(os.path.abspath(__file__)))
    args = parser.parse_args()
    build(args.out, "tiny_cpt", tracking=True, seed=7)
    build(args.out, "tiny_cp", tracking=False, seed=11)
    build(args.out, "tiny_cpt_wide", tracking=True, seed=13, width=64, height=48)


if __name__ == "__main__":
    main()
