"""The `movenet` backbone (model_movenet.py): at initialisation its features are
the pretrained MoveNet's (checked against the TF.js original's fixture, through
this package's own input normalisation), the new stem channels learn, the
ONNX export imports in OpenCV DNN and matches torch, and train.py trains and
resumes it."""
import os
import sys
import tempfile
import unittest

import numpy as np
import onnx
import torch

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from centerpose_track_training import export as E  # noqa: E402
from centerpose_track_training import model as M  # noqa: E402
from centerpose_track_training import synthetic as S  # noqa: E402
from centerpose_track_training import train as TR  # noqa: E402
from centerpose_track_training.data import MEAN_BGR, STD_BGR  # noqa: E402

torch.set_num_threads(1)
FIXTURE = os.path.join(os.path.dirname(__file__), "..", "pretrained", "movenet_fixture.npz")
# Ops the exported graph may hold: what OpenCV DNN 4.6 imports (no Pad, ReduceMean, Resize;
# Clip only in its opset-10 form, min / max as attributes).
ALLOWED_OPS = {"Conv", "ConvTranspose", "Relu", "Clip", "Mul", "Add", "Slice", "Concat", "Sigmoid", "Split",
               "Constant"}


def package_normalised(rgb_hwc_uint8):
    """The package's network input for an RGB image: BGR, (pixel / 255 - mean) / std, NCHW."""
    bgr = rgb_hwc_uint8[:, :, ::-1].astype(np.float32)
    return torch.from_numpy(((bgr / 255.0 - MEAN_BGR) / STD_BGR).transpose(2, 0, 1).copy())[None]


class MoveNetBackboneTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        torch.manual_seed(0)
        cls.net = M.build_network("movenet").eval()

    def test_features_at_start_are_the_pretrained_ones_whatever_the_priors(self):
        fixture = np.load(FIXTURE)
        g = torch.Generator().manual_seed(1)
        for image in ("hopper_full", "present_box"):
            rgb = fixture[f"{image}/input_rgb"]
            side = rgb.shape[0]
            priors = (torch.randn(1, 3, side, side, generator=g), torch.rand(1, 1, side, side, generator=g),
                      torch.rand(1, 8, side, side, generator=g))
            with torch.no_grad():
                features = self.net.features(package_normalised(rgb), *priors)[0].permute(1, 2, 0).numpy()
            diff = float(np.abs(features - fixture[f"{image}/features"]).max())
            self.assertLess(diff, 1e-4, f"{image}: features differ from the TF.js original by {diff:.3g}")

    def test_new_stem_channels_start_at_zero_and_get_gradients(self):
        net = M.build_network("movenet").train()
        stem = net.encoder.stem.conv.weight
        self.assertEqual(stem.shape[1], 3 + 3 + 1 + 8)
        self.assertEqual(float(stem[:, 3:].abs().max()), 0.0)
        out = net(*M.example_inputs(64))
        sum(v.square().mean() for v in out.values()).backward()
        self.assertGreater(float(stem.grad[:, 3:].abs().max()), 0.0)
        self.assertFalse(any(n.startswith("adapter") for n, _ in net.named_parameters()))  # fixed, not trained

    def test_onnx_export_imports_in_opencv_and_matches_torch(self):
        net = M.build_network("movenet").eval()
        with torch.no_grad():  # non-trivial heads and stem channels, so parity means something
            for name, p in net.named_parameters():
                if name.startswith("heads.") or name == "encoder.stem.conv.weight":
                    p.add_(torch.randn_like(p) * 0.05)
        with tempfile.TemporaryDirectory() as d:
            diffs = E.export_model(net, d, "movenet_test", "box", (96, 64), threads=1)
            self.assertLess(max(diffs.values()), 1e-4, diffs)
            graph = onnx.load(os.path.join(d, "movenet_test.onnx"))
            self.assertEqual([o.version for o in graph.opset_import], [10])
            self.assertLessEqual({n.op_type for n in graph.graph.node}, ALLOWED_OPS)
            clips = [n for n in graph.graph.node if n.op_type == "Clip"]
            self.assertEqual(len(clips), 35)  # every ReLU6 of MobileNetV2, as OpenCV's own ReLU6
            # torch writes ReLU6 as Relu + Clip(max=6): one input, bounds as attributes.
            self.assertTrue(all(len(n.input) == 1 and "max" in {a.name for a in n.attribute} for n in clips))
            with open(os.path.join(d, "movenet_test.yaml")) as f:
                self.assertIn("(backbone movenet)", f.read())
            ckpt = os.path.join(d, "last.pt")  # export.py's reload path, without the pretrained file
            torch.save(dict(model=net.state_dict(), args=dict(backbone="movenet")), ckpt)
            reloaded, _, _ = E.load_checkpoint_net(ckpt)
            x = M.example_inputs((96, 64))
            with torch.no_grad():
                self.assertEqual(float((reloaded(*x)["hm"] - net(*x)["hm"]).abs().max()), 0.0)


