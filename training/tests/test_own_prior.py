"""own_prior: the network's own corners on the previous frame, found at the
object's previous centre (from the targets), drawn as the tracker draws a
track, in place of the simulated prior of the samples chosen."""
import os
import sys
import unittest

import numpy as np
import torch

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from centerpose_track_training import own_prior as O  # noqa: E402

H, W = 12, 16          # head cells
STRIDE = 4
CELL = (10, 6)         # the object's centre cell in the current frame (x, y)
TRACKING = (-3.5, 1.5)  # previous centre minus that cell
PEAK_CELL = (7, 7)     # where the stub network's score peaks on the previous frame
HPS = np.array([[-2, -2], [-2, 2], [2, -2], [2, 2], [-1.5, -1], [-1.5, 1.5], [1.5, -1], [1.5, 1.5]], np.float64)
SCORE_LOGIT = 1.0


def targets(batch_size=2):
    t = {k: torch.zeros(batch_size, c, H, W) for k, c in
         (("hps_mask", 16), ("tracking_mask", 2), ("tracking", 2))}
    x, y = CELL
    t["hps_mask"][0, :, y, x] = 1.0
    t["tracking_mask"][0, :, y, x] = 1.0
    t["tracking"][0, :, y, x] = torch.tensor(TRACKING)
    return t


class StubNet(torch.nn.Module):
    """Scores one cell on any frame and gives it the corners HPS; records what it was fed."""

    def __init__(self):
        super().__init__()
        self.calls = []

    def forward(self, image, pre_img, pre_hm, pre_hm_hp):
        self.calls.append(dict(same_frames=bool(torch.equal(image, pre_img)), training=self.training,
                               prior_max=float(max(pre_hm.abs().max(), pre_hm_hp.abs().max()))))
        n = image.shape[0]
        hm = torch.full((n, 1, H, W), -8.0)
        hm[:, 0, PEAK_CELL[1], PEAK_CELL[0]] = SCORE_LOGIT
        hps = torch.zeros(n, 16, H, W)
        hps[:, :, PEAK_CELL[1], PEAK_CELL[0]] = torch.from_numpy(HPS.reshape(-1)).float()
        return {"hm": hm, "hps": hps}


def batch(prior_in=(True, True)):
    b = targets(len(prior_in))
    b["pre_img"] = torch.rand(len(prior_in), 3, H * STRIDE, W * STRIDE)
    b["pre_hm"] = torch.zeros(len(prior_in), 1, H * STRIDE, W * STRIDE)
    b["pre_hm_hp"] = torch.zeros(len(prior_in), 8, H * STRIDE, W * STRIDE)
    for i, on in enumerate(prior_in):
        if on:
            b["pre_hm"][i, 0, 5, 5] = 0.7  # a simulated prior somewhere else
    return b


class OwnPriorTest(unittest.TestCase):
    def test_the_previous_centre_comes_from_the_tracking_target(self):
        t = {k: v[0].numpy() for k, v in targets().items()}
        centres = O.previous_objects(t["hps_mask"], t["tracking_mask"], t["tracking"])
        self.assertEqual(len(centres), 1)
        np.testing.assert_allclose(centres[CELL], np.add(CELL, TRACKING))

    def test_the_corners_are_decoded_at_the_score_peak_near_it(self):
        hm = np.zeros((H, W))
        hm[PEAK_CELL[1], PEAK_CELL[0]] = 0.8
        hm[1, 1] = 0.95  # a stronger peak, but farther than PEAK_SEARCH_CELLS
        hps = np.zeros((16, H, W))
        hps[:, PEAK_CELL[1], PEAK_CELL[0]] = HPS.reshape(-1)
        corners, score, peak = O.decode_peak(hm, hps, np.add(CELL, TRACKING), STRIDE)
        self.assertAlmostEqual(score, 0.8)
        self.assertEqual(peak, PEAK_CELL)
        np.testing.assert_allclose(corners, (np.array(PEAK_CELL) + HPS) * STRIDE)
        self.assertIsNone(O.decode_peak(hm, hps, np.array([-10.0, -10.0]), STRIDE))

    def test_a_chosen_sample_gets_the_networks_own_track(self):
        net, b = StubNet(), batch()
        net.train()
        changed = O.replace_with_own_priors(net, b, 1.0, np.random.default_rng(0), STRIDE)
        self.assertEqual(changed, 2)
        # One extra forward, on the previous frame as its own previous frame,
        # with zero priors, in eval mode; training mode is back afterwards.
        self.assertEqual(len(net.calls), 1)
        self.assertTrue(net.calls[0]["same_frames"])
        self.assertFalse(net.calls[0]["training"])
        self.assertEqual(net.calls[0]["prior_max"], 0.0)
        self.assertTrue(net.training)
        corners = (np.array(PEAK_CELL) + HPS) * STRIDE
        score = 1.0 / (1.0 + np.exp(-SCORE_LOGIT))
        for j in range(8):
            plane = b["pre_hm_hp"][0, j].numpy()
            py, px = np.unravel_index(int(np.argmax(plane)), plane.shape)
            self.assertEqual((px, py), tuple(np.floor(corners[j]).astype(int)), j)
            self.assertTrue(O.CORNER_PEAK_RANGE[0] <= plane.max() <= O.CORNER_PEAK_RANGE[1])
        centre = 0.5 * (corners.min(axis=0) + corners.max(axis=0))
        plane = b["pre_hm"][0, 0].numpy()
        py, px = np.unravel_index(int(np.argmax(plane)), plane.shape)
        self.assertEqual((px, py), tuple(np.floor(centre).astype(int)))
        self.assertAlmostEqual(float(plane.max()), score, places=5)
        # The second sample has no object with a previous frame: its prior is now empty.
        self.assertEqual(float(b["pre_hm"][1].abs().max()), 0.0)
        self.assertEqual(float(b["pre_hm_hp"][1].abs().max()), 0.0)

    def test_samples_without_a_prior_and_samples_not_chosen_are_left_alone(self):
        net, b = StubNet(), batch(prior_in=(False, True))
        before = {k: b[k].clone() for k in ("pre_hm", "pre_hm_hp")}
        self.assertEqual(O.replace_with_own_priors(net, b, 0.0, np.random.default_rng(0), STRIDE), 0)
        self.assertEqual(net.calls, [])
        # prob 1: only the sample with a prior (a frame-by-frame sample keeps its zeros).
        self.assertEqual(O.replace_with_own_priors(net, b, 1.0, np.random.default_rng(0), STRIDE), 1)
        self.assertTrue(torch.equal(b["pre_hm"][0], before["pre_hm"][0]))
        self.assertTrue(torch.equal(b["pre_hm_hp"][0], before["pre_hm_hp"][0]))

    def test_a_weak_previous_score_draws_no_track(self):
        global SCORE_LOGIT
        old, SCORE_LOGIT = SCORE_LOGIT, -3.0  # sigmoid 0.047 < MIN_SCORE
        try:
            b = batch()
            O.replace_with_own_priors(StubNet(), b, 1.0, np.random.default_rng(0), STRIDE)
            self.assertEqual(float(b["pre_hm"][0].abs().max()), 0.0)
        finally:
            SCORE_LOGIT = old


if __name__ == "__main__":
    unittest.main()
