"""Does a network read its prior heatmaps, or copy them? Runs it on unaugmented
samples of a sequence folder three ways: with zero priors, with priors drawn
at the truth (each object's centre and 8 corners, from the sample's own
targets), and with the same priors shifted sideways by --shift input px. At
each object's centre cell it reports the corner error (decoded as the
centre-score peak near that cell plus its corner offsets, input px), the
centre score and the mean corner log-variance with and without the prior,
and how far the decoded corners move with the shifted prior, as a fraction
of the shift: 0 reads the corners from the image, 1 copies the prior. The
same with the prior's box made longer along one axis (--stretch, a wrong
size), and with the kind of error a tracker feeds back: the network's own
frame-by-frame corners on the frame before (own_prior.py), a plausible box
a few pixels off, which a network may follow where it rejects a shifted
truth. A network that copies its prior keeps its tracks' errors
(training/README, the prior options); one that reads it well gains from a
right prior.

    PYTHONPATH=training /usr/bin/python3 -m centerpose_track_training.prior_check \\
        --model models/box.onnx --data data/tune_res48/640x480 --samples 80

--model is an exported ONNX (run with OpenCV DNN, as the node runs it; the
input size comes from its description beside it) or a training checkpoint.
"""
import argparse
import os

import numpy as np

from .data import LABELS, SequenceDataset
from .own_prior import decode_peak, previous_objects, track_points
from .prior_noise import render_prior
from .targets import heatmap_radius

STRIDE = 4  # input px per head cell
CENTRE_PEAK, CORNER_PEAK = 0.9, 0.8  # a confident track's peaks (score, corner confidence k)
PEAK_SEARCH_CELLS = 3  # the centre peak is looked for this far from the object's centre cell
HEADS = ("hm", "hps", "hps_uncertainty")


def objects_from_targets(sample):
    """Per object: (centre cell (x, y), centre in input px, 8 x 2 corners in input px),
    from the sample's hps / reg targets at their mask cells."""
    out = []
    for y, x in zip(*np.nonzero(np.asarray(sample["hps_mask"])[0] > 0)):
        cell = np.array([x, y], np.float64)
        corners = (cell + np.asarray(sample["hps"])[:, y, x].reshape(8, 2)) * STRIDE
        centre = (cell + np.asarray(sample["reg"])[:, y, x]) * STRIDE
        out.append(((int(x), int(y)), centre, corners))
    return out


# Corner channel j has the bits (x y z) of its corner's signs (prior_noise.py):
# channels j and j ^ 0b100 are the two ends of one edge along the box's x axis.
X_EDGE_PARTNER = [j ^ 0b100 for j in range(8)]


def stretched(corners, stretch):
    """The corners of a box whose x dimension is (1 + stretch) times the truth,
    to first order in 2D: each end of an x edge moves along that edge by
    stretch / 2 of its length. A track's wrong size looks like this in its prior."""
    return corners + 0.5 * stretch * (corners - corners[X_EDGE_PARTNER])


def truth_prior(objects, input_wh, shift_px=(0.0, 0.0), stretch=0.0):
    """pre_hm, pre_hm_hp with every object at its truth, moved by shift_px,
    its corners stretched along x by stretch (stretched())."""
    shift = np.asarray(shift_px, np.float64)
    points = []
    for _, centre, corners in objects:
        corners = stretched(corners, stretch) if stretch else corners
        lo, hi = corners.min(axis=0), corners.max(axis=0)
        r = heatmap_radius(hi[1] - lo[1], hi[0] - lo[0])
        points.append(dict(kind="centre", channel=0, xy=centre + shift, radius=r, peak=CENTRE_PEAK))
        points += [dict(kind="corner", channel=j, xy=corners[j] + shift, radius=r, peak=CORNER_PEAK)
                   for j in range(8)]
    return render_prior(points, input_wh)


def decode_at(heads, cell):
    """(corners 8 x 2 input px, centre score, mean corner log-variance) at the
    centre-score peak within PEAK_SEARCH_CELLS of cell."""
    corners, score, (px, py) = decode_peak(np.asarray(heads["hm"])[0], np.asarray(heads["hps"]), cell, STRIDE,
                                           PEAK_SEARCH_CELLS)
    log_var = float(np.mean(np.asarray(heads["hps_uncertainty"])[:, py, px])) if "hps_uncertainty" in heads else np.nan
    return corners, score, log_var


