"""Real-photo negatives: which photos count, the collage frames, and that a
negative sample has empty targets and is drawn at the requested share."""
import os
import sys
import tempfile
import unittest

import cv2
import numpy as np
import torch

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from centerpose_track_training import data as D  # noqa: E402
from centerpose_track_training import negatives as N  # noqa: E402
from centerpose_track_training import synthetic as S  # noqa: E402

torch.set_num_threads(1)


def write_photos(folder):
    rng = np.random.default_rng(0)
    os.makedirs(os.path.join(folder, "scene"))
    os.makedirs(os.path.join(folder, "object"))
    # Smooth random pictures (not flat, so that a pasted photo shows).
    for i in range(3):
        im = cv2.resize(rng.integers(0, 256, (12, 16, 3), dtype=np.uint8), (400, 300))
        cv2.imwrite(os.path.join(folder, "scene", f"wall_{i}.jpg"), im)
    stamp = np.zeros((80, 60, 4), np.uint8)
    stamp[..., :3] = (0, 0, 255)
    stamp[20:60, 15:45, 3] = 255  # a red cut-out: opaque inside, transparent around it
    cv2.imwrite(os.path.join(folder, "object", "apple.png"), stamp)
    cv2.imwrite(os.path.join(folder, "object", "warehouse.png"), stamp)  # box-shaped subject
    with open(os.path.join(folder, "object", "notes.txt"), "w") as f:
        f.write("not an image")


class PhotoCollageTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        write_photos(cls.tmp.name)
        cls.collage = N.PhotoCollage(cls.tmp.name)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_lists_images_without_box_like_subjects(self):
        names = [os.path.basename(p) for p in N.list_photos([self.tmp.name])]
        self.assertEqual(names, ["apple.png", "wall_0.jpg", "wall_1.jpg", "wall_2.jpg"])
        self.assertEqual(len(self.collage), 4)

    def test_frame_pair_is_deterministic_and_moves_a_little(self):
        a, pa = self.collage.frame_pair(np.random.default_rng(3), 160, 120)
        b, pb = self.collage.frame_pair(np.random.default_rng(3), 160, 120)
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(pa, pb)
        self.assertEqual(a.shape, (120, 160, 3))
        self.assertEqual(a.dtype, np.uint8)
        self.assertGreater(a.std(), 5.0)  # a picture, not a flat frame
        # The previous frame is the same picture moved a little: close, not equal.
        diff = np.abs(a.astype(int) - pa.astype(int)).mean()
        self.assertGreater(diff, 0.0)
        self.assertLess(diff, 0.5 * np.abs(a.astype(int) - a.mean()).mean() + 40)
        c, _ = self.collage.frame_pair(np.random.default_rng(4), 160, 120)
        self.assertFalse(np.array_equal(a, c))

    def test_some_frames_are_grey(self):
        greys = 0
        for seed in range(40):
            im, _ = self.collage.frame_pair(np.random.default_rng(seed), 64, 48)
            greys += bool(np.all(im[..., 0] == im[..., 1]) and np.all(im[..., 1] == im[..., 2]))
        self.assertGreater(greys, 2)
        self.assertLess(greys, 20)

    def test_cut_outs_paste_through_their_alpha(self):
        # With only the red cut-out, the canvas is that photo scaled (transparent
        # borders included) and pasted photos show red only inside their alpha.
        folder = os.path.join(self.tmp.name, "object")
        only = N.PhotoCollage([folder], grey_prob=0.0, oblique_prob=0.0)
        im, _ = only.frame_pair(np.random.default_rng(0), 100, 100)
        red = (im[..., 2] > 200) & (im[..., 0] < 50)
        self.assertGreater(red.mean(), 0.0)

    def test_no_photos_is_an_error(self):
        with tempfile.TemporaryDirectory() as empty:
            with self.assertRaises(FileNotFoundError):
                N.PhotoCollage(empty)


class NegativeSamplesTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        S.write_dataset(os.path.join(cls.tmp.name, "seq"), sequences=1, frames=6, width=160, height=120, seed=5)
        write_photos(os.path.join(cls.tmp.name, "photos"))
        cls.collage = N.PhotoCollage(os.path.join(cls.tmp.name, "photos"))

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_negative_sample_has_empty_targets(self):
        ds = D.SequenceDataset(os.path.join(self.tmp.name, "seq"), 64, negatives=self.collage, negative_prob=1.0,
                               empty_prior_prob=1.0)
        for i in range(len(ds)):
            s = ds[i]
            self.assertEqual(float(s["hm"].max()), 0.0)
            for k, v in s.items():
                if k.endswith("_mask"):
                    self.assertEqual(float(v.sum()), 0.0, k)
            self.assertEqual(tuple(s["image"].shape), (3, 64, 64))

    def test_share_of_negatives(self):
        ds = D.SequenceDataset(os.path.join(self.tmp.name, "seq"), 64, negatives=self.collage, negative_prob=0.3)
        ds_plain = D.SequenceDataset(os.path.join(self.tmp.name, "seq"), 64)
        negatives = 0
        for epoch in range(30):
            ds.epoch = epoch
            for i in range(len(ds)):
                negatives += float(ds[i]["hm"].max()) == 0.0
        share = negatives / (30 * len(ds))
        self.assertGreater(share, 0.15)
        self.assertLess(share, 0.45)
        # Without negatives every sample of this data has a box.
        self.assertGreater(float(ds_plain[0]["hm"].max()), 0.5)

    def test_share_without_photos_is_an_error(self):
        with self.assertRaises(ValueError):
            D.SequenceDataset(os.path.join(self.tmp.name, "seq"), 64, negative_prob=0.2)


if __name__ == "__main__":
    unittest.main()
