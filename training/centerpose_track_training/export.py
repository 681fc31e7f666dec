"""ONNX export of the CenterPoseTrack network for OpenCV DNN 4.6 (SPEC section 1)
plus the model description file (models/<name>.yaml, read by cv::FileStorage)
and a torch vs cv2.dnn parity check on one random input.

Besides <name>.onnx (every head, dense) it writes <name>_front.onnx: the dense
heatmaps and the decoder features only, with the weights of the other
("sparse") heads as unused initializers, so that a caller can evaluate those
heads at the few cells the heatmaps select instead of at every cell."""
import argparse
import os

import numpy as np
import torch

from . import model as M
from .data import MEAN_BGR, STD_BGR
from .targets import input_width_height

# Tracker constants a description may carry for its network (CoreParams names;
# docs/model_description.md), tuned after training on tuning scenes only, so the
# export takes them as arguments (--tracker KEY=VALUE) rather than from the run.
TRACKER_CONSTANTS = ("process_noise_px2", "confidence_a", "confidence_b", "pnp_min_confidence",
                     "output_min_mean_confidence", "output_min_score", "prior_corner_peak_scale")
CONFIDENCE_WEIGHTS = "confidence_weights"  # five numbers: score, shape, fit, hits, bias


def parse_tracker_constants(items):
    """["process_noise_px2=0.32", "confidence_weights=0.5,-2,-1,-1,-7", ...] ->
    {key: float or [5 floats]} in the order given. Raises ValueError on an
    unknown key, a value that is not a number, a repeated key, or confidence_a
    without confidence_b (the C++ loader takes them as a pair). The ranges are
    checked where the description is read (model_description.cpp)."""
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep:
            raise ValueError(f"tracker constant '{item}': give KEY=VALUE")
        if key not in TRACKER_CONSTANTS and key != CONFIDENCE_WEIGHTS:
            raise ValueError(f"unknown tracker constant '{key}' (known: "
                             + ", ".join(TRACKER_CONSTANTS + (CONFIDENCE_WEIGHTS,)) + ")")
        if key in out:
            raise ValueError(f"tracker constant '{key}' given twice")
        try:
            numbers = [float(v) for v in value.split(",")]
        except ValueError:
            raise ValueError(f"tracker constant '{key}': '{value}' is not a number") from None
        if not all(np.isfinite(numbers)):
            raise ValueError(f"tracker constant '{key}': '{value}' is not finite")
        if key == CONFIDENCE_WEIGHTS:
            if len(numbers) != 5:
                raise ValueError(f"{CONFIDENCE_WEIGHTS}: five numbers (score, shape, fit, hits, bias)")
            out[key] = numbers
        else:
            if len(numbers) != 1:
                raise ValueError(f"tracker constant '{key}': one number")
            out[key] = numbers[0]
    if ("confidence_a" in out) != ("confidence_b" in out):
        raise ValueError("give confidence_a and confidence_b together")
    return out


DEFAULT_OPSET = 11  # no Clip / TopK in the graph, so 11 is safe for OpenCV DNN 4.6
# A network may name its own (net.onnx_opset): the pretrained `movenet` backbone
# exports at 10, where its ReLU6 imports into OpenCV DNN natively (movenet.py).


def opset_for(net, opset=None):
    """The opset to export net at: the one asked for, else the network's own, else DEFAULT_OPSET."""
    return opset or getattr(net, "onnx_opset", DEFAULT_OPSET)
UNCERTAINTY_LAMBDA = 0.25
FRONT_SUFFIX = "_front"
FRONT_FEATURES = "features"  # the front graph's last output: the map every head reads
SPARSE_HIDDEN_WEIGHT = "sparse_heads.hidden.weight"  # [K*M, C, 3, 3]
SPARSE_HIDDEN_BIAS = "sparse_heads.hidden.bias"  # [K*M]
SPARSE_OUT_WEIGHT = "sparse_heads.out.weight"  # [K*G, M], rows j >= c_k of head k zero
SPARSE_OUT_BIAS = "sparse_heads.out.bias"  # [K*G]
SPARSE_INITIALIZERS = (SPARSE_HIDDEN_WEIGHT, SPARSE_HIDDEN_BIAS, SPARSE_OUT_WEIGHT, SPARSE_OUT_BIAS)
SPARSE_PARITY_CELLS = 64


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


