"""The PyTorch port of MoveNet.SinglePose.Lightning against the original TF.js
graph (tfjs 4.22, wasm backend), whose outputs on three public-domain images
are committed in training/pretrained/movenet_fixture.npz (make_fixture.py)."""
import json
import os
import sys
import unittest

import numpy as np
import torch

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from centerpose_track_training import movenet as MN  # noqa: E402

torch.set_num_threads(1)
FIXTURE = os.path.join(os.path.dirname(__file__), "..", "pretrained", "movenet_fixture.npz")

# Max abs difference allowed per output. Heatmaps: the 1e-3 (measured
# ~3e-6). encoder_stride32 is stored as float16 (values up to 6: rounding up to
# 2e-3); keypoint_regress is in cells, values up to ~40.
TOLERANCE = {"center": 1e-3, "keypoint_heatmap": 1e-3, "features": 1e-3, "encoder_stride32": 5e-3,
             "keypoint_regress": 1e-2}


def port_outputs(net, rgb_hwc_uint8):
    x = torch.from_numpy(rgb_hwc_uint8.astype(np.float32)).permute(2, 0, 1)[None]
    with torch.no_grad():
        out = net(net.normalise_rgb(x))
    return {k: v[0].permute(1, 2, 0).numpy() for k, v in out.items()}  # HWC, like the fixture


class MoveNetPortTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.fixture = np.load(FIXTURE)
        cls.meta = json.loads(bytes(cls.fixture["meta_json"]).decode())
        cls.net = MN.load_movenet()

    def test_port_matches_the_tfjs_original(self):
        for image in self.meta["images"]:
            got = port_outputs(self.net, self.fixture[f"{image}/input_rgb"])
            for key, tol in TOLERANCE.items():
                ref = self.fixture[f"{image}/{key}"].astype(np.float32)
                mine = got[key][..., :ref.shape[-1]]
                self.assertEqual(mine.shape, ref.shape, (image, key))
                diff = float(np.abs(mine - ref).max())
                self.assertLess(diff, tol, f"{image} {key}: max abs diff {diff:.3g}")

    def test_fixture_is_not_trivial_and_the_comparison_discriminates(self):
        image = "hopper_full"
        rgb = self.fixture[f"{image}/input_rgb"]
        ref = self.fixture[f"{image}/keypoint_heatmap"]
        self.assertGreater(float(ref.max()), 0.3)  # a person is found
        # The same pixels in BGR order: a port with the channels swapped would fail the tolerance.
        swapped = port_outputs(self.net, np.ascontiguousarray(rgb[:, :, ::-1]))["keypoint_heatmap"]
        self.assertGreater(float(np.abs(swapped - ref).max()), 10 * TOLERANCE["keypoint_heatmap"])

    def test_weights_carry_their_licence(self):
        saved = torch.load(MN.PRETRAINED_WEIGHTS, map_location="cpu")
        self.assertIn("Apache-2.0", saved["meta"]["licence"])
        folder = os.path.dirname(MN.PRETRAINED_WEIGHTS)
        self.assertTrue(os.path.isfile(os.path.join(folder, "NOTICE")))
        self.assertTrue(os.path.isfile(os.path.join(folder, "LICENSE.Apache-2.0")))


if __name__ == "__main__":
    unittest.main()
