#!/usr/bin/python3
"""The real-footage table (docs/real_footage.md) from an `evaluate --out-dir`
folder run on real annotated sequences with one object each: per method,
frames with an output, frames where the object is found, boxes per frame,
false boxes per frame, the share of found frames held by one track id, the 2D
corner error, the rotation error, AP@0.5 3D IoU and mean IoU.

usage: scripts/real_footage_table.py EVAL_DIR[=LABEL] [EVAL_DIR[=LABEL] ...] [--title T]

With several folders (one per model: the ablation), each row is labelled
"LABEL: method" (LABEL defaults to the folder's name).
"""
import argparse
import csv
import json
import os
import statistics
from collections import Counter, defaultdict


def median(values):
    return statistics.median(values) if values else float("nan")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("eval_dir", nargs="+", help="an evaluate --out-dir folder, optionally =LABEL")
    parser.add_argument("--title", default="Real footage")
    args = parser.parse_args()

    print("# %s\n" % args.title)
    print("| method | frames | with an output | object found (3D overlap) | boxes / frame | false boxes / frame "
          "| found by one id | 2D error (median) | 2D error (mean) | rotation error (median, deg) "
          "| AP@0.5 3D IoU | mean IoU |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for spec in args.eval_dir:
        folder, _, label = spec.partition("=")
        print_rows(folder, (label or os.path.basename(os.path.normpath(folder))) if len(args.eval_dir) > 1 else "")
    print("\n2D error: mean corner distance over the image size (normalised), best of the cube's 24 labellings; "
          "3D IoU on the ground plane (the desk); one id: the share of the found frames that the most frequent "
          "track id holds (the tracker only).")


def print_rows(eval_dir, label):
    with open(os.path.join(eval_dir, "table1.csv")) as f:
        table = {row["key"]: row for row in csv.DictReader(f)}
    rows = defaultdict(list)
    with open(os.path.join(eval_dir, "per_frame.csv")) as f:
        for row in csv.DictReader(f):
            rows[row["method"]].append(row)

    for key, method in (("frame_by_frame", "frame by frame"), ("full", "full tracker")):
        if key not in table:
            continue
        frames = int(table[key]["num_frames"])
        recs = rows.get(key, [])
        with_output = len({(r["sequence"], r["frame"]) for r in recs})
        matched = [r for r in recs if r["gt_id"] != "-1"]
        found = len({(r["sequence"], r["frame"]) for r in matched})
        false_boxes = len(recs) - len(matched)
        ids = Counter((r["sequence"], r["track_id"]) for r in matched if r["track_id"] != "-1")
        one_id = "%.0f %%" % (100.0 * ids.most_common(1)[0][1] / found) if ids and found else "n/a"
        corner = [float(r["corner_error_norm"]) for r in matched]
        rotation = [float(r["rotation_error_deg"]) for r in matched if r["rotation_error_deg"] != "nan"]
        print("| %s | %d | %d (%.0f %%) | %d (%.0f %%) | %.2f | %.2f | %s | %.3f | %.3f | %.1f | %.3f | %.3f |" % (
            (label + ": " if label else "") + method, frames, with_output, 100.0 * with_output / max(frames, 1),
            found, 100.0 * found / max(frames, 1),
            len(recs) / max(frames, 1), false_boxes / max(frames, 1), one_id, median(corner),
            float(table[key]["corner_error_norm"]), median(rotation), float(table[key]["ap_iou"]),
            float(table[key]["mean_iou"])))


if __name__ == "__main__":
    main()
