"""Head targets of docs/head_targets.md on a hand-made annotation."""
import math
import os
import sys
import tempfile
import unittest

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from centerpose_track_training import synthetic as S  # noqa: E402
from centerpose_track_training import targets as T  # noqa: E402

# Image 400 x 200, input 128: scale 0.32, shift (0, 32); cells = image * 0.08 + (0, 8).
W, H, SIZE = 400, 200, 128


def cells_to_image(q):
    q = np.asarray(q, np.float64)
    return np.stack([q[..., 0] * 12.5, (q[..., 1] - 8.0) * 12.5], axis=-1)


def hand_object(shift_cells=(0.0, 0.0), oid=7, visible=1.0):
    # Corners at cells x in {20.5, 30.5}, y in {10.25, 18.25} (box 10 x 8 cells).
    corners = [[20.5 if sx < 0 else 30.5, 10.25 if sy < 0 else 18.25]
               for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
    q = np.array([[25.5, 14.25]] + corners) + np.asarray(shift_cells)
    return dict(id=oid, keypoints_px=cells_to_image(q), visible_fraction=visible, dimensions_m=[0.4, 0.8, 1.2])


class HeadTargetsTest(unittest.TestCase):
    def setUp(self):
        self.affine = T.letterbox_affine(W, H, SIZE)
        self.t = T.encode_targets([hand_object()], [hand_object((-1.0, 0.0))], self.affine, SIZE)

    def test_letterbox_matches_spec(self):
        np.testing.assert_allclose(self.affine, [[0.32, 0, 0], [0, 0.32, 32]])

    def test_radius_by_hand(self):
        # r3 = (-25.2 + sqrt(25.2^2 + 16 * 0.7 * 24)) / 2 = 2.43 is the smallest root.
        self.assertAlmostEqual(T.gaussian_radius(8, 10), (-25.2 + math.sqrt(25.2 ** 2 + 16 * 0.7 * 24)) / 2, places=9)
        self.assertEqual(T.heatmap_radius(8, 10), 2)

    def test_centre_peak_at_box_centre_cell(self):
        hm = self.t["hm"][0]
        self.assertEqual(np.unravel_index(hm.argmax(), hm.shape), (14, 25))
        self.assertEqual(float(hm[14, 25]), 1.0)
        s = 5.0 / 6.0
        self.assertAlmostEqual(float(hm[14, 26]), math.exp(-1 / (2 * s * s)), places=6)
        self.assertEqual(float(hm[14, 28]), 0.0)  # outside radius 2
        self.assertEqual(int((self.t["reg_mask"][0] > 0).sum()), 1)

    def test_regressions_at_centre_cell(self):
        t = self.t
        np.testing.assert_allclose(t["reg"][:, 14, 25], [0.5, 0.25], atol=1e-6)
        np.testing.assert_allclose(t["wh"][:, 14, 25], [10.0, 8.0], atol=1e-5)
        np.testing.assert_allclose(t["hps"][:2, 14, 25], [-4.5, -3.75], atol=1e-5)
        np.testing.assert_allclose(t["hps"][14:, 14, 25], [5.5, 4.25], atol=1e-5)
        np.testing.assert_allclose(t["scale"][:, 14, 25], [0.5, 1.0, 1.5], atol=1e-6)
        np.testing.assert_allclose(t["tracking"][:, 14, 25], [-0.5, 0.25], atol=1e-5)
        np.testing.assert_allclose(t["tracking_hp"][:, 14, 25], [-1.0, 0.0] * 8, atol=1e-5)
        self.assertEqual(float(t["hps_mask"].sum()), 16.0)

    def test_corner_heatmaps_and_offsets(self):
        t = self.t
        self.assertEqual(float(t["hm_hp"][0, 10, 20]), 1.0)  # corner 1 at cell (20.5, 10.25)
        self.assertEqual(float(t["hm_hp"][7, 18, 30]), 1.0)  # corner 8 at (30.5, 18.25)
        np.testing.assert_allclose(t["hp_offset"][:, 10, 20], [0.5, 0.25], atol=1e-5)
        self.assertEqual(float(t["hp_offset_mask"][0].sum()), 4.0)  # corners pairwise share cells

    def test_previous_box_is_clipped_to_the_head_map(self):
        # Shifted right by 1 cell the box reaches x = 31.5 > W - 1 = 31: clipped.
        t = T.encode_targets([hand_object()], [hand_object((1.0, 0.0))], self.affine, SIZE)
        np.testing.assert_allclose(t["tracking"][:, 14, 25], [(21.5 + 31.0) / 2 - 25, 0.25], atol=1e-5)

    def test_missing_previous_object_has_no_tracking(self):
        t = T.encode_targets([hand_object()], [hand_object(oid=3)], self.affine, SIZE)
        self.assertEqual(float(t["tracking_mask"].sum()), 0.0)
        self.assertEqual(float(t["reg_mask"].sum()), 2.0)

    def test_barely_visible_object_is_skipped(self):
        t = T.encode_targets([hand_object(visible=0.05)], [], self.affine, SIZE)
        self.assertEqual(float(t["hm"].max()), 0.0)
        self.assertEqual(float(t["hps_mask"].sum()), 0.0)

    def test_corner_outside_head_map_keeps_displacement_only(self):
        obj = hand_object()
        obj["keypoints_px"][8] = cells_to_image([40.0, -3.0])  # corner 8 above the map
        t = T.encode_targets([obj], [], self.affine, SIZE)
        self.assertEqual(float(t["hm_hp"][7].max()), 0.0)
        cy, cx = np.argwhere(t["reg_mask"][0] > 0)[0]
        np.testing.assert_allclose(t["hps"][14:, cy, cx], np.array([40.0, -3.0]) - [cx, cy], atol=1e-4)

    def test_cli_writes_npz(self):
        with tempfile.TemporaryDirectory() as d:
            seq = S.write_sequence(os.path.join(d, "s"), frames=3, width=160, height=120, seed=3)
            out = os.path.join(d, "t.npz")
            T.main(["--sequence", seq, "--frame", "2", "--out", out, "--input-size", "128"])
            z = np.load(out)
            self.assertEqual(z["hm"].shape, (1, 32, 32))
            self.assertEqual(int(z["previous"]), 1)
            self.assertEqual(float(z["hm"].max()), 1.0)
            self.assertEqual(float(z["tracking_mask"].sum()), 2.0)


if __name__ == "__main__":
    unittest.main()
