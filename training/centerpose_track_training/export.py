"""ONNX export of the CenterPoseTrack network for OpenCV DNN 4.6 (SPEC section 1)
plus the model description file (models/<name>.yaml, read by cv::FileStorage)
and a torch vs cv2.dnn parity check on one random input."""
import argparse
import os

import numpy as np
import torch

from . import model as M
from .data import MEAN_BGR, STD_BGR
from .targets import input_width_height

DEFAULT_OPSET = 11  # no Clip / TopK in the graph, so 11 is safe for OpenCV DNN 4.6
UNCERTAINTY_LAMBDA = 0.25


def strip_identity(onnx_path):
    """Removes Identity nodes (torch 1.13 emits them for shared constants and
    OpenCV DNN 4.6 rejects some of them) by rewiring their consumers."""
    import onnx
    graph_model = onnx.load(onnx_path)
    graph = graph_model.graph
    outputs = {o.name for o in graph.output}
    rename = {}
    keep = []
    for node in graph.node:
        if node.op_type == "Identity" and node.output[0] not in outputs:
            rename[node.output[0]] = node.input[0]
        else:
            keep.append(node)
    removed = len(graph.node) - len(keep)

    def resolve(name):
        while name in rename:
            name = rename[name]
        return name

    for node in keep:
        for i, name in enumerate(node.input):
            node.input[i] = resolve(name)
    # An Identity that feeds a graph output: replace the output's producer name.
    for node in keep:
        if node.op_type == "Identity":
            node.input[0] = resolve(node.input[0])
    del graph.node[:]
    graph.node.extend(keep)
    onnx.checker.check_model(graph_model)
    onnx.save(graph_model, onnx_path)
    return removed


def export_onnx(net, onnx_path, input_size, opset=DEFAULT_OPSET):
    """Writes the graph with inputs model.INPUT_NAMES and outputs named after the heads."""
    wrapper = M.ExportWrapper(net, fuse_heads=True).eval()
    inputs = M.example_inputs(input_size)
    os.makedirs(os.path.dirname(os.path.abspath(onnx_path)), exist_ok=True)
    with torch.no_grad():
        torch.onnx.export(wrapper, inputs, onnx_path, input_names=list(M.INPUT_NAMES),
                          output_names=wrapper.names, opset_version=opset, do_constant_folding=True)
    strip_identity(onnx_path)
    return onnx_path


def cv2_forward(onnx_path, inputs, output_names, threads=2):
    """Runs the ONNX file in cv2.dnn; inputs: dict name -> NCHW float32 array."""
    import cv2
    cv2.setNumThreads(threads)
    net = cv2.dnn.readNetFromONNX(onnx_path)
    net.setPreferableBackend(cv2.dnn.DNN_BACKEND_OPENCV)
    net.setPreferableTarget(cv2.dnn.DNN_TARGET_CPU)
    for name, value in inputs.items():
        net.setInput(value, name)
    outs = net.forward(list(output_names))  # by name: the unconnected list is sorted
    return dict(zip(output_names, outs)), net


def parity_check(net, onnx_path, input_size, seed=0, threads=2):
    """Max abs difference of every head between torch (the unfused heads, as
    trained) and cv2.dnn on one random input."""
    wrapper = M.ExportWrapper(net).eval()
    g = torch.Generator().manual_seed(seed)
    inputs = M.example_inputs(input_size, generator=g)
    with torch.no_grad():
        ref = dict(zip(wrapper.names, wrapper(*inputs)))
    feeds = {n: t.numpy().astype(np.float32) for n, t in zip(M.INPUT_NAMES, inputs)}
    got, _ = cv2_forward(onnx_path, feeds, wrapper.names, threads)
    return {n: float(np.abs(got[n] - ref[n].numpy()).max()) for n in wrapper.names}