def _export_wrapper(wrapper, onnx_path, input_size, opset):
    """torch.onnx.export of a wrapper (inputs model.INPUT_NAMES, outputs wrapper.names), Identity stripped."""
    inputs = M.example_inputs(input_size)
    os.makedirs(os.path.dirname(os.path.abspath(onnx_path)), exist_ok=True)
    with torch.no_grad():
        torch.onnx.export(wrapper.eval(), inputs, onnx_path, input_names=list(M.INPUT_NAMES),
                          output_names=wrapper.names, opset_version=opset, do_constant_folding=True)
    strip_identity(onnx_path)
    return onnx_path


def export_onnx(net, onnx_path, input_size, opset=None):
    """Writes the graph with inputs model.INPUT_NAMES and outputs named after the heads."""
    return _export_wrapper(M.ExportWrapper(net, fuse_heads=True), onnx_path, input_size, opset_for(net, opset))


class FrontWrapper(torch.nn.Module):
    """The front graph: (hm, hm_hp) with the sigmoid, fused like ExportWrapper's
    heads, and the features they read, for the sparse heads evaluated elsewhere."""

    def __init__(self, net):
        super().__init__()
        self.net = net
        self.heatmaps = [n for n in net.head_channels if n in M.HEATMAP_HEADS]
        self.names = self.heatmaps + [FRONT_FEATURES]
        self.fused, self.group_width = M._fused_heads([net.heads[n] for n in self.heatmaps])

    def forward(self, image, pre_img, pre_hm, pre_hm_hp):
        features = self.net.features(image, pre_img, pre_hm, pre_hm_hp)
        groups = torch.split(self.fused(features), self.group_width, dim=1)
        maps = [torch.sigmoid(g[:, :self.net.head_channels[n]]) for n, g in zip(self.heatmaps, groups)]
        return (*maps, features)


def sparse_head_names(net):
    """Every head but the heatmaps, in HEADS order: the heads the front graph leaves out."""
    return [n for n in net.head_channels if n not in M.HEATMAP_HEADS]


def sparse_head_arrays(net):
    """The sparse heads' weights as the four float32 arrays of SPARSE_INITIALIZERS.
    _fused_heads already stacks the 3x3 filters and zero-pads each head's 1x1
    rows to the widest head (G); its grouped 1x1 weight [K*G, M, 1, 1] is the
    2-D [K*G, M] matrix once the 1x1 kernel axes are dropped."""
    fused, _ = M._fused_heads([net.heads[n] for n in sparse_head_names(net)])
    hidden, out = fused[0], fused[2]
    arrays = (hidden.weight, hidden.bias, out.weight.reshape(out.out_channels, -1), out.bias)
    return dict(zip(SPARSE_INITIALIZERS, (a.detach().numpy().astype(np.float32) for a in arrays)))


def add_unused_initializers(onnx_path, arrays):
    """Appends named constants that no node reads (cv2.dnn and the checker accept them)."""
    import onnx
    from onnx import numpy_helper
    graph_model = onnx.load(onnx_path)
    graph = graph_model.graph
    taken = {i.name for i in graph.initializer} | {n for node in graph.node for n in node.output}
    assert not taken & set(arrays), f"initializer names already used: {taken & set(arrays)}"
    graph.initializer.extend(numpy_helper.from_array(a, name) for name, a in arrays.items())
    onnx.checker.check_model(graph_model)
    onnx.save(graph_model, onnx_path)


def export_front_onnx(net, onnx_path, input_size, opset=None):
    """Writes the front graph (inputs model.INPUT_NAMES; outputs hm, hm_hp, features)
    with the sparse heads' weights as SPARSE_INITIALIZERS."""
    _export_wrapper(FrontWrapper(net), onnx_path, input_size, opset_for(net, opset))
    add_unused_initializers(onnx_path, sparse_head_arrays(net))
    return onnx_path


