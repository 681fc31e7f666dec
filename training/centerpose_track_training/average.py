"""The mean of the weights of several checkpoints of one network: points of
one fine-tuning path (a run and the run carried on from it) lie in one basin,
and their mean usually sits nearer its floor than either end (the weights of
batch-8 training wander from step to step). Each input is a training
checkpoint (.pt) or an exported model (.onnx, its weights recovered exactly by
from_onnx.py). The output is a weights-only checkpoint for export.py (or for
train.py --resume-from, which restarts Adam on it):

    PYTHONPATH=training /usr/bin/python3 -m centerpose_track_training.average \\
        --inputs models/box.onnx training/runs/box_movenet_dr8/last.pt --out /tmp/mean.pt
    PYTHONPATH=training /usr/bin/python3 -m centerpose_track_training.export \\
        --checkpoint /tmp/mean.pt --out-dir models --name box

Its arguments and step are the last input's; its note (the description's
first line, through export.py) names every input. The movenet backbone has no
batch norm, so every tensor is a weight and the mean needs no statistics
recomputed."""
import argparse
import os

import torch

from . import from_onnx as F


def load_weights(path, backbone="movenet", threads=2):
    """(state dict, run arguments, step) of a checkpoint or an exported model."""
    if path.endswith(".onnx"):
        ckpt, diffs = F.recover_checkpoint(path, os.path.splitext(path)[0] + ".yaml", backbone, threads)
        if max(diffs.values()) > 1e-4:
            raise SystemExit(f"{path}: its recovered weights do not reproduce the graph (> 1e-4)")
    else:
        ckpt = torch.load(path, map_location="cpu")
    return ckpt["model"], ckpt.get("args", {}), ckpt.get("step")


def mean_state(states):
    """The element-wise mean of state dicts with the same keys and shapes
    (tensors that are not floating point, such as counters, from the last)."""
    keys = list(states[-1])
    for i, s in enumerate(states):
        if list(s) != keys or any(s[k].shape != states[-1][k].shape for k in keys):
            raise ValueError(f"input {i + 1} is not the same network as the last input")
    out = {}
    for k in keys:
        v = states[-1][k]
        out[k] = sum(s[k] for s in states) / len(states) if v.dtype.is_floating_point else v.clone()
    return out


def average_checkpoints(paths, backbone="movenet", threads=2):
    loaded = [load_weights(p, backbone, threads) for p in paths]
    described = [f"{a.get('name', os.path.basename(p))} step {s}" for p, (_, a, s) in zip(paths, loaded)]
    _, args, step = loaded[-1]
    return dict(model=mean_state([w for w, _, _ in loaded]), step=step, args=dict(args), history=[],
                note="weights: the mean of " + ", ".join(described))


def main(argv=None):
    p = argparse.ArgumentParser(description="The mean of the weights of checkpoints or exported models.")
    p.add_argument("--inputs", nargs="+", required=True, help="checkpoints (.pt) or exported models (.onnx)")
    p.add_argument("--out", required=True, help="the weights-only checkpoint to write")
    p.add_argument("--backbone", default="movenet", help="for .onnx inputs (default movenet)")
    p.add_argument("--threads", type=int, default=2)
    a = p.parse_args(argv)
    if len(a.inputs) < 2:
        p.error("--inputs: at least two")
    try:
        ckpt = average_checkpoints(a.inputs, a.backbone, a.threads)
    except ValueError as e:
        raise SystemExit(str(e))
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    torch.save(ckpt, a.out)
    print(f"wrote {a.out} ({ckpt['note']}; no optimizer state)")


if __name__ == "__main__":
    main()