def description_yaml(name, category, input_size, head_channels, preset=""):
    """The model description read by the C++ loadModelDescription (model_description.h;
    format in docs/model_description.md). The ONNX file is <stem>.onnx beside <stem>.yaml.
    input_size: a square side (written as input_size) or (width, height)."""
    width, height = input_width_height(input_size)
    size_lines = ([f"input_size: {width}"] if width == height
                  else [f"input_width: {width}", f"input_height: {height}"])
    def seq(values):
        # 6 digits: the float32 constants print as written (0.408, not 0.40799999).
        return "[" + ", ".join(f"{float(v):.6g}" for v in values) + "]"
    lines = [
        "%YAML:1.0", "---",
        "# Written by centerpose_track_training.export" + (f" (backbone {preset})" if preset else "") + ".",
        f"name: {name}",
        f"category: {category}",
        "architecture: centerpose_track",
        *size_lines,
        f"output_stride: {M.OUTPUT_STRIDE}",
        f"mean: {seq(MEAN_BGR)}",
        f"std: {seq(STD_BGR)}",
        "channel_order: bgr",
        "heatmaps_activated: 1",
        f"uncertainty_lambda: {UNCERTAINTY_LAMBDA}",
        "inputs: [" + ", ".join(M.INPUT_NAMES) + "]",
        "outputs: {" + ", ".join(f"{n}: {int(c)}" for n, c in head_channels.items()) + "}",
        "",
    ]
    return "\n".join(lines)


def export_model(net, out_dir, name, category, input_size, opset=DEFAULT_OPSET, check=True, threads=2):
    """Writes <out_dir>/<name>.onnx and <out_dir>/<name>.yaml; returns the parity dict (or None)."""
    net = net.eval()
    onnx_path = os.path.join(out_dir, name + ".onnx")
    export_onnx(net, onnx_path, input_size, opset)
    with open(os.path.join(out_dir, name + ".yaml"), "w") as f:
        f.write(description_yaml(name, category, input_size, net.head_channels,
                                 net.preset if isinstance(net.preset, str) else "custom"))
    if not check:
        return None
    diffs = parity_check(net, onnx_path, input_size, threads=threads)
    worst = max(diffs.values())
    print(f"parity torch vs cv2.dnn: max abs diff {worst:.3g} "
          + " ".join(f"{k}={v:.2g}" for k, v in diffs.items()))
    return diffs


def load_checkpoint_net(path):
    ckpt = torch.load(path, map_location="cpu")
    args = ckpt["args"]
    net = M.CenterPoseTrackNet(args["backbone"])
    net.load_state_dict(ckpt["model"])
    return net.eval(), args


def main(argv=None):
    p = argparse.ArgumentParser(description="Export a CenterPoseTrack checkpoint to ONNX + description YAML.")
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--out-dir", default="models")
    p.add_argument("--name", default=None, help="file stem (default: from the checkpoint)")
    p.add_argument("--opset", type=int, default=DEFAULT_OPSET)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--input-width", type=int, default=None,
                   help="graph input width, px (default: the training input width)")
    p.add_argument("--input-height", type=int, default=None,
                   help="graph input height, px (default: the training input height); another shape than "
                        "the trained one runs, but costs a square-trained network accuracy (training/README.md)")
    a = p.parse_args(argv)
    net, args = load_checkpoint_net(a.checkpoint)
    name = a.name or args.get("name", "centerpose_track")
    trained_height = args.get("input_height") or args["input_size"]
    input_size = (a.input_width or args["input_size"], a.input_height or trained_height)
    if input_size[0] % M.DEEPEST_STRIDE or input_size[1] % M.DEEPEST_STRIDE:
        raise SystemExit(f"input width and height must be multiples of {M.DEEPEST_STRIDE}, got {input_size}")
    diffs = export_model(net, a.out_dir, name, args.get("category", "box"), input_size, a.opset,
                         threads=a.threads)
    if max(diffs.values()) > 1e-4:
        raise SystemExit("parity check failed (> 1e-4)")


if __name__ == "__main__":
    main()