def read_sparse_heads(onnx_path):
    """The SPARSE_INITIALIZERS arrays as stored in the front graph."""
    import onnx
    from onnx import numpy_helper
    stored = {i.name: i for i in onnx.load(onnx_path).graph.initializer}
    return {name: numpy_helper.to_array(stored[name]) for name in SPARSE_INITIALIZERS}


def sparse_heads_at(arrays, features, cells, head_channels):
    """The sparse heads at the given cells, from the SPARSE_INITIALIZERS arrays.
    features: C x H x W (the front graph's output, batch dropped); cells: (y, x)
    pairs in feature cells; head_channels: ordered head -> c_k of the K heads.
    Returns head -> N x c_k (float64). Zero padding: the heads are 3x3 pad-1 convs."""
    w_hidden, b_hidden = arrays[SPARSE_HIDDEN_WEIGHT], arrays[SPARSE_HIDDEN_BIAS]
    w_out, b_out = arrays[SPARSE_OUT_WEIGHT], arrays[SPARSE_OUT_BIAS]
    k_heads, mid = len(head_channels), w_hidden.shape[0] // len(head_channels)
    group = w_out.shape[0] // k_heads
    padded = np.pad(features.astype(np.float64), ((0, 0), (1, 1), (1, 1)))
    patches = np.stack([padded[:, y:y + 3, x:x + 3] for y, x in cells])  # N x C x 3 x 3
    hidden = np.maximum(np.einsum("nchw,mchw->nm", patches, w_hidden) + b_hidden, 0.0)
    hidden = hidden.reshape(len(cells), k_heads, mid)
    out = np.einsum("nkm,kgm->nkg", hidden, w_out.reshape(k_heads, group, mid)) + b_out.reshape(k_heads, group)
    return {n: out[:, k, :c] for k, (n, c) in enumerate(head_channels.items())}