class BackboneLearningRateTest(unittest.TestCase):
    def test_pretrained_layers_get_the_scaled_rate_and_the_stem_the_full_one(self):
        net = M.build_network("movenet", num_categories=1, pretrained=False)
        groups = TR.parameter_groups(net, 0.1)
        self.assertEqual([g["lr_scale"] for g in groups], [1.0, 0.1])
        slow = set(id(q) for q in groups[1]["params"])
        self.assertTrue(all(id(q) not in slow for q in net.encoder.stem.parameters()))
        self.assertTrue(all(id(q) not in slow for q in net.heads.parameters()))
        self.assertEqual(sum(len(g["params"]) for g in groups), len(list(net.parameters())))
        self.assertGreater(len(slow), 0.5 * len(list(net.parameters())))
        # Early blocks only: the first K blocks slow, later blocks and the neck at the full rate.
        early = TR.parameter_groups(net, 0.1, early_blocks=6)
        slow = set(id(q) for q in early[1]["params"])
        self.assertEqual(slow, set(id(q) for b in net.encoder.blocks[:6] for q in b.parameters()))
        self.assertTrue(all(id(q) not in slow for q in net.neck.parameters()))
        self.assertTrue(all(id(q) not in slow for q in net.encoder.blocks[6].parameters()))
        self.assertEqual(sum(len(g["params"]) for g in early), len(list(net.parameters())))
        # Scale 1 or a network trained from scratch: one group.
        self.assertEqual(len(TR.parameter_groups(net, 1.0)), 1)
        self.assertEqual(len(TR.parameter_groups(M.build_network("tiny", num_categories=1), 0.1)), 1)


class MoveNetTrainTest(unittest.TestCase):
    def test_trains_and_resumes(self):
        with tempfile.TemporaryDirectory() as d:
            S.write_dataset(os.path.join(d, "data"), sequences=1, frames=4, width=96, height=72, seed=2)
            args = ["--data", os.path.join(d, "data"), "--out", os.path.join(d, "run"), "--backbone", "movenet",
                    "--input-size", "64", "--batch-size", "4", "--steps", "16", "--lr", "5e-4", "--warmup", "1",
                    "--lr-drops", "--threads", "1", "--workers", "0", "--checkpoint-every", "8", "--no-augment",
                    "--no-export"]
            rc, _ = TR.train(TR.parse_args(args))
            self.assertEqual(rc, 0)
            ckpt = torch.load(os.path.join(d, "run", "last.pt"))
            losses = np.array([h["total"] for h in TR.unpack_history(ckpt["history"])])
            self.assertEqual(len(losses), 16)
            # Measured 17.8 -> 9.5 (the default rate; 2e-3 on the pretrained net spikes).
            self.assertLess(losses[-3:].mean(), 0.8 * losses[:3].mean())
            args[args.index("--steps") + 1] = "18"
            rc, net = TR.train(TR.parse_args(args))
            self.assertEqual(rc, 0)
            ckpt = torch.load(os.path.join(d, "run", "last.pt"))
            self.assertEqual(ckpt["step"], 18)
            self.assertEqual(ckpt["args"]["backbone"], "movenet")


if __name__ == "__main__":
    unittest.main()
