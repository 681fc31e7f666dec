"""Canonical corner labels: a relabelling is the same box, the canonical one is y
up and front to the camera, and it does not depend on the labelling it is given
(so a network can read it from the image)."""
import os
import sys
import tempfile
import unittest

import numpy as np
import torch

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from centerpose_track_training import data as D  # noqa: E402
from centerpose_track_training import labelling as B  # noqa: E402
from centerpose_track_training import synthetic as S  # noqa: E402

torch.set_num_threads(1)
SIGNS9 = np.vstack([[0, 0, 0], B.KEYPOINT_SIGNS])


def random_rotation(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def corners(R, t, dims):
    return (SIGNS9 * np.asarray(dims) / 2.0) @ R.T + t


class RelabelTest(unittest.TestCase):
    def test_24_distinct_rotations_identity_first(self):
        self.assertEqual(len(B.CUBE_ROTATIONS), 24)
        np.testing.assert_array_equal(B.CUBE_ROTATIONS[0], np.eye(3))
        self.assertEqual(len({tuple(B.corner_permutation(G)) for G in B.CUBE_ROTATIONS}), 24)

    def test_every_relabelling_is_the_same_box(self):
        rng = np.random.default_rng(0)
        R, t, dims = random_rotation(rng), np.array([0.1, -0.2, 2.0]), np.array([0.3, 0.5, 0.9])
        old = corners(R, t, dims)
        for G in B.CUBE_ROTATIONS:
            kp_new, dims_new = B.relabel(old, dims, G)
            # The new labelling's own corners (R G, permuted dims) are the old points, relabelled.
            np.testing.assert_allclose(corners(R @ G, t, dims_new), kp_new, atol=1e-12)
            self.assertEqual(sorted(dims_new), sorted(dims))

    def test_canonical_is_up_and_front_to_the_camera(self):
        rng = np.random.default_rng(1)
        up = np.array([0.0, -0.9, 0.2])
        up /= np.linalg.norm(up)
        for _ in range(50):
            R, t = random_rotation(rng), np.array(rng.uniform(-0.5, 0.5, 3)) + [0, 0, 3]
            G = B.canonical_rotation(R, up, t)
            axes = R @ G
            # y: the axis nearest up; z: of the four turns about y, the most towards the camera.
            self.assertAlmostEqual(axes[:, 1] @ up, np.max(np.abs(R.T @ up)), places=9)
            to_camera = -t / np.linalg.norm(t)
            turns = [axes[:, 2], -axes[:, 2], axes[:, 0], -axes[:, 0]]
            self.assertAlmostEqual(axes[:, 2] @ to_camera, max(v @ to_camera for v in turns), places=9)

    def test_canonical_labels_do_not_depend_on_the_given_labelling(self):
        rng = np.random.default_rng(2)
        up = np.array([0.0, -1.0, 0.0])
        for _ in range(20):
            R, t, dims = random_rotation(rng), np.array([0.2, 0.1, 2.5]), rng.uniform(0.1, 0.6, 3)
            kp = corners(R, t, dims)
            G = B.canonical_rotation(R, up, t)
            want_kp, want_dims = B.relabel(kp, dims, G)
            for G0 in B.CUBE_ROTATIONS:
                # The same box handed over in another labelling.
                kp0, dims0 = B.relabel(kp, dims, G0)
                G1 = B.canonical_rotation(R @ G0, up, t)
                got_kp, got_dims = B.relabel(kp0, dims0, G1)
                np.testing.assert_allclose(got_kp, want_kp, atol=1e-12)
                np.testing.assert_allclose(got_dims, want_dims, atol=1e-12)


class DatasetLabelsTest(unittest.TestCase):
    def test_a_box_labelled_otherwise_gives_the_same_canonical_targets(self):
        with tempfile.TemporaryDirectory() as tmp:
            folder = S.write_sequence(os.path.join(tmp, "seq"), frames=4, seed=3)
            seq = D.load_sequence(folder)
            # The same frames with the renderer's labels turned a quarter about x (the box "lying").
            G0 = B.CUBE_ROTATIONS[[i for i, G in enumerate(B.CUBE_ROTATIONS)
                                   if np.allclose(G, [[1, 0, 0], [0, 0, -1], [0, 1, 0]])][0]]
            other = D.load_sequence(folder)
            for f in other["frames"]:
                for o in f["objects"]:
                    T = np.asarray(o["T_camera_object"]).reshape(4, 4)
                    kp, dims = B.relabel(np.asarray(o["keypoints_px"]), seq["dimensions"][o["id"]], G0)
                    T[:3, :3] = T[:3, :3] @ G0
                    o["T_camera_object"], o["keypoints_px"] = T.ravel().tolist(), kp.tolist()
            other["dimensions"] = {k: list(np.abs(G0).T @ np.asarray(v)) for k, v in seq["dimensions"].items()}
            for labels, same in (("canonical", True), ("as-rendered", False)):
                targets = []
                for s in (seq, other):
                    ds = D.SequenceDataset([folder], 160, augment=False, labels=labels)
                    ds.sequences = [s]
                    targets.append(ds[2])
                for key in ("hps", "scale", "tracking_hp", "hm_hp"):
                    equal = np.allclose(targets[0][key].numpy(), targets[1][key].numpy(), atol=1e-9)
                    self.assertEqual(equal, same, f"{labels} {key}")

    def test_unknown_labels_are_refused(self):
        with tempfile.TemporaryDirectory() as tmp:
            folder = S.write_sequence(os.path.join(tmp, "seq"), frames=2, seed=4)
            with self.assertRaises(ValueError):
                D.SequenceDataset([folder], 160, labels="upright")


if __name__ == "__main__":
    unittest.main()