def parity_cells(height, width, count=SPARSE_PARITY_CELLS, seed=0):
    """count (y, x) cells: the four corners, a cell inside each edge and on the
    rows / columns next to the edges (where zero padding matters), then random ones."""
    fixed = [(0, 0), (0, width - 1), (height - 1, 0), (height - 1, width - 1),
             (0, width // 2), (height - 1, width // 2), (height // 2, 0), (height // 2, width - 1),
             (1, 1), (height - 2, width - 2), (1, width // 3), (height // 3, width - 2)]
    rng = np.random.default_rng(seed)
    rest = max(0, count - len(fixed))
    random = zip(rng.integers(0, height, rest).tolist(), rng.integers(0, width, rest).tolist())
    return fixed + list(random)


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


def parity_error(got, ref):
    """Max abs difference, relative to the reference's largest magnitude where
    that exceeds 1: float32 rounding grows with the values, so a head in cells
    (wh: sizes up to ~50) meets the same bound as a head of probabilities."""
    ref = np.asarray(ref, dtype=np.float64)
    return float(np.abs(np.asarray(got, dtype=np.float64) - ref).max() / max(1.0, float(np.abs(ref).max())))


def parity_check(net, onnx_path, input_size, seed=0, threads=2):
    """parity_error of every head between torch (the unfused heads, as trained)
    and cv2.dnn on one random input."""
    wrapper = M.ExportWrapper(net).eval()
    g = torch.Generator().manual_seed(seed)
    inputs = M.example_inputs(input_size, generator=g)
    with torch.no_grad():
        ref = dict(zip(wrapper.names, wrapper(*inputs)))
    feeds = {n: t.numpy().astype(np.float32) for n, t in zip(M.INPUT_NAMES, inputs)}
    got, _ = cv2_forward(onnx_path, feeds, wrapper.names, threads)
    return {n: parity_error(got[n], ref[n].numpy()) for n in wrapper.names}


def front_parity_check(net, front_path, input_size, seed=0, threads=2):
    """parity_error, torch (unfused heads) vs the front graph: its outputs
    in cv2.dnn (front:<output>) and the sparse heads evaluated from its stored
    initializers on its cv2 features at parity_cells (sparse:<head>)."""
    g = torch.Generator().manual_seed(seed)
    inputs = M.example_inputs(input_size, generator=g)
    wrapper = M.ExportWrapper(net).eval()
    with torch.no_grad():
        ref = dict(zip(wrapper.names, (t.numpy() for t in wrapper(*inputs))))
        ref[FRONT_FEATURES] = net.features(*inputs).numpy()
    feeds = {n: t.numpy().astype(np.float32) for n, t in zip(M.INPUT_NAMES, inputs)}
    names = FrontWrapper(net).names
    got, _ = cv2_forward(front_path, feeds, names, threads)
    diffs = {f"front:{n}": parity_error(got[n], ref[n]) for n in names}
    features = got[FRONT_FEATURES][0]
    cells = parity_cells(*features.shape[1:], seed=seed)
    heads = {n: net.head_channels[n] for n in sparse_head_names(net)}
    sparse = sparse_heads_at(read_sparse_heads(front_path), features, cells, heads)
    ys, xs = (np.array(v) for v in zip(*cells))
    for n in heads:
        at_cells = ref[n][0][:, ys, xs].T  # N x c_k
        diffs[f"sparse:{n}"] = parity_error(sparse[n], at_cells)
    return diffs


def description_yaml(name, category, input_size, head_channels, preset="", front_model=None, sparse_heads=(),
                     corner_labels="as-rendered", tracker_constants=None, provenance=""):
    """The model description read by the C++ loadModelDescription (model_description.h;
    format in docs/model_description.md). The ONNX file is <stem>.onnx beside <stem>.yaml.
    input_size: a square side (written as input_size) or (width, height).
    front_model: the front graph's file name, written with sparse_heads (its
    initializers' head order) after outputs; None writes neither key.
    corner_labels: the training targets' labels (data.LABELS); "canonical" writes
    'corner_labels: canonical', the other leaves the key out (annotated).
    tracker_constants: parse_tracker_constants' dict, written last under a comment.
    provenance: appended to the first comment line (the run and step)."""
    width, height = input_width_height(input_size)
    size_lines = ([f"input_size: {width}"] if width == height
                  else [f"input_width: {width}", f"input_height: {height}"])
    def seq(values):
        # 6 digits: the float32 constants print as written (0.408, not 0.40799999).
        return "[" + ", ".join(f"{float(v):.6g}" for v in values) + "]"
    lines = [
        "%YAML:1.0", "---",
        "# Written by centerpose_track_training.export" + (f" (backbone {preset})" if preset else "")
        + (f": {provenance}" if provenance else "") + ".",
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
    ]
    if front_model is not None:
        lines += [f"front_model: {front_model}", "sparse_heads: [" + ", ".join(sparse_heads) + "]"]
    if corner_labels == "canonical":
        lines.append("corner_labels: canonical")
    if tracker_constants:
        lines.append("# Tracker constants tuned for this network on tuning scenes only "
                     "(models/README.md, \"Tracker constants\").")
        for key, value in tracker_constants.items():
            lines.append(f"{key}: {seq(value) if isinstance(value, list) else f'{float(value):.6g}'}")
    lines.append("")
    return "\n".join(lines)


def print_parity(title, diffs):
    print(f"{title}: max diff (relative above 1) {max(diffs.values()):.3g} "
          + " ".join(f"{k}={v:.2g}" for k, v in diffs.items()))


def export_model(net, out_dir, name, category, input_size, opset=None, check=True, threads=2,
                 front=True, corner_labels="as-rendered", tracker_constants=None, provenance=""):
    """Writes <out_dir>/<name>.onnx, <out_dir>/<name>.yaml and, with front,
    <out_dir>/<name>_front.onnx; returns the parity dict (front graph keys
    front:* / sparse:* merged in) or None."""
    net = net.eval()
    onnx_path = os.path.join(out_dir, name + ".onnx")
    export_onnx(net, onnx_path, input_size, opset)
    front_path = os.path.join(out_dir, name + FRONT_SUFFIX + ".onnx")
    if front:
        export_front_onnx(net, front_path, input_size, opset)
    with open(os.path.join(out_dir, name + ".yaml"), "w") as f:
        f.write(description_yaml(name, category, input_size, net.head_channels,
                                 net.preset if isinstance(net.preset, str) else "custom",
                                 os.path.basename(front_path) if front else None, sparse_head_names(net),
                                 corner_labels, tracker_constants, provenance))
    if not check:
        return None
    diffs = parity_check(net, onnx_path, input_size, threads=threads)
    print_parity("parity torch vs cv2.dnn", diffs)
    if front:
        front_diffs = front_parity_check(net, front_path, input_size, threads=threads)
        print_parity("parity torch vs front graph (cv2.dnn + sparse heads)", front_diffs)
        diffs.update(front_diffs)
    return diffs


def moving_average_note(decay):
    """The description's words for a run's moving average (train.py --ema-decay)."""
    return f"weights: moving average, decay {decay:g} per step"


def load_checkpoint_net_and_note(path, weights="last"):
    """(network in eval mode, the run's arguments, its step or None, what the
    description's first line says of the weights beyond run and step). weights:
    "last" (the step's own, and the note a checkpoint may carry, such as
    average.py's "the mean of ...") or "average" (the moving average that a run
    with train.py --ema-decay keeps beside them)."""
    ckpt = torch.load(path, map_location="cpu")
    args = ckpt["args"]
    net = M.build_network(args["backbone"], pretrained=False)
    if weights == "average":
        if "ema" not in ckpt:
            raise SystemExit(f"{path}: no moving average of the weights (train.py --ema-decay) in this checkpoint")
        net.load_state_dict(ckpt["ema"]["state"])
        note = moving_average_note(ckpt["ema"]["decay"])
    else:
        net.load_state_dict(ckpt["model"])
        note = ckpt.get("note", "")
    return net.eval(), args, ckpt.get("step"), note


def load_checkpoint_net(path, weights="last"):
    """(network in eval mode, the run's arguments, its step or None)."""
    return load_checkpoint_net_and_note(path, weights)[:3]


def main(argv=None):
    p = argparse.ArgumentParser(description="Export a CenterPoseTrack checkpoint to ONNX + description YAML.")
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--out-dir", default="models")
    p.add_argument("--name", default=None, help="file stem (default: from the checkpoint)")
    p.add_argument("--opset", type=int, default=None,
                   help=f"ONNX opset (default: the network's own, else {DEFAULT_OPSET})")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--input-width", type=int, default=None,
                   help="graph input width, px (default: the training input width)")
    p.add_argument("--input-height", type=int, default=None,
                   help="graph input height, px (default: the training input height); another shape than "
                        "the trained one runs, but costs a square-trained network accuracy (training/README.md)")
    p.add_argument("--no-front", action="store_true",
                   help="do not write <name>_front.onnx (heatmaps + features, sparse heads as initializers)")
    p.add_argument("--tracker", action="append", default=[], metavar="KEY=VALUE",
                   help="a tracker constant tuned for this network, written into the description (repeatable): "
                        + ", ".join(TRACKER_CONSTANTS) + f", or {CONFIDENCE_WEIGHTS}=S,D,F,H,B")
    p.add_argument("--weights", choices=("last", "average"), default="last",
                   help="the checkpoint's weights at its step, or the moving average of a run with "
                        "train.py --ema-decay")
    a = p.parse_args(argv)
    try:
        tracker_constants = parse_tracker_constants(a.tracker)
    except ValueError as e:
        p.error(str(e))
    net, args, step, note = load_checkpoint_net_and_note(a.checkpoint, a.weights)
    name = a.name or args.get("name", "centerpose_track")
    trained_height = args.get("input_height") or args["input_size"]
    input_size = (a.input_width or args["input_size"], a.input_height or trained_height)
    if input_size[0] % M.DEEPEST_STRIDE or input_size[1] % M.DEEPEST_STRIDE:
        raise SystemExit(f"input width and height must be multiples of {M.DEEPEST_STRIDE}, got {input_size}")
    diffs = export_model(net, a.out_dir, name, args.get("category", "box"), input_size, a.opset,
                         threads=a.threads, front=not a.no_front, corner_labels=args.get("labels", "as-rendered"),
                         tracker_constants=tracker_constants,
                         provenance=f"run {args.get('name', '?')}" + (f", step {step}" if step is not None else "")
                         + (f" ({note})" if note else ""))
    if max(diffs.values()) > 1e-4:
        raise SystemExit("parity check failed (> 1e-4 of max(1, |value|))")


if __name__ == "__main__":
    main()
