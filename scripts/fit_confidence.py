#!/usr/bin/python3
"""Fits the tracker's confidence model (CoreParams::confidence, boxConfidence in
include/centerpose_track/core/track.h) to an evaluation's per-frame CSV:

    logit(confidence) = score * logit(detection score) + shape * log(shape std / value)
                      + fit * log(PnP RMS error / box diagonal) + hits * log(matched frames) + bias

by logistic regression (Newton's method, a small L2 term) on whether each
output box is a true positive at 3D IoU >= 0.5. Prints the weights, and the
VOC AP (as src/eval/metrics.cpp computes it) ranked by the CSV's own score and
by the fitted model, on the fitting CSV and on any --check CSV (fit on tuning
scenes, check on held-out ones). Usage:

    evaluate --sequences data/tune48 --model models/box.onnx --rows full --tables 1 \\
        --metric-scale plane --flip-test alternate --out-dir results/tune48
    fit_confidence.py results/tune48/per_frame.csv --ground-truths 9553 \\
        [--check results/eval48/per_frame.csv:9519]

--ground-truths: the run's ground-truth count (the "matched/GT" column's second
number). Needs only numpy (Debian's python3-numpy)."""
import argparse
import csv

import numpy as np

FEATURES = ("score", "shape", "fit", "hits")  # the order of CoreParams::confidence's weights
FLOOR = 1e-4  # what boxConfidence floors the std and the error at (log of 0)


def read_rows(path, method):
    with open(path) as f:
        rows = [r for r in csv.DictReader(f) if r["method"] == method]
    if not rows:
        raise SystemExit(f"{path}: no rows of method '{method}'")
    return rows


def features(rows):
    """N x 4 matrix of the model's inputs (the columns boxConfidence computes)."""
    s = np.clip(np.array([float(r["detection_score"]) for r in rows]), 1e-6, 1 - 1e-6)
    shape = np.maximum(np.array([float(r["dimension_sigma_rel"]) for r in rows]), FLOOR)
    fit = np.maximum(np.array([float(r["reprojection_error_rel"]) for r in rows]), FLOOR)
    hits = np.maximum(np.array([float(r["hits"]) for r in rows]), 1.0)  # frame by frame: -1 -> one view
    x = np.stack([np.log(s / (1 - s)), np.log(shape), np.log(fit), np.log(hits)], axis=1)
    return np.where(np.isfinite(x), x, 0.0)


def true_positives(rows, iou=0.5):
    return np.array([int(r["gt_id"]) >= 0 and float(r["iou"]) >= iou for r in rows])


def voc_ap(confidence, tp, num_ground_truths):
    order = np.argsort(-np.asarray(confidence), kind="stable")
    hit = np.asarray(tp)[order]
    ctp, cfp = np.cumsum(hit), np.cumsum(~hit)
    recall = np.concatenate([[0.0], ctp / num_ground_truths, [1.0]])
    precision = np.concatenate([[0.0], ctp / (ctp + cfp), [0.0]])
    precision = np.maximum.accumulate(precision[::-1])[::-1]
    steps = np.where(recall[1:] != recall[:-1])[0] + 1
    return float(np.sum((recall[steps] - recall[steps - 1]) * precision[steps]))


def fit_logistic(x, y, l2=1e-3, iterations=50):
    """Weights (one per column) and bias of P(y | x) = sigmoid(x w + b)."""
    a = np.concatenate([x, np.ones((len(x), 1))], axis=1)
    w = np.zeros(a.shape[1])
    for _ in range(iterations):
        p = 1.0 / (1.0 + np.exp(-a @ w))
        gradient = a.T @ (p - y) + l2 * w
        hessian = a.T @ (a * (p * (1 - p))[:, None]) + l2 * np.eye(len(w))
        step = np.linalg.solve(hessian, gradient)
        w -= step
        if np.abs(step).max() < 1e-10:
            break
    return w[:-1], w[-1]


def report(label, rows, num_ground_truths, weights, bias):
    x, tp = features(rows), true_positives(rows)
    given = np.array([float(r["score"]) for r in rows])
    print(f"{label}: {len(rows)} boxes, {tp.sum()} true positives of {num_ground_truths} ground truths; "
          f"AP@0.5 by the CSV's score {voc_ap(given, tp, num_ground_truths):.4f}, "
          f"by the fitted model {voc_ap(x @ weights + bias, tp, num_ground_truths):.4f}")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("csv", help="per_frame.csv of the fitting run (evaluate --out-dir)")
    p.add_argument("--ground-truths", type=int, required=True, help="ground truths of that run")
    p.add_argument("--method", default="full", help="row key to fit on (default full)")
    p.add_argument("--check", action="append", default=[], metavar="CSV:GROUND_TRUTHS",
                   help="another run to score the fitted model on (repeatable)")
    a = p.parse_args()
    rows = read_rows(a.csv, a.method)
    weights, bias = fit_logistic(features(rows), true_positives(rows).astype(float))
    print("confidence weights (the model description's confidence_weights; evaluate --confidence-weights):")
    print("  " + ", ".join(f"{n} {w:.3f}" for n, w in zip(FEATURES, weights)) + f", bias {bias:.3f}")
    print("  --confidence-weights " + ",".join(f"{w:.3f}" for w in (*weights, bias)))
    print("  model description line: confidence_weights: [" + ", ".join(f"{w:.3f}" for w in (*weights, bias)) + "]")
    report(a.csv, rows, a.ground_truths, weights, bias)
    for spec in a.check:
        path, _, count = spec.rpartition(":")
        report(path, read_rows(path, a.method), int(count), weights, bias)


if __name__ == "__main__":
    main()
