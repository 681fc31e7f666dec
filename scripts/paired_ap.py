#!/usr/bin/python3
"""Two evaluations of the same scenes compared on paired resamples of the
scenes (the scene bootstrap of src/eval/bootstrap.cpp, for two runs rather
than two rows of one run): two models, or two flip modes, whose per-frame
CSVs (`evaluate --out-dir`) hold the same sequences. Prints each AP@0.5
(VOC AP as src/eval/metrics.cpp computes it), the difference A - B and its
central 95 % over the resamples. Usage:

    paired_ap.py A/per_frame.csv:full B/per_frame.csv:frame_by_frame --sequences data/eval48

--sequences: the evaluated folder (its annotation.json files give each
scene's ground-truth count, with evaluate's --min-visible rule). Needs only
numpy (Debian's python3-numpy)."""
import argparse
import csv
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fit_confidence import voc_ap  # noqa: E402  (the AP as src/eval/metrics.cpp computes it)


def read_run(spec):
    """(sequence names, scores, true positive at IoU >= 0.5) of one method of a CSV."""
    path, _, method = spec.rpartition(":")
    if not path:
        raise SystemExit(f"{spec}: expected CSV:METHOD")
    with open(path) as f:
        rows = [r for r in csv.DictReader(f) if r["method"] == method]
    if not rows:
        raise SystemExit(f"{path}: no rows of method '{method}'")
    names = [r["sequence"] for r in rows]
    scores = np.array([float(r["score"]) for r in rows])
    tp = np.array([r["gt_id"] != "-1" and float(r["iou"]) >= 0.5 for r in rows])
    return names, scores, tp


def ground_truths(folder, min_visible):
    """Scene name -> ground truths that count (visible fraction >= min_visible)."""
    names = sorted(n for n in os.listdir(folder) if os.path.isfile(os.path.join(folder, n, "annotation.json")))
    if not names and os.path.isfile(os.path.join(folder, "annotation.json")):
        names = [""]
    out = {}
    for n in names:
        with open(os.path.join(folder, n, "annotation.json")) as f:
            a = json.load(f)
        out[a.get("name", n)] = sum(o["visible_fraction"] >= min_visible for fr in a["frames"] for o in fr["objects"])
    return out


class Run:
    """One run's predictions, each with the index of its scene."""

    def __init__(self, run, index):
        names, self.scores, self.tp = run
        self.scene = np.array([index[n] for n in names], dtype=int)

    def ap(self, scene_weights, truths):
        """fit_confidence.voc_ap (src/eval/metrics.cpp's AP) with each prediction
        counted as often as its scene was drawn."""
        repeat = scene_weights[self.scene].astype(int)
        return voc_ap(np.repeat(self.scores, repeat), np.repeat(self.tp, repeat), float(np.dot(scene_weights, truths)))


def paired(run_a, run_b, truths_by_name, resamples=1000, level=0.95, seed=1):
    """(AP a, AP b, (low, high) of AP a - AP b over paired scene resamples)."""
    names = sorted(truths_by_name)
    index = {n: i for i, n in enumerate(names)}
    for run in (run_a, run_b):
        unknown = set(run[0]) - set(index)
        if unknown:
            raise SystemExit(f"sequences not in --sequences: {sorted(unknown)[:3]}")
    truths = np.array([truths_by_name[n] for n in names], dtype=float)
    a, b = Run(run_a, index), Run(run_b, index)
    ones = np.ones(len(names))
    rng = np.random.default_rng(seed)
    diff = []
    for _ in range(resamples):
        w = np.bincount(rng.integers(0, len(names), len(names)), minlength=len(names)).astype(float)
        diff.append(a.ap(w, truths) - b.ap(w, truths))
    tail = 0.5 * (1.0 - level)
    low, high = np.quantile(diff, [tail, 1.0 - tail]) if diff else (float("nan"), float("nan"))
    return a.ap(ones, truths), b.ap(ones, truths), (float(low), float(high))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("a", help="CSV:METHOD")
    p.add_argument("b", help="CSV:METHOD")
    p.add_argument("--sequences", required=True)
    p.add_argument("--min-visible", type=float, default=0.1)
    p.add_argument("--resamples", type=int, default=1000)
    a = p.parse_args()
    truths = ground_truths(a.sequences, a.min_visible)
    ap_a, ap_b, (low, high) = paired(read_run(a.a), read_run(a.b), truths, a.resamples)
    print(f"scenes {len(truths)}, ground truths {sum(truths.values())}")
    print(f"AP@0.5 A {ap_a:.4f}  B {ap_b:.4f}  A - B {ap_a - ap_b:+.4f}  "
          f"95 % over {a.resamples} paired scene resamples: {low:+.3f} to {high:+.3f}")


if __name__ == "__main__":
    main()
