"""Prior heatmap noise (SPEC section 6): empirical FN / FP rates, noise std, peak k."""
import os
import sys
import unittest

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from centerpose_track_training import prior_noise as P  # noqa: E402
from centerpose_track_training import labelling  # noqa: E402


def square_object(x0, y0, size):
    corners = [[x0 + sx * size, y0 + sy * size] for sx in (0, 1) for sy in (0, 1) for _ in (0, 1)]
    kp = np.array([[x0 + size / 2, y0 + size / 2]] + corners, np.float64)
    return dict(keypoints=kp, visible_fraction=1.0)


class PriorNoiseTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rng = np.random.default_rng(1)
        cls.box = 40.0
        cls.obj = square_object(30.0, 50.0, cls.box)
        cls.trials = 6000
        cls.runs = [P.simulate_prior_points([cls.obj], 128, rng) for _ in range(cls.trials)]

    def test_centre_false_negative_rate(self):
        drawn = sum(any(p["kind"] == "centre" and not p["false_positive"] for p in r) for r in self.runs)
        self.assertAlmostEqual(1 - drawn / self.trials, 0.2, delta=0.02)

    def test_centre_false_positive_rate_and_peak(self):
        fps = [p for r in self.runs for p in r if p["kind"] == "centre" and p["false_positive"]]
        self.assertAlmostEqual(len(fps) / self.trials, 0.1, delta=0.015)
        peaks = np.array([p["peak"] for p in fps])
        self.assertLessEqual(peaks.max(), 0.4)
        self.assertAlmostEqual(peaks.mean(), 0.2, delta=0.03)

    def test_corner_rates_given_the_centre(self):
        with_centre = [r for r in self.runs if any(p["kind"] == "centre" and not p["false_positive"] for p in r)]
        true_corners = sum(1 for r in with_centre for p in r if p["kind"] == "corner" and not p["false_positive"])
        fp_corners = sum(1 for r in with_centre for p in r if p["kind"] == "corner" and p["false_positive"])
        self.assertAlmostEqual(1 - true_corners / (8 * len(with_centre)), 0.1, delta=0.01)
        self.assertAlmostEqual(fp_corners / (8 * len(with_centre)), 0.05, delta=0.008)

    def test_no_corner_without_its_centre(self):
        for r in self.runs:
            if not any(p["kind"] == "centre" and not p["false_positive"] for p in r):
                self.assertFalse(any(p["kind"] == "corner" for p in r))

    def test_noise_std_is_a_fraction_of_the_box(self):
        c = np.array([p["noise"] for r in self.runs for p in r if p["kind"] == "centre" and not p["false_positive"]])
        k = np.array([p["noise"] for r in self.runs for p in r if p["kind"] == "corner" and not p["false_positive"]])
        trunc = 0.9866  # std of a standard normal truncated at 3 sigma
        np.testing.assert_allclose(c.std(axis=0), 0.05 * self.box * trunc, rtol=0.05)
        np.testing.assert_allclose(k.std(axis=0), 0.03 * self.box * trunc, rtol=0.05)
        self.assertLessEqual(np.abs(c).max(), 3 * 0.05 * self.box + 1e-9)

    def test_object_shift_and_scale_are_shared_by_all_points(self):
        # With per-point noise off, every true point moves by one shift and one
        # scale about the box centre: the corners keep their shape.
        params = P.PriorNoiseParams(centre_sigma_box=0.0, corner_sigma_box=0.0, centre_fn=0.0, centre_fp=0.0,
                                    corner_fn=0.0, corner_fp=0.0, object_shift_sigma_box=0.1,
                                    object_scale_sigma=0.08)
        rng = np.random.default_rng(3)
        true = self.obj["keypoints"][1:9]
        shifts, scales = [], []
        for _ in range(3000):
            pts = P.simulate_prior_points([self.obj], 256, rng, params)
            corners = np.array([p["xy"] for p in sorted(pts, key=lambda p: p["channel"]) if p["kind"] == "corner"])
            centre = [p["xy"] for p in pts if p["kind"] == "centre"][0]
            scale = (corners[:, 0].max() - corners[:, 0].min()) / self.box
            np.testing.assert_allclose(corners - centre, scale * (true - true.mean(axis=0)), atol=1e-9)
            shifts.append(centre - true.mean(axis=0))
            scales.append(scale)
        trunc = 0.9866
        np.testing.assert_allclose(np.std(shifts, axis=0), 0.1 * self.box * trunc, rtol=0.06)
        self.assertAlmostEqual(np.std(scales), 0.08 * trunc, delta=0.005)
        self.assertAlmostEqual(np.mean(scales), 1.0, delta=0.005)

    def test_object_flip_relabels_corners_by_half_turn_about_up(self):
        # The flip swaps front and back: corner 1 (---) takes corner 6's (+-+)
        # place, and so on; the set of drawn places stays the same.
        self.assertEqual(P.YAW_180_CHANNEL, [5, 4, 7, 6, 1, 0, 3, 2])
        params = P.PriorNoiseParams(centre_sigma_box=0.0, corner_sigma_box=0.0, centre_fn=0.0, centre_fp=0.0,
                                    corner_fn=0.0, corner_fp=0.0, object_flip_prob=0.3)
        rng = np.random.default_rng(5)
        obj = dict(keypoints=np.array([[50, 50]] + [[20 + 7 * j, 30 + 3 * j * j] for j in range(8)], np.float64),
                   visible_fraction=1.0)
        true = obj["keypoints"][1:9]
        flips, trials = 0, 4000
        for _ in range(trials):
            pts = P.simulate_prior_points([obj], 256, rng, params)
            corners = np.array([p["xy"] for p in sorted(pts, key=lambda p: p["channel"]) if p["kind"] == "corner"])
            if np.allclose(corners, true[P.YAW_180_CHANNEL]):
                flips += 1
            else:
                np.testing.assert_allclose(corners, true)
        self.assertAlmostEqual(flips / trials, 0.3, delta=0.025)

    def test_yaw_channels_are_the_labelling_modules_turns(self):
        # One convention: the channel maps are labelling.corner_permutation of
        # the turns about the object's y (R_new = R_old G) by +90, -90, 180 deg.
        for degrees, channels in ((90, P.YAW_90_CHANNEL), (-90, P.YAW_270_CHANNEL), (180, P.YAW_180_CHANNEL)):
            a = np.radians(degrees)
            G = np.rint([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
            self.assertEqual((labelling.corner_permutation(G)[1:] - 1).tolist(), list(channels), degrees)

    def test_object_quarter_turn_relabels_corners_either_way(self):
        # Two quarter turns are the half turn; each way drawn about equally often.
        self.assertEqual([P.YAW_90_CHANNEL[P.YAW_90_CHANNEL[j]] for j in range(8)], P.YAW_180_CHANNEL)
        self.assertEqual([P.YAW_90_CHANNEL[P.YAW_270_CHANNEL[j]] for j in range(8)], list(range(8)))
        params = P.PriorNoiseParams(centre_sigma_box=0.0, corner_sigma_box=0.0, centre_fn=0.0, centre_fp=0.0,
                                    corner_fn=0.0, corner_fp=0.0, object_quarter_turn_prob=0.4)
        rng = np.random.default_rng(6)
        obj = dict(keypoints=np.array([[50, 50]] + [[20 + 7 * j, 30 + 3 * j * j] for j in range(8)], np.float64),
                   visible_fraction=1.0)
        true = obj["keypoints"][1:9]
        counts, trials = {90: 0, 270: 0}, 4000
        for _ in range(trials):
            pts = P.simulate_prior_points([obj], 256, rng, params)
            corners = np.array([p["xy"] for p in sorted(pts, key=lambda p: p["channel"]) if p["kind"] == "corner"])
            if np.allclose(corners, true[P.YAW_90_CHANNEL]):
                counts[90] += 1
            elif np.allclose(corners, true[P.YAW_270_CHANNEL]):
                counts[270] += 1
            else:
                np.testing.assert_allclose(corners, true)
        self.assertAlmostEqual(counts[90] / trials, 0.2, delta=0.025)
        self.assertAlmostEqual(counts[270] / trials, 0.2, delta=0.025)

    def test_peak_follows_noise_magnitude(self):
        for r in self.runs[:200]:
            for p in r:
                if not p["false_positive"]:
                    sigma = (0.05 if p["kind"] == "centre" else 0.03) * self.box
                    n = np.hypot(*(p["noise"] / sigma))
                    self.assertAlmostEqual(p["peak"], max(1 - 2 ** (n - 4.5), 0), places=9)

    def test_peak_formula(self):
        self.assertAlmostEqual(P.peak_from_noise(0.0), 1 - 2 ** -4.5)
        self.assertEqual(P.peak_from_noise(5.0), 0.0)

    def test_render_draws_peaks_at_points(self):
        points = [dict(kind="centre", channel=0, xy=np.array([10.4, 20.7]), radius=2, peak=0.7),
                  dict(kind="corner", channel=3, xy=np.array([5.0, 6.0]), radius=1, peak=0.5)]
        hm, hm_hp = P.render_prior(points, 32)
        self.assertAlmostEqual(float(hm[0, 20, 10]), 0.7, places=6)
        self.assertEqual(np.unravel_index(hm[0].argmax(), (32, 32)), (20, 10))
        self.assertAlmostEqual(float(hm_hp[3, 6, 5]), 0.5, places=6)
        self.assertEqual(float(hm_hp[[0, 1, 2, 4, 5, 6, 7]].max()), 0.0)


if __name__ == "__main__":
    unittest.main()
