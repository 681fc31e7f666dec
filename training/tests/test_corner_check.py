"""corner_check: each label-group mean is fitted exactly by itself, and the
check runs a network over a sequence folder."""
import os
import sys
import tempfile
import unittest

import numpy as np
import torch

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from centerpose_track_training import corner_check as C  # noqa: E402
from centerpose_track_training import data as D  # noqa: E402
from centerpose_track_training import synthetic as S  # noqa: E402

torch.set_num_threads(1)


class CornerFitTest(unittest.TestCase):
    def test_each_group_mean_fits_itself_only(self):
        t = np.random.default_rng(0).normal(0, 5, (8, 2))
        for name, perms in C.GROUPS.items():
            mean = np.mean([t[p] for p in perms], axis=0)
            fit = C.corner_fit(mean, t)
            self.assertAlmostEqual(fit[name], 0.0, places=12)
            for other in C.GROUPS:
                if other != name:
                    self.assertGreater(fit[other], 0.1, (name, other))

    def test_group_sizes(self):
        self.assertEqual([len(C.GROUPS[k]) for k in ("target", "half_turn_mean", "quarter_turns_mean",
                                                     "all_24_mean")], [1, 2, 4, 24])


class ZeroNet(torch.nn.Module):
    """Corner offsets all zero: the fully shrunk network."""

    def forward(self, image, pre_img, pre_hm, pre_hm_hp):
        h, w = image.shape[2] // 4, image.shape[3] // 4
        return {"hps": torch.zeros(1, 16, h, w)}


class CheckTest(unittest.TestCase):
    def test_a_shrunk_network_fits_the_average_and_reads_zero_ratio(self):
        with tempfile.TemporaryDirectory() as tmp:
            S.write_dataset(tmp, sequences=2, frames=4, width=160, height=120)
            ds = D.SequenceDataset(tmp, 128, augment=False)
            r = C.check(ZeroNet(), ds, samples=6, min_box_cells=0)
        self.assertEqual(r["objects"], 6)
        self.assertEqual(r["pred_over_target"], 0.0)
        self.assertLess(r["all_24_mean"], r["target"])


class DeadUnitsTest(unittest.TestCase):
    def test_a_dead_head_is_counted_and_reset_revives_it(self):
        from centerpose_track_training import model as M
        torch.manual_seed(0)
        net = M.build_network("tiny", pretrained=False)
        head = net.heads["tracking_hp"]
        with torch.no_grad():
            head.conv.bias.fill_(-1e3)  # every ReLU off, whatever the input
        with tempfile.TemporaryDirectory() as tmp:
            S.write_dataset(tmp, sequences=1, frames=3, width=160, height=120)
            ds = D.SequenceDataset(tmp, 64, augment=False)
            dead = C.dead_head_units(net, ds, samples=2)
            mid = head.conv.out_channels
            self.assertEqual(dead["tracking_hp"], (mid, mid))
            self.assertLess(dead["hps"][0], mid)
            head.reset()
            self.assertLess(C.dead_head_units(net, ds, samples=2)["tracking_hp"][0], mid)
            self.assertEqual(float(head.out.bias.abs().max()), 0.0)  # a regression head starts at zero


if __name__ == "__main__":
    unittest.main()