def follow_fraction(moved, prior_moved):
    """How far the decoded corners moved along the prior's move, as a fraction of it
    (least squares over the 8 corners: 0 read from the image, 1 copied)."""
    moved, prior_moved = np.asarray(moved, np.float64), np.asarray(prior_moved, np.float64)
    norm = float((prior_moved * prior_moved).sum())
    return float((moved * prior_moved).sum()) / norm if norm > 0 else float("nan")


def check(forward, dataset, samples, shift_px=8.0, seed=3, stretch=0.2):
    """forward(image, pre_img, pre_hm, pre_hm_hp) -> {head: C x H x W}; returns
    the means over objects (see the module doc) and the number of objects."""
    rng = np.random.default_rng(seed)
    rows = []
    for i in rng.choice(len(dataset.index), min(samples, len(dataset.index)), replace=False):
        s = dataset.sample(int(i), np.random.default_rng(int(i)))
        objects = objects_from_targets(s)
        if not objects:
            continue
        h, w = np.asarray(s["image"]).shape[1:]
        zero = (np.zeros((1, h, w), np.float32), np.zeros((8, h, w), np.float32))
        runs = {name: forward(s["image"], s["pre_img"], *prior) for name, prior in
                (("zero", zero), ("truth", truth_prior(objects, (w, h))),
                 ("shifted", truth_prior(objects, (w, h), (shift_px, 0.0))),
                 ("stretched", truth_prior(objects, (w, h), stretch=stretch)))}
        for cell, _, corners in objects:
            d = {name: decode_at(heads, cell) for name, heads in runs.items()}
            rows.append(dict(
                error_zero=np.abs(d["zero"][0] - corners).mean(), error_truth=np.abs(d["truth"][0] - corners).mean(),
                score_zero=d["zero"][1], score_truth=d["truth"][1],
                log_var_zero=d["zero"][2], log_var_truth=d["truth"][2],
                follow=(d["shifted"][0] - d["truth"][0])[:, 0].mean() / shift_px,
                follow_stretch=follow_fraction(d["stretched"][0] - d["truth"][0],
                                               stretched(corners, stretch) - corners)))
    if not rows:
        return {"objects": 0}
    result = {k: float(np.mean([r[k] for r in rows])) for k in rows[0]}
    result["follow_median"] = float(np.median([r["follow"] for r in rows]))
    result["follow_stretch_median"] = float(np.median([r["follow_stretch"] for r in rows]))
    result["objects"] = len(rows)
    return result


def check_own(forward, dataset, samples, seed=3):
    """The network's own prior (own_prior.py), open loop: on samples whose
    previous frame is a neighbour, its frame-by-frame corners there,
    decoded at each object's previous centre, become the prior of the current
    frame (peaks CENTRE_PEAK / CORNER_PEAK); a frame after counts as well (the
    same motion backwards). Returns the mean corner error
    (input px) of that prior itself, of the current frame with zero priors and
    with that prior, and how far the corners move from the zero-prior ones
    toward it (follow_fraction), with the number of objects. dataset: built
    with max_frame_gap=2 (the previous frame one before, the same or one after)."""
    rng = np.random.default_rng(seed)
    rows = []
    for i in rng.permutation(len(dataset.index)):
        if len(rows) >= samples:
            break
        s = dataset.sample(int(i), np.random.default_rng(int(i)))
        if abs(int(s["previous_index"]) - int(s["frame_index"])) != 1:
            continue
        objects = objects_from_targets(s)
        if not objects:
            continue
        h, w = np.asarray(s["image"]).shape[1:]
        zero = (np.zeros((1, h, w), np.float32), np.zeros((8, h, w), np.float32))
        previous = forward(s["pre_img"], s["pre_img"], *zero)
        centres = previous_objects(*(np.asarray(s[k]) for k in ("hps_mask", "tracking_mask", "tracking")))
        own, points = [], []
        for cell, _, _ in objects:
            decoded = None if cell not in centres else \
                decode_peak(np.asarray(previous["hm"])[0], np.asarray(previous["hps"]), centres[cell], STRIDE)
            own.append(decoded[0] if decoded is not None else None)
            if decoded is not None:
                points += track_points(decoded[0], CENTRE_PEAK, (w, h), None, CORNER_PEAK)
        runs = {"zero": forward(s["image"], s["pre_img"], *zero),
                "own": forward(s["image"], s["pre_img"], *render_prior(points, (w, h)))}
        for (cell, _, corners), prior in zip(objects, own):
            if prior is None:
                continue
            d = {name: decode_at(heads, cell)[0] for name, heads in runs.items()}
            rows.append(dict(error_prior=np.abs(prior - corners).mean(), error_zero=np.abs(d["zero"] - corners).mean(),
                             error_own=np.abs(d["own"] - corners).mean(),
                             follow_own=follow_fraction(d["own"] - d["zero"], prior - d["zero"])))
    if not rows:
        return {"objects": 0}
    result = {k: float(np.mean([r[k] for r in rows])) for k in rows[0]}
    result["follow_own_median"] = float(np.median([r["follow_own"] for r in rows]))
    result["objects"] = len(rows)
    return result


