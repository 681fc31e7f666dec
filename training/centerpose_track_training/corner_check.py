"""Does a checkpoint read a box's corners from the image, or their average over
labellings it cannot tell apart? Runs the network on unaugmented samples of a
sequence folder and compares its corner offsets (hps, at each object's centre
cell) with the targets and with the targets averaged over a half turn about
up, the four quarter turns, and all 24 labellings of the cuboid
(labelling.py). A network that learnt the labels fits the targets best; one
trained on labels the image does not show fits an average better, with its
offsets shrunk towards the centre (|pred| / |target| well below 1). It also
counts each head's hidden ReLU channels that stay off on every cell of those
samples: a head whose channels all died outputs its bias alone (train.py
--reinit-heads gives it fresh weights).

    PYTHONPATH=training /usr/bin/python3 -m centerpose_track_training.corner_check \\
        --checkpoint training/runs/NAME/last.pt --data data/train_dr --samples 200
"""
import argparse

import numpy as np
import torch

from . import model as M
from .data import LABELS, SequenceDataset
from .labelling import CUBE_ROTATIONS, corner_permutation

# Corner permutations (0-based over the 8 corners) of the label groups compared.
_ALL = [corner_permutation(G)[1:] - 1 for G in CUBE_ROTATIONS]
_ABOUT_UP = [p for p, G in zip(_ALL, CUBE_ROTATIONS) if G[1, 1] == 1]          # 4 quarter turns
_HALF = [p for p, G in zip(_ALL, CUBE_ROTATIONS) if G[1, 1] == 1 and G[0, 0] != 0]  # none and the half turn
GROUPS = {"target": [_ALL[0]], "half_turn_mean": _HALF, "quarter_turns_mean": _ABOUT_UP, "all_24_mean": _ALL}


def corner_fit(pred, target):
    """Mean |pred - x| (cells) for x = the target and its label-group means;
    pred, target: 8 x 2 corner offsets of one object."""
    pred, target = np.asarray(pred, np.float64), np.asarray(target, np.float64)
    return {name: float(np.abs(pred - np.mean([target[p] for p in perms], axis=0)).mean())
            for name, perms in GROUPS.items()}


def check(net, dataset, samples, seed=7, min_box_cells=8.0):
    """Per object (box at least min_box_cells on its longer side): corner_fit and
    the |pred| / |target| ratio, averaged; and the number of objects."""
    rng = np.random.default_rng(seed)
    fits, ratios = [], []
    net.eval()
    for i in rng.choice(len(dataset), min(samples, len(dataset)), replace=False):
        s = dataset[int(i)]
        with torch.no_grad():
            out = net(s["image"][None], s["pre_img"][None], s["pre_hm"][None], s["pre_hm_hp"][None])
        for y, x in zip(*np.nonzero(s["wh_mask"][0].numpy() > 0)):
            if float(s["wh"][:, y, x].max()) < min_box_cells:
                continue
            t = s["hps"][:, y, x].numpy().reshape(8, 2)
            p = out["hps"][0, :, y, x].numpy().reshape(8, 2)
            fits.append(corner_fit(p, t))
            ratios.append(np.abs(p).mean() / max(np.abs(t).mean(), 1e-6))
    result = {k: float(np.mean([f[k] for f in fits])) for k in GROUPS} if fits else {}
    result["pred_over_target"] = float(np.median(ratios)) if ratios else float("nan")
    result["objects"] = len(fits)
    return result


def dead_head_units(net, dataset, samples, seed=7):
    """Per head: (hidden channels off at every cell of the samples, hidden channels)."""
    rng = np.random.default_rng(seed)
    alive = {}
    net.eval()
    for i in rng.choice(len(dataset), min(samples, len(dataset)), replace=False):
        s = dataset[int(i)]
        with torch.no_grad():
            features = net.features(s["image"][None], s["pre_img"][None], s["pre_hm"][None], s["pre_hm_hp"][None])
            for name, head in net.heads.items():
                on = torch.relu(head.conv(features)).amax(dim=(0, 2, 3)) > 0
                alive[name] = on if name not in alive else alive[name] | on
    return {name: (int((~on).sum()), int(on.numel())) for name, on in alive.items()}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--data", required=True, help="sequence folder(s) root")
    p.add_argument("--samples", type=int, default=200)
    p.add_argument("--labels", choices=LABELS, default=None,
                   help="targets' labels (default: those the checkpoint was trained with)")
    p.add_argument("--threads", type=int, default=1)
    a = p.parse_args(argv)
    torch.set_num_threads(a.threads)
    ckpt = torch.load(a.checkpoint, map_location="cpu")
    args = ckpt.get("args", {})
    net = M.build_network(args.get("backbone", "small"), pretrained=False)
    net.load_state_dict(ckpt["model"])
    input_px = (args.get("input_size", 256), args.get("input_height") or args.get("input_size", 256))
    labels = a.labels or args.get("labels", "as-rendered")
    dataset = SequenceDataset([a.data], input_px, augment=False, seed=1, labels=labels)
    r = check(net, dataset, a.samples)
    print(f"{a.checkpoint} (step {ckpt.get('step')}) on {a.data}, {labels} labels, {r['objects']} objects:")
    for k in GROUPS:
        print(f"  mean |pred - {k}|: {r.get(k, float('nan')):.2f} cells")
    print(f"  median |pred| / |target|: {r['pred_over_target']:.2f}")
    dead = dead_head_units(net, dataset, min(a.samples, 50))
    print("  dead hidden channels per head: " + ", ".join(f"{n} {d}/{t}" for n, (d, t) in dead.items()))


if __name__ == "__main__":
    main()
