"""A training checkpoint recovered from an exported model: the network's weights
read back out of <name>.onnx, so that a later run can fine-tune a shipped model
(`train.py --resume-from`) without its original checkpoint (which is not in the
repository, and takes hours of CPU to rebuild).

This works for networks whose export keeps every parameter under its own name:
the `movenet` backbone has no batch norm, so the ONNX initializers are the
state dict's tensors (prefixed `net.`) except the heads, which the export fuses
into one 3x3 and one grouped 1x1 convolution (model._fused_heads) and which are
sliced back out here. A backbone with batch norm (the presets) is folded at
export and cannot be recovered: the missing names are listed and nothing is
written. The recovery is checked by exporting the recovered network again and
comparing it with the original graph in OpenCV DNN (export.parity_check).

    PYTHONPATH=training /usr/bin/python3 -m centerpose_track_training.from_onnx \\
        --model models/box.onnx --out training/runs/box_shipped/last.pt

The checkpoint holds the weights, the step read from the description's first
line (else 0) and the arguments export.py and train.py read (backbone, name,
input size, corner labels, category); no optimizer state, so a run resumed
from it restarts Adam with a warm-up."""
import argparse
import os
import re

import cv2
import numpy as np
import torch

from . import export as E
from . import model as M

FUSED_HIDDEN, FUSED_OUT = "fused.0", "fused.2"  # ExportWrapper.fused's 3x3 conv and grouped 1x1 conv
PREFIX = "net."


def onnx_initializers(onnx_path):
    import onnx
    from onnx import numpy_helper
    return {i.name: numpy_helper.to_array(i) for i in onnx.load(onnx_path).graph.initializer}


def recover_state_dict(net, initializers):
    """net's state dict with every tensor taken from the exported graph's
    initializers; raises ValueError naming what the graph lacks or has in another shape."""
    state = net.state_dict()
    names = list(net.head_channels)
    hidden_w, hidden_b = initializers.get(FUSED_HIDDEN + ".weight"), initializers.get(FUSED_HIDDEN + ".bias")
    out_w, out_b = initializers.get(FUSED_OUT + ".weight"), initializers.get(FUSED_OUT + ".bias")
    if any(a is None for a in (hidden_w, hidden_b, out_w, out_b)):
        raise ValueError(f"the graph has no fused heads ({FUSED_HIDDEN}.*, {FUSED_OUT}.*): not this exporter's")
    mid = hidden_w.shape[0] // len(names)
    width = out_w.shape[0] // len(names)
    heads = {}
    for k, n in enumerate(names):
        c = net.head_channels[n]
        heads[f"heads.{n}.conv.weight"] = hidden_w[k * mid:(k + 1) * mid]
        heads[f"heads.{n}.conv.bias"] = hidden_b[k * mid:(k + 1) * mid]
        heads[f"heads.{n}.out.weight"] = out_w[k * width:k * width + c]
        heads[f"heads.{n}.out.bias"] = out_b[k * width:k * width + c]
    missing, wrong = [], []
    recovered = {}
    for key, tensor in state.items():
        value = heads.get(key, initializers.get(PREFIX + key))
        if value is None:
            missing.append(key)
        elif tuple(value.shape) != tuple(tensor.shape):
            wrong.append(f"{key} {tuple(value.shape)} (network {tuple(tensor.shape)})")
        else:
            recovered[key] = torch.from_numpy(np.array(value, dtype=np.float32)).to(tensor.dtype)
    if missing or wrong:
        raise ValueError("cannot recover the weights (a backbone with batch norm is folded at export): "
                         + (f"{len(missing)} missing, e.g. {', '.join(missing[:4])}" if missing else "")
                         + ("; " if missing and wrong else "") + (f"other shapes: {', '.join(wrong[:4])}" if wrong else ""))
    return recovered


def description_facts(yaml_path):
    """(input width, input height, corner labels, category, run name, step, note)
    of a description; the run, the step and the note on the weights (the
    parentheses after the step, "" if none) from the exporter's first comment
    line (else the model's name, 0 and "")."""
    fs = cv2.FileStorage(yaml_path, cv2.FILE_STORAGE_READ)
    if not fs.isOpened():
        raise ValueError(f"{yaml_path}: cannot read the description")
    side = fs.getNode("input_size")
    width = int(side.real()) if not side.empty() else int(fs.getNode("input_width").real())
    height = int(side.real()) if not side.empty() else int(fs.getNode("input_height").real())
    labels_node = fs.getNode("corner_labels")
    labels = "canonical" if not labels_node.empty() and labels_node.string() == "canonical" else "as-rendered"
    category, name = fs.getNode("category").string(), fs.getNode("name").string()
    with open(yaml_path) as f:
        head = f.read(2000)
    # The exporter's first line: "... export (backbone B): run NAME, step N."
    run = re.search(r": run ([^,\s]+)", head)
    step = re.search(r"\bstep (\d+)", head)
    # "... step N (weights: ...)." : kept, so that exporting the recovered
    # checkpoint writes the same description again.
    first_comment = next((line for line in head.splitlines() if line.startswith("#")), "")
    note = re.search(r"\bstep \d+ \((.*)\)\.?\s*$", first_comment)
    return (width, height, labels, category, run.group(1) if run else name, int(step.group(1)) if step else 0,
            note.group(1) if note else "")


def recover_checkpoint(onnx_path, yaml_path, backbone, threads=2):
    """(checkpoint dict, the parity dict of the recovered network against onnx_path)."""
    width, height, labels, category, name, step, note = description_facts(yaml_path)
    net = M.build_network(backbone, pretrained=False)
    net.load_state_dict(recover_state_dict(net, onnx_initializers(onnx_path)))
    net.eval()
    diffs = E.parity_check(net, onnx_path, (width, height), threads=threads)
    args = dict(backbone=backbone, name=name, input_size=width, input_height=height, labels=labels,
                category=category, recovered_from=os.path.basename(onnx_path))
    ckpt = dict(model=net.state_dict(), step=step, args=args, history=[])
    if note:
        ckpt["note"] = note
    return ckpt, diffs


def main(argv=None):
    p = argparse.ArgumentParser(description="Recover a training checkpoint from an exported ONNX model.")
    p.add_argument("--model", required=True, help="the whole graph, <name>.onnx")
    p.add_argument("--description", default=None, help="its description (default: <name>.yaml beside it)")
    p.add_argument("--backbone", default="movenet", help="the network's backbone (default movenet)")
    p.add_argument("--out", required=True, help="the checkpoint to write (e.g. training/runs/NAME/last.pt)")
    p.add_argument("--threads", type=int, default=2)
    a = p.parse_args(argv)
    yaml_path = a.description or os.path.splitext(a.model)[0] + ".yaml"
    try:
        ckpt, diffs = recover_checkpoint(a.model, yaml_path, a.backbone, a.threads)
    except ValueError as e:
        raise SystemExit(str(e))
    E.print_parity("parity recovered torch vs the original graph (cv2.dnn)", diffs)
    if max(diffs.values()) > 1e-4:
        raise SystemExit("the recovered network does not reproduce the graph (> 1e-4): nothing written")
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    torch.save(ckpt, a.out)
    print(f"wrote {a.out} (step {ckpt['step']}, {len(ckpt['model'])} tensors, no optimizer state)")


if __name__ == "__main__":
    main()
