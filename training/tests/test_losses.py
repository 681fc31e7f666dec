"""Losses (SPEC section 6) against their closed forms on hand values."""
import math
import os
import sys
import unittest

import torch

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from centerpose_track_training import losses as L  # noqa: E402

torch.set_num_threads(1)


def logit(p):
    return math.log(p / (1 - p))


class FocalLossTest(unittest.TestCase):
    def test_matches_hand_computed_value(self):
        # One positive (p = 0.8), one negative near it (y = 0.5, p = 0.3), one far (y = 0, p = 0.1).
        gt = torch.tensor([[[1.0, 0.5, 0.0]]])
        logits = torch.tensor([[[logit(0.8), logit(0.3), logit(0.1)]]])
        pos = math.log(0.8) * 0.2 ** 2
        neg = math.log(0.7) * 0.3 ** 2 * 0.5 ** 4 + math.log(0.9) * 0.1 ** 2 * 1.0
        self.assertAlmostEqual(float(L.focal_loss(logits, gt)), -(pos + neg) / 1.0, places=5)

    def test_normalises_by_number_of_positives(self):
        gt = torch.tensor([[[1.0, 1.0]]])
        logits = torch.tensor([[[logit(0.6), logit(0.9)]]])
        expected = -(math.log(0.6) * 0.4 ** 2 + math.log(0.9) * 0.1 ** 2) / 2
        self.assertAlmostEqual(float(L.focal_loss(logits, gt)), expected, places=5)

    def test_no_positive_uses_negatives_only(self):
        gt = torch.zeros(1, 1, 2)
        logits = torch.tensor([[[logit(0.2), logit(0.4)]]])
        expected = -(math.log(0.8) * 0.04 + math.log(0.6) * 0.16)
        self.assertAlmostEqual(float(L.focal_loss(logits, gt)), expected, places=5)


class MaskedL1Test(unittest.TestCase):
    def test_only_masked_elements_count(self):
        pred = torch.tensor([1.0, 2.0, 3.0, 10.0])
        target = torch.tensor([0.0, 2.5, 1.0, -5.0])
        mask = torch.tensor([1.0, 1.0, 1.0, 0.0])
        self.assertAlmostEqual(float(L.masked_l1(pred, target, mask)), (1.0 + 0.5 + 2.0) / (3 + 1e-4), places=5)

    def test_empty_mask_gives_zero(self):
        self.assertEqual(float(L.masked_l1(torch.ones(3), torch.zeros(3), torch.zeros(3))), 0.0)


class KldPlusTest(unittest.TestCase):
    def test_matches_paper_equation_3(self):
        y, y_hat, s, b = 1.3, 0.9, -0.7, 0.1
        a = (y - y_hat) ** 2
        lam_sigma2 = math.exp(s)
        expected = (math.log(lam_sigma2 / b) + (b * math.exp(-a / b) + a) / lam_sigma2 - 1 + 0.5 * lam_sigma2)
        got = L.kld_plus_elementwise(torch.tensor(y_hat), torch.tensor(y), torch.tensor(s))
        self.assertAlmostEqual(float(got), expected, places=5)

    def test_minimum_over_s_is_at_closed_form(self):
        for err in (0.0, 0.2, 1.0, 3.0):
            s = torch.linspace(-8, 4, 24001)
            losses = L.kld_plus_elementwise(torch.zeros_like(s), torch.full_like(s, err), s)
            s_best = float(s[torch.argmin(losses)])
            self.assertAlmostEqual(s_best, L.kld_plus_optimal_s(err ** 2), delta=2e-3)

    def test_larger_error_wants_larger_uncertainty(self):
        self.assertGreater(L.kld_plus_optimal_s(1.0), L.kld_plus_optimal_s(0.01))

    def test_masked_mean(self):
        pred, target, s = torch.tensor([0.0, 0.0]), torch.tensor([0.5, 100.0]), torch.tensor([0.1, 0.1])
        mask = torch.tensor([1.0, 0.0])
        expected = float(L.kld_plus_elementwise(pred[:1], target[:1], s[:1])) / (1 + 1e-4)
        self.assertAlmostEqual(float(L.kld_plus(pred, target, s, mask)), expected, places=5)


class TotalLossTest(unittest.TestCase):
    def test_weights_scale_their_terms(self):
        torch.manual_seed(0)
        out = {k: torch.randn(1, c, 4, 4) for k, c in
               dict(hm=1, hm_hp=8, wh=2, reg=2, hp_offset=2, tracking=2, tracking_hp=16, hps=16, scale=3,
                    hps_uncertainty=16, scale_uncertainty=3).items()}
        batch = {k: torch.rand_like(v) for k, v in out.items()}
        for k in ("wh", "reg", "hp_offset", "tracking", "tracking_hp", "hps", "scale"):
            batch[k + "_mask"] = (torch.rand_like(out[k]) > 0.5).float()
        total, terms = L.centerpose_track_loss(out, batch)
        expected = sum(L.DEFAULT_WEIGHTS[k] * v for k, v in terms.items())
        self.assertAlmostEqual(float(total), expected, places=4)
        scale_l1 = float(((out["scale"] - batch["scale"]).abs() * batch["scale_mask"]).sum()
                         / (batch["scale_mask"].sum() + 1e-4))
        self.assertAlmostEqual(terms["scale_l1"], scale_l1, places=5)
        total2, _ = L.centerpose_track_loss(out, batch, {"wh": 1.1})
        self.assertAlmostEqual(float(total2) - float(total), terms["wh"], places=4)
        # A scale b of its own changes the scale's KLD+ term and no other.
        _, terms_b = L.centerpose_track_loss(out, batch, kld_b={"scale": 0.001})
        expected_scale = float(L.kld_plus(out["scale"], batch["scale"], out["scale_uncertainty"].clamp(-10, 10),
                                          batch["scale_mask"], 0.001))
        self.assertAlmostEqual(terms_b["scale"], expected_scale, places=5)
        self.assertNotAlmostEqual(terms_b["scale"], terms["scale"], places=3)
        self.assertEqual({k: v for k, v in terms_b.items() if k != "scale"},
                         {k: v for k, v in terms.items() if k != "scale"})

    def test_small_b_makes_the_uncertainty_follow_small_errors(self):
        # Errors of 0.05 and 0.2: with b = 0.1 the optimal variances differ by
        # under 40 %, with b = 0.001 by more than 10x.
        ratio = lambda b: math.exp(L.kld_plus_optimal_s(0.2 ** 2, b) - L.kld_plus_optimal_s(0.05 ** 2, b))
        self.assertLess(ratio(0.1), 1.4)
        self.assertGreater(ratio(0.001), 10.0)


if __name__ == "__main__":
    unittest.main()
