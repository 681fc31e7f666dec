"""scripts/fit_confidence.py: the VOC AP as src/eval/metrics.cpp computes it, the
model's inputs read from the per-frame CSV columns, and a fit that recovers
which way each input points on synthetic boxes."""
import csv
import importlib.util
import os
import tempfile
import unittest

import numpy as np

SCRIPT = os.path.join(os.path.dirname(__file__), "..", "..", "scripts", "fit_confidence.py")
spec = importlib.util.spec_from_file_location("fit_confidence", SCRIPT)
F = importlib.util.module_from_spec(spec)
spec.loader.exec_module(F)

COLUMNS = ["sequence", "method", "frame", "track_id", "gt_id", "score", "iou", "detection_score",
           "dimension_sigma_rel", "corner_sigma_rel", "hits", "reprojection_error_rel"]


class VocApTest(unittest.TestCase):
    def test_hand_computed_curve(self):
        # Ranked TP, FP, TP with 4 ground truths: precision 1, 1/2, 2/3 at recall
        # 1/4, 1/4, 1/2; monotone precision 1 up to 1/4, 2/3 up to 1/2, 0 after.
        ap = F.voc_ap([0.9, 0.8, 0.7], np.array([True, False, True]), 4)
        self.assertAlmostEqual(ap, 0.25 * 1.0 + 0.25 * (2.0 / 3.0))

    def test_order_not_values_counts(self):
        tp = np.array([True, False, True, True, False])
        c = np.array([0.9, 0.1, 0.5, 0.7, 0.3])
        self.assertAlmostEqual(F.voc_ap(c, tp, 5), F.voc_ap(np.log(c), tp, 5))
        self.assertAlmostEqual(F.voc_ap(c, tp, 3), 1.0)  # every TP ranked first, all found


class FitTest(unittest.TestCase):
    def write_csv(self, path, n=4000, seed=0):
        """Boxes whose chance of being right falls with the shape std and the fit
        error and rises with the score; hits carry no information."""
        rng = np.random.default_rng(seed)
        score = rng.uniform(0.3, 0.95, n)
        shape = np.exp(rng.normal(-2.5, 0.6, n))
        fit = np.exp(rng.normal(-4.0, 0.6, n))
        hits = rng.integers(1, 100, n)
        z = 2.0 * np.log(score / (1 - score)) - 1.5 * np.log(shape) - 1.0 * np.log(fit) - 7.0
        good = rng.uniform(size=n) < 1.0 / (1.0 + np.exp(-z))
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(COLUMNS)
            for i in range(n):
                w.writerow(["s", "full", i, i, 0, score[i], 0.7 if good[i] else 0.3, score[i], shape[i], 0.03,
                            hits[i], fit[i]])
            w.writerow(["s", "frame_by_frame", 0, -1, -1, 0.5, 0.0, 0.5, 0.1, 0.03, -1, 0.02])  # other method
        return good

    def test_recovers_the_directions_and_ranks_better_than_the_score(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "per_frame.csv")
            good = self.write_csv(path)
            rows = F.read_rows(path, "full")
            self.assertEqual(len(rows), len(good))
            x, tp = F.features(rows), F.true_positives(rows)
            np.testing.assert_array_equal(tp, good)
            weights, bias = F.fit_logistic(x, tp.astype(float))
            score_w, shape_w, fit_w, hits_w = weights
            self.assertAlmostEqual(score_w, 2.0, delta=0.4)
            self.assertAlmostEqual(shape_w, -1.5, delta=0.4)
            self.assertAlmostEqual(fit_w, -1.0, delta=0.4)
            self.assertLess(abs(hits_w), 0.3)
            by_score = F.voc_ap([float(r["score"]) for r in rows], tp, len(rows))
            by_fit = F.voc_ap(x @ weights + bias, tp, len(rows))
            self.assertGreater(by_fit, by_score + 0.01)

    def test_features_are_the_logs_the_tracker_takes(self):
        rows = [dict(detection_score="0.8", dimension_sigma_rel="0.2", reprojection_error_rel="0.0", hits="-1")]
        x = F.features(rows)[0]
        np.testing.assert_allclose(x, [np.log(4.0), np.log(0.2), np.log(F.FLOOR), 0.0])


if __name__ == "__main__":
    unittest.main()
