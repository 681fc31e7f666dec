"""prior_check: the truth prior lands on the targets' corners, and the check
reads back how much a network follows its prior: nothing for one that reads
the image, the fraction it copies for one that copies."""
import os
import sys
import tempfile
import unittest

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from centerpose_track_training import data as D  # noqa: E402
from centerpose_track_training import prior_check as P  # noqa: E402
from centerpose_track_training import synthetic as S  # noqa: E402


def copying_net(dataset, alpha):
    """A network that finds every object's centre and corners exactly, except
    that its corners move by alpha of the prior's offset from the truth."""
    truth = {}
    for i in range(len(dataset.index)):
        s = dataset.sample(i, np.random.default_rng(i))
        truth[np.asarray(s["image"]).tobytes()] = P.objects_from_targets(s)

    def forward(image, pre_img, pre_hm, pre_hm_hp):
        c, h, w = np.asarray(image).shape
        heads = {"hm": np.zeros((1, h // 4, w // 4)), "hps": np.zeros((16, h // 4, w // 4)),
                 "hps_uncertainty": np.zeros((16, h // 4, w // 4))}
        for (x, y), _, corners in truth[np.asarray(image).tobytes()]:
            heads["hm"][0, y, x] = 0.9
            pred = corners.copy()
            for j in range(8):
                if pre_hm_hp[j].max() > 0:
                    py, px = np.unravel_index(int(np.argmax(pre_hm_hp[j])), pre_hm_hp[j].shape)
                    # The prior's peak is the floor of its point: compare with the truth's floor.
                    pred[j] += alpha * (np.array([px, py]) - np.floor(corners[j]))
            heads["hps"][:, y, x] = (pred / P.STRIDE - np.array([x, y])).reshape(-1)
        return heads
    return forward


class PriorCheckTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        S.write_dataset(cls.tmp.name, sequences=2, frames=3, width=160, height=120)
        cls.ds = D.SequenceDataset(cls.tmp.name, 128, augment=False, max_frame_gap=1, empty_prior_prob=0.0)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_the_truth_prior_peaks_at_the_targets_corners(self):
        s = self.ds.sample(0, np.random.default_rng(0))
        objects = P.objects_from_targets(s)
        self.assertGreater(len(objects), 0)
        pre_hm, pre_hm_hp = P.truth_prior(objects[:1], (128, 128), (8.0, 0.0))
        _, centre, corners = objects[0]
        for j in range(8):
            if 0 <= corners[j, 0] + 8 < 127 and 0 <= corners[j, 1] < 127:
                py, px = np.unravel_index(int(np.argmax(pre_hm_hp[j])), pre_hm_hp[j].shape)
                self.assertEqual((px, py), tuple(np.floor(corners[j] + [8.0, 0.0]).astype(int)), j)
        self.assertAlmostEqual(float(pre_hm.max()), P.CENTRE_PEAK, places=5)

    def test_the_check_reads_back_how_much_a_network_copies(self):
        for alpha in (0.0, 0.5, 1.0):
            r = P.check(copying_net(self.ds, alpha), self.ds, samples=6, shift_px=8.0)
            self.assertGreater(r["objects"], 0)
            self.assertAlmostEqual(r["follow"], alpha, delta=0.05, msg=alpha)
            self.assertLess(r["error_zero"], 1e-9)  # zero priors: the exact corners
            # A box too long along x: the copying network follows its corners as far.
            self.assertAlmostEqual(r["follow_stretch"], alpha, delta=0.05, msg=alpha)
        # A copying network with a right prior is still right.
        self.assertLess(P.check(copying_net(self.ds, 1.0), self.ds, samples=6)["error_truth"], 1.0)

    def test_the_own_prior_check_reads_back_how_much_a_network_follows_its_own_corners(self):
        # The copying network's own corners on a neighbouring frame are that
        # frame's truth: its prior is off by the motion, and it moves alpha of it.
        ds = D.SequenceDataset(self.tmp.name, 128, augment=False, max_frame_gap=2, empty_prior_prob=0.0)
        for alpha in (0.0, 0.5, 1.0):
            r = P.check_own(copying_net(ds, alpha), ds, samples=6)
            self.assertGreater(r["objects"], 0)
            self.assertGreater(r["error_prior"], 0.1)  # the objects move between frames
            self.assertLess(r["error_zero"], 1e-9)
            self.assertAlmostEqual(r["follow_own"], alpha, delta=0.06, msg=alpha)

    def test_a_training_checkpoint_runs_through_the_check(self):
        import torch
        from centerpose_track_training import model as M
        torch.manual_seed(0)
        torch.set_num_threads(1)
        net = M.build_network("tiny", pretrained=False)
        path = os.path.join(self.tmp.name, "tiny.pt")
        torch.save({"model": net.state_dict(), "args": {"backbone": "tiny", "input_size": 128}}, path)
        forward, size = P.checkpoint_forward(path)
        self.assertEqual(size, (128, 128))
        r = P.check(forward, self.ds, samples=2)
        self.assertGreater(r["objects"], 0)
        for key in ("error_zero", "error_truth", "follow"):
            self.assertTrue(np.isfinite(r[key]), key)
        self.assertTrue(0.0 < r["score_zero"] < 1.0)  # the logits went through the sigmoid

    def test_an_exported_model_runs_through_the_check_with_its_description_size(self):
        model = os.path.join(os.path.dirname(__file__), "..", "..", "test", "data", "tiny_cpt.onnx")
        forward, size = P.onnx_forward(model)
        self.assertEqual(size, (64, 64))  # its description's input_size
        ds = D.SequenceDataset(self.tmp.name, size, augment=False, max_frame_gap=1, empty_prior_prob=0.0)
        r = P.check(forward, ds, samples=2)
        self.assertGreater(r["objects"], 0)
        self.assertTrue(np.isfinite(r["error_zero"]) and np.isfinite(r["follow"]))


if __name__ == "__main__":
    unittest.main()
