"""Training samples: previous-frame gap, letterbox, and that the flip keeps the
geometry right (mirrored image, mirrored corners with 1<->5 ... 4<->8)."""
import os
import sys
import tempfile
import unittest

import cv2
import numpy as np
import torch

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from centerpose_track_training import data as D  # noqa: E402
from centerpose_track_training import synthetic as S  # noqa: E402

torch.set_num_threads(1)


def corners_cells(sample):
    """Absolute corner cells (8 x 2) of the single object: centre cell + hps."""
    cy, cx = np.argwhere(sample["reg_mask"][0].numpy() > 0)[0]
    return sample["hps"][:, cy, cx].numpy().reshape(8, 2) + [cx, cy]


class ImageOpsTest(unittest.TestCase):
    def test_pyramid_levels_follow_the_letterbox_rule(self):
        # Letterbox::pyramidLevels: halve while the warp would shrink by more than 2.
        for scale, levels in [(1.25, 0), (0.8, 0), (0.5, 0), (0.4, 1), (0.25, 1), (0.2, 2), (0.1333, 2), (0.12, 3)]:
            self.assertEqual(D.pyramid_levels(scale), levels, scale)

    def test_warp_through_the_pyramid_keeps_the_geometry(self):
        # A bright dot at image pixel (200, 120) of a 400 x 240 frame lands at the
        # same input pixel with or without the pyramid (scale 0.2: two levels); a
        # 1-pixel dot that a plain 0.2 warp steps over still shows through it.
        image = np.zeros((240, 400, 3), np.uint8)
        image[118:123, 198:203] = 255
        affine = np.array([[0.2, 0, 3.0], [0, 0.2, 2.0]])
        plain = D.warp(image, affine, 96, 0)[..., 0].astype(np.float64)
        filtered = D.warp(image, affine, 96, 2)[..., 0].astype(np.float64)
        for out in (plain, filtered):
            y, x = np.unravel_index(np.argmax(out), out.shape)
            self.assertLessEqual(abs(x - (0.2 * 200 + 3)), 1)
            self.assertLessEqual(abs(y - (0.2 * 120 + 2)), 1)
        dot = np.zeros((240, 400, 3), np.uint8)
        dot[121, 201] = 255  # between the plain warp's source samples (multiples of 5)
        self.assertEqual(D.warp(dot, affine, 96, 0).max(), 0)
        self.assertGreater(D.warp(dot, affine, 96, 2).max(), 0)

    def test_table_normalise_equals_the_formula(self):
        im = np.random.default_rng(0).integers(0, 256, (37, 53, 3), dtype=np.uint8)
        expected = ((im.astype(np.float32) / 255.0 - D.MEAN_BGR) / D.STD_BGR).transpose(2, 0, 1)
        np.testing.assert_array_equal(D.normalise(im), expected)

    def test_colour_jitter_follows_its_formula(self):
        # Same draws as colour_jitter, the formula on float pixels; the table may
        # round a level differently at an exact .0 boundary only.
        im = np.random.default_rng(1).integers(0, 256, (40, 30, 3), dtype=np.uint8)
        out = D.colour_jitter(np.random.default_rng(7), [im], 0.2)[0]
        rng = np.random.default_rng(7)
        b = rng.uniform(-0.2, 0.2) * 255.0
        c = 1.0 + rng.uniform(-0.2, 0.2)
        gain = 1.0 + rng.uniform(-0.1, 0.1, 3)
        x = im.astype(np.float64)
        expected = np.clip(((x - x.mean()) * c + x.mean() + b) * gain, 0, 255).astype(np.uint8)
        self.assertLessEqual(np.abs(out.astype(int) - expected).max(), 1)
        self.assertGreater(np.mean(out == expected), 0.99)


class SequenceDatasetTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        S.write_dataset(cls.tmp.name, sequences=2, frames=7, width=160, height=120, seed=5)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_lists_all_frames(self):
        ds = D.SequenceDataset(self.tmp.name, 64)
        self.assertEqual(len(ds), 14)
        self.assertEqual(ds.categories, ["box"])

    def test_previous_frame_within_gap(self):
        ds = D.SequenceDataset(self.tmp.name, 64)
        gaps = set()
        for epoch in range(6):
            ds.epoch = epoch
            for i in range(len(ds)):
                rng = np.random.default_rng([epoch, i])
                s = ds.sample(i, rng)
                gaps.add(int(s["previous_index"]) - int(s["frame_index"]))
        self.assertTrue(gaps <= {-2, -1, 0, 1, 2})
        self.assertIn(0, gaps)
        self.assertIn(-2, gaps)

    def test_unaugmented_sample_is_the_letterbox(self):
        ds = D.SequenceDataset(self.tmp.name, 64, augment=False)
        s = ds[3]
        seq = ds.sequences[0]
        image = cv2.imread(os.path.join(seq["folder"], seq["frames"][3]["image"]))
        # 160 x 120 into 64: scale 0.4, shift (0, 8); below 0.5, so through one
        # pyrDown first (80 x 60 at scale 0.8), as the node's Letterbox does.
        expected = cv2.warpAffine(cv2.pyrDown(image), np.array([[0.8, 0, 0], [0, 0.8, 8]]), (64, 64))
        np.testing.assert_allclose(s["image"].numpy(), D.normalise(expected), atol=1e-5)
        self.assertEqual(float(s["image"][:, 0, 0].sub(torch.tensor(-D.MEAN_BGR / D.STD_BGR)).abs().max()), 0.0)
        kp = np.array(seq["frames"][3]["objects"][0]["keypoints_px"])[1:]
        np.testing.assert_allclose(corners_cells(s), (kp * 0.4 + [0, 8]) / 4, atol=1e-4)

    def test_non_square_sample_has_no_letterbox_rows(self):
        # 160 x 120 into 64 x 48 (width x height): scale 0.4, no shift; heads 16 x 12.
        ds = D.SequenceDataset(self.tmp.name, (64, 48), augment=False, empty_prior_prob=0.0)
        s = ds[3]
        seq = ds.sequences[0]
        image = cv2.imread(os.path.join(seq["folder"], seq["frames"][3]["image"]))
        expected = cv2.warpAffine(cv2.pyrDown(image), np.array([[0.8, 0, 0], [0, 0.8, 0]]), (64, 48))
        np.testing.assert_allclose(s["image"].numpy(), D.normalise(expected), atol=1e-5)
        self.assertEqual(tuple(s["pre_hm_hp"].shape), (8, 48, 64))
        self.assertEqual(tuple(s["hm"].shape), (1, 12, 16))
        kp = np.array(seq["frames"][3]["objects"][0]["keypoints_px"])[1:]
        np.testing.assert_allclose(corners_cells(s), kp * 0.4 / 4, atol=1e-4)
        # Augmented, with the mirror: the shapes stay, the mirror is about the width.
        flip = D.SequenceDataset(self.tmp.name, (64, 48), scale_range=0, shift_frac=0, flip_prob=1.0, colour=0)
        b = flip[3]
        np.testing.assert_allclose(b["image"].numpy(), s["image"].numpy()[:, :, ::-1], atol=1e-4)

    def test_flip_mirrors_image_and_permutes_corners(self):
        plain = D.SequenceDataset(self.tmp.name, 64, scale_range=0, shift_frac=0, flip_prob=0.0, colour=0)
        flip = D.SequenceDataset(self.tmp.name, 64, scale_range=0, shift_frac=0, flip_prob=1.0, colour=0)
        a, b = plain[2], flip[2]
        self.assertEqual(int(b["flipped"]), 1)
        np.testing.assert_allclose(b["image"].numpy(), a["image"].numpy()[:, :, ::-1], atol=1e-4)
        qa, qb = corners_cells(a), corners_cells(b)
        # x' = (S - 1) / 4 - x in cells; flipped corner j is the old corner FLIP[j].
        perm = D.FLIP_KEYPOINTS[1:] - 1
        np.testing.assert_allclose(qb[:, 0], 63 / 4 - qa[perm, 0], atol=1e-4)
        np.testing.assert_allclose(qb[:, 1], qa[perm, 1], atol=1e-4)
        # +x corners (5..8) stay on the +x side of the object after relabelling.
        d = qb[4:].mean(axis=0) - qb[:4].mean(axis=0)
        d0 = qa[4:].mean(axis=0) - qa[:4].mean(axis=0)
        self.assertAlmostEqual(d[0], d0[0], places=3)

    def test_wide_band_is_a_letterboxed_crop_with_its_corners(self):
        # Every sample cut to a band of rows: the image is the band's letterbox
        # (bars of the padding colour above and below), the corners follow it
        # (the file's labels, compared below with the file's corners).
        ds = D.SequenceDataset(self.tmp.name, (64, 48), scale_range=0, shift_frac=0, flip_prob=0.0, colour=0,
                               empty_prior_prob=1.0, wide_prob=1.0, labels="as-rendered")
        seq = ds.sequences[0]
        pad = torch.tensor(-D.MEAN_BGR / D.STD_BGR)[:, None]
        for i in range(7):
            rng = np.random.default_rng([3, i])
            s = {k: torch.as_tensor(v) for k, v in ds.sample(i, rng).items()}
            # The same draws: frame gap, then the band.
            rng = np.random.default_rng([3, i])
            rng.integers(max(0, i - 2), min(6, i + 2) + 1)
            rng.random()  # wide or not (always wide here)
            band_h = int(round(160 / rng.uniform(1.5, 1.9)))
            y0 = int(rng.integers(0, 120 - band_h + 1))
            top = 0.5 * 48 - 0.4 * 0.5 * band_h  # scale 0.4 = 64 / 160
            image = s["image"]
            self.assertEqual(float((image[:, 0, :] - pad).abs().max()), 0.0)  # bar row above
            self.assertEqual(float((image[:, 47, :] - pad).abs().max()), 0.0)  # and below
            self.assertGreater(float((image[:, 24, :] - pad).abs().max()), 0.1)  # picture in the middle
            kp = np.array(seq["frames"][i]["objects"][0]["keypoints_px"])[1:]
            if (s["reg_mask"] > 0).any():
                expected = (kp - [0, y0]) * 0.4 + [0, top]
                np.testing.assert_allclose(corners_cells(s), expected / 4, atol=1e-4)
            else:  # the band cut the box away
                self.assertTrue(kp[:, 1].max() <= y0 + 0.5 * band_h or kp[:, 1].min() >= y0 + 0.5 * band_h)

    def test_crop_band_scales_the_visible_fraction(self):
        kp = np.zeros((9, 2))
        kp[1:, 1] = np.linspace(10, 50, 8)  # corner box rows 10..50
        o = dict(keypoints_px=kp, visible_fraction=0.8)
        D.crop_band(o, 30, 100)  # band rows 30..130: half the box stays
        self.assertAlmostEqual(o["visible_fraction"], 0.4)
        np.testing.assert_allclose(o["keypoints_px"][1:, 1], np.linspace(-20, 20, 8))
        self.assertEqual(kp[1, 1], 10)  # the frame's own keypoints untouched
        far = dict(keypoints_px=kp, visible_fraction=1.0)
        D.crop_band(far, 60, 50)
        self.assertEqual(far["visible_fraction"], 0.0)


if __name__ == "__main__":
    unittest.main()
