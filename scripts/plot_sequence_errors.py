#!/usr/bin/python3
"""Per-sequence plots of the per-frame evaluation CSV (SPEC section 7): corner
error, world-frame pose jitter and 3D IoU over the frames, one line per method
(e.g. frame-by-frame CenterPose vs CenterPoseTrack), one PNG per sequence.

CSV columns (header line required; written by the evaluate tool through
ObjectronEvaluator::csvHeader / csvRow; one row per prediction and frame):
  sequence             sequence name
  method               method name, e.g. "frame_by_frame" or "tracked"
  frame                frame index within the sequence, from 0
  track_id             tracker id (-1 for methods without tracks)
  gt_id                matched ground-truth object id, -1 if unmatched
  score                detection / track confidence, 0..1
  iou                  3D IoU with the matched ground truth at metric scale (0 if unmatched)
  corner_error_norm    mean 2D corner error in normalised image coordinates
  azimuth_error_deg    viewpoint azimuth error, 0..180
  elevation_error_deg  viewpoint elevation error, 0..180
  translation_jitter_m world-frame translation change since the track's previous frame (m)
  rotation_jitter_deg  world-frame rotation change since the track's previous frame (deg)
Missing values are "nan" (unmatched predictions, the first frame of a track).
Rows of one frame and method (several tracks) are averaged.

Usage: plot_sequence_errors.py per_frame.csv [more.csv ...] --out-dir plots/
"""
import argparse
import csv
import math
import os
import re
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the backend choice)
import numpy as np  # noqa: E402

REQUIRED = ["sequence", "method", "frame", "corner_error_norm", "translation_jitter_m",
            "rotation_jitter_deg", "iou"]
PANELS = [
    ("corner_error_norm", "2D corner error\n(normalised)"),
    ("translation_jitter_m", "translation\njitter (m)"),
    ("rotation_jitter_deg", "rotation\njitter (deg)"),
    ("iou", "3D IoU"),
]


def to_float(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def read_rows(paths):
    """Returns {sequence: {method: {frame: {column: [values]}}}}."""
    data = defaultdict(lambda: defaultdict(lambda: defaultdict(lambda: defaultdict(list))))
    for path in paths:
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            missing = [c for c in REQUIRED if c not in (reader.fieldnames or [])]
            if missing:
                raise ValueError("%s: missing columns %s" % (path, ", ".join(missing)))
            for row in reader:
                frame = int(row["frame"])
                cell = data[row["sequence"]][row["method"]][frame]
                for column, _ in PANELS:
                    cell[column].append(to_float(row[column]))
    return data


def per_frame_mean(frames, column):
    """Frame indices and the mean of one column per frame (NaN where none)."""
    indices = np.array(sorted(frames), dtype=int)
    means = []
    for k in indices:
        values = np.array(frames[k][column], dtype=float)
        values = values[np.isfinite(values)]
        means.append(values.mean() if values.size else math.nan)
    return indices, np.array(means)


def safe_name(name):
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name) or "sequence"


def plot_sequence(sequence, methods, out_dir):
    fig, axes = plt.subplots(len(PANELS), 1, sharex=True, figsize=(9, 2.2 * len(PANELS)))
    for method in sorted(methods):
        for ax, (column, label) in zip(axes, PANELS):
            x, y = per_frame_mean(methods[method], column)
            finite = y[np.isfinite(y)]
            legend = "%s (mean %.4g)" % (method, finite.mean()) if finite.size else method
            ax.plot(x, y, marker=".", markersize=3, linewidth=1, label=legend)
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
    for ax in axes:
        ax.legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("frame")
    fig.suptitle("sequence %s" % sequence)
    fig.tight_layout()
    path = os.path.join(out_dir, safe_name(sequence) + "_errors.png")
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("csv", nargs="+", help="per-frame CSV file(s) of the evaluate tool")
    parser.add_argument("--out-dir", default="plots", help="folder for the PNGs (created)")
    parser.add_argument("--sequence", action="append", help="plot only these sequences")
    args = parser.parse_args(argv)

    data = read_rows(args.csv)
    if not data:
        print("no rows in %s" % ", ".join(args.csv), file=sys.stderr)
        return 1
    os.makedirs(args.out_dir, exist_ok=True)
    for sequence in sorted(data):
        if args.sequence and sequence not in args.sequence:
            continue
        print(plot_sequence(sequence, data[sequence], args.out_dir))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