def onnx_forward(path):
    """The exported model through OpenCV DNN, and its input size (w, h) from its description."""
    import cv2
    from .from_onnx import description_facts
    net = cv2.dnn.readNetFromONNX(path)
    size = tuple(description_facts(os.path.splitext(path)[0] + ".yaml")[:2])

    def forward(image, pre_img, pre_hm, pre_hm_hp):
        for name, blob in (("image", image), ("pre_img", pre_img), ("pre_hm", pre_hm), ("pre_hm_hp", pre_hm_hp)):
            net.setInput(np.ascontiguousarray(np.asarray(blob, np.float32)[None]), name)
        return dict(zip(HEADS, (o[0] for o in net.forward(list(HEADS)))))
    return forward, size


def checkpoint_forward(path):
    """A training checkpoint (export.load_checkpoint_net), and the input size it was trained at."""
    import torch
    from .export import load_checkpoint_net
    net, args, _ = load_checkpoint_net(path)
    size = (args["input_size"], args.get("input_height") or args["input_size"])

    def forward(image, pre_img, pre_hm, pre_hm_hp):
        with torch.no_grad():
            out = net(*(torch.as_tensor(np.asarray(b, np.float32))[None] for b in (image, pre_img, pre_hm, pre_hm_hp)))
        heads = {k: out[k][0].numpy() for k in HEADS if k in out}
        heads["hm"] = 1.0 / (1.0 + np.exp(-heads["hm"]))  # the graph's raw logits; the export applies the sigmoid
        return heads
    return forward, size


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--model", required=True, help="exported .onnx (beside its .yaml) or a training checkpoint .pt")
    p.add_argument("--data", required=True, help="sequence folder(s) root")
    p.add_argument("--samples", type=int, default=80)
    p.add_argument("--shift", type=float, default=8.0, help="sideways shift of the prior, input px")
    p.add_argument("--stretch", type=float, default=0.2,
                   help="the prior's box made this much longer along its x axis (a wrong size), relative")
    p.add_argument("--labels", choices=LABELS, default="canonical")
    a = p.parse_args(argv)
    forward, size = (onnx_forward if a.model.endswith(".onnx") else checkpoint_forward)(a.model)
    dataset = SequenceDataset([a.data], size, augment=False, max_frame_gap=1, empty_prior_prob=0.0, labels=a.labels)
    r = check(forward, dataset, a.samples, a.shift, stretch=a.stretch)
    if not r["objects"]:
        raise SystemExit(f"{a.data}: no object in {a.samples} samples")
    print(f"{a.model} on {a.data}, {r['objects']} objects (zero priors / priors at the truth):")
    print(f"  corner error {r['error_zero']:.2f} / {r['error_truth']:.2f} input px")
    print(f"  centre score {r['score_zero']:.3f} / {r['score_truth']:.3f}")
    print(f"  corner log-variance {r['log_var_zero']:.3f} / {r['log_var_truth']:.3f}")
    print(f"  a prior shifted {a.shift:g} input px moves the corners by {r['follow']:.3f} of it "
          f"(median {r['follow_median']:.3f}; 0: read from the image, 1: copied)")
    print(f"  a prior {a.stretch:g} too long along the box's x axis moves the corners by {r['follow_stretch']:.3f} "
          f"of its corners' move (median {r['follow_stretch_median']:.3f})")
    own = check_own(forward, SequenceDataset([a.data], size, augment=False, max_frame_gap=2, empty_prior_prob=0.0,
                                             labels=a.labels), a.samples)
    if own["objects"]:
        print(f"  its own corners on the frame before as the prior ({own['objects']} objects): the prior "
              f"{own['error_prior']:.2f} input px off; the corners {own['error_zero']:.2f} with zero priors, "
              f"{own['error_own']:.2f} with it, moved {own['follow_own']:.3f} of the way to it "
              f"(median {own['follow_own_median']:.3f})")

if __name__ == "__main__":
    main()
