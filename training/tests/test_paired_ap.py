"""scripts/paired_ap.py: with every scene drawn once its AP is fit_confidence's
VOC AP, the same run against itself differs by exactly 0, confident false
boxes added to one run put the whole paired interval on one side, and the
ground truths are counted with evaluate's visibility rule."""
import importlib.util
import json
import os
import tempfile
import unittest

import numpy as np

HERE = os.path.dirname(__file__)


def load(name):
    spec = importlib.util.spec_from_file_location(name, os.path.join(HERE, "..", "..", "scripts", name + ".py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


P = load("paired_ap")
F = load("fit_confidence")


def synthetic_run(num_scenes, seed, extra_false=0):
    """Each scene: 6 truths, 5 of them found (TP in odd scenes, half of them in
    even ones), one false box; extra_false confident false boxes per scene."""
    rng = np.random.default_rng(seed)
    names, scores, tp = [], [], []
    for s in range(num_scenes):
        for _ in range(5):
            names.append(f"seq_{s:04d}"), scores.append(rng.uniform()), tp.append(s % 2 == 1 or rng.uniform() < 0.5)
        names.append(f"seq_{s:04d}"), scores.append(rng.uniform()), tp.append(False)
        for k in range(extra_false):
            names.append(f"seq_{s:04d}"), scores.append(2.0 + k), tp.append(False)
    return names, np.array(scores), np.array(tp)


class PairedApTest(unittest.TestCase):
    def test_all_scenes_once_is_the_voc_ap(self):
        run = synthetic_run(10, 1)
        truths = {f"seq_{s:04d}": 6 for s in range(10)}
        ap_a, ap_b, _ = P.paired(run, run, truths, resamples=10)
        self.assertAlmostEqual(ap_a, F.voc_ap(run[1], run[2], 60))
        self.assertEqual(ap_a, ap_b)

    def test_a_run_against_itself(self):
        run = synthetic_run(12, 2)
        truths = {f"seq_{s:04d}": 6 for s in range(12)}
        _, _, (low, high) = P.paired(run, run, truths, resamples=200)
        self.assertEqual((low, high), (0.0, 0.0))

    def test_confident_false_boxes_cost_on_every_resample(self):
        a, b = synthetic_run(24, 3), synthetic_run(24, 3, extra_false=2)
        truths = {f"seq_{s:04d}": 6 for s in range(24)}
        ap_a, ap_b, (low, high) = P.paired(a, b, truths, resamples=300)
        self.assertGreater(ap_a, ap_b)
        self.assertGreater(low, 0.0)
        self.assertLessEqual(low, ap_a - ap_b)
        self.assertGreaterEqual(high, ap_a - ap_b)

    def test_ground_truths_follow_the_visibility_rule(self):
        with tempfile.TemporaryDirectory() as d:
            for name, fractions in (("seq_0000", [0.05, 0.1, 0.9]), ("seq_0001", [0.0, 0.5])):
                os.makedirs(os.path.join(d, name))
                frames = [{"index": 0, "objects": [{"id": i, "visible_fraction": f} for i, f in enumerate(fractions)]}]
                with open(os.path.join(d, name, "annotation.json"), "w") as f:
                    json.dump({"name": name, "frames": frames}, f)
            self.assertEqual(P.ground_truths(d, 0.1), {"seq_0000": 2, "seq_0001": 1})


if __name__ == "__main__":
    unittest.main()
