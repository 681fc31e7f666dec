"""ONNX export of a tiny model: cv2.dnn loads it, outputs match torch, the
description YAML is readable by cv::FileStorage (via cv2.FileStorage)."""
import os
import sys
import tempfile
import unittest

import cv2
import onnx
import torch

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from centerpose_track_training import export as E  # noqa: E402
from centerpose_track_training import model as M  # noqa: E402

torch.set_num_threads(1)


def randomised_tiny_net():
    """Tiny net with non-trivial weights and BN statistics, so parity is meaningful."""
    torch.manual_seed(0)
    net = M.CenterPoseTrackNet("tiny")
    with torch.no_grad():
        for m in net.modules():
            if isinstance(m, torch.nn.BatchNorm2d):
                m.running_mean.uniform_(-0.2, 0.2)
                m.running_var.uniform_(0.5, 1.5)
                m.weight.uniform_(0.5, 1.5)
                m.bias.uniform_(-0.2, 0.2)
            elif isinstance(m, torch.nn.Conv2d) and m.out_channels in M.HEADS.values():
                m.weight.normal_(0, 0.05)
    return net.eval()


class ExportTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.net = randomised_tiny_net()
        cls.diffs = E.export_model(cls.net, cls.tmp.name, "tiny_test", "box", 64, threads=1)
        cls.onnx_path = os.path.join(cls.tmp.name, "tiny_test.onnx")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_parity_with_torch(self):
        self.assertEqual(set(self.diffs), set(M.HEADS))
        self.assertLessEqual(max(self.diffs.values()), 1e-4)

    def test_fused_heads_compute_the_same_function(self):
        # The export fuses the eleven heads into one 3x3 conv and one grouped 1x1
        # conv; torch, fused against unfused, on a random input.
        g = torch.Generator().manual_seed(3)
        inputs = M.example_inputs(64, generator=g)
        with torch.no_grad():
            plain = M.ExportWrapper(self.net).eval()(*inputs)
            fused = M.ExportWrapper(self.net, fuse_heads=True).eval()(*inputs)
        self.assertEqual(len(plain), len(M.HEADS))
        for name, a, b in zip(M.HEADS, plain, fused):
            self.assertEqual(a.shape, b.shape, name)
            self.assertLess(float((a - b).abs().max()), 1e-5, name)
        # ... and the exported graph is the fused one: a single 3x3 conv reads the features.
        convs = [n for n in onnx.load(self.onnx_path).graph.node if n.op_type == "Conv"]
        groups = [next((a.i for a in n.attribute if a.name == "group"), 1) for n in convs]
        self.assertIn(len(M.HEADS), groups)

    def test_graph_names_and_ops(self):
        g = onnx.load(self.onnx_path).graph
        self.assertEqual([i.name for i in g.input], list(M.INPUT_NAMES))
        self.assertEqual([o.name for o in g.output], list(M.HEADS))
        ops = {n.op_type for n in g.node}
        self.assertFalse(ops & {"Identity", "Clip", "TopK", "GridSample"})

    def test_heatmaps_are_probabilities_in_cv2(self):
        inputs = M.example_inputs(64)
        feeds = {n: t.numpy() for n, t in zip(M.INPUT_NAMES, inputs)}
        outs, _ = E.cv2_forward(self.onnx_path, feeds, list(M.HEADS), threads=1)
        self.assertEqual(outs["hm"].shape, (1, 1, 16, 16))
        self.assertEqual(outs["tracking_hp"].shape, (1, 16, 16, 16))
        for name in ("hm", "hm_hp"):
            self.assertGreaterEqual(outs[name].min(), 0.0)
            self.assertLessEqual(outs[name].max(), 1.0)

    def test_description_yaml_reads_in_filestorage(self):
        fs = cv2.FileStorage(os.path.join(self.tmp.name, "tiny_test.yaml"), cv2.FILE_STORAGE_READ)
        self.assertTrue(fs.isOpened())
        self.assertEqual(fs.getNode("name").string(), "tiny_test")
        self.assertEqual(fs.getNode("architecture").string(), "centerpose_track")
        self.assertTrue(fs.getNode("input_size").isInt())
        self.assertEqual(int(fs.getNode("input_size").real()), 64)
        self.assertEqual(int(fs.getNode("output_stride").real()), 4)
        self.assertAlmostEqual(fs.getNode("std").at(2).real(), 0.278)
        self.assertEqual(fs.getNode("channel_order").string(), "bgr")
        self.assertTrue(fs.getNode("heatmaps_activated").isInt())
        self.assertEqual(int(fs.getNode("heatmaps_activated").real()), 1)
        self.assertAlmostEqual(fs.getNode("uncertainty_lambda").real(), 0.25)
        outs = fs.getNode("outputs")
        self.assertTrue(outs.isMap())
        got = {k: int(outs.getNode(k).real()) for k in outs.keys()}
        self.assertEqual(got, M.HEADS)
        self.assertEqual(list(outs.keys()), list(M.HEADS))
        ins = fs.getNode("inputs")
        self.assertEqual([ins.at(i).string() for i in range(ins.size())], list(M.INPUT_NAMES))


class NonSquareExportTest(unittest.TestCase):
    """The fully convolutional net exported at 64 x 32 (width x height): heads 16 x 8,
    parity with torch at that shape, and the description says input_width / input_height."""

    def test_non_square_export(self):
        net = randomised_tiny_net()
        with tempfile.TemporaryDirectory() as d:
            diffs = E.export_model(net, d, "wide", "box", (64, 32), threads=1)
            self.assertLessEqual(max(diffs.values()), 1e-4)
            feeds = {n: t.numpy() for n, t in zip(M.INPUT_NAMES, M.example_inputs((64, 32)))}
            self.assertEqual(feeds["pre_hm_hp"].shape, (1, 8, 32, 64))
            outs, _ = E.cv2_forward(os.path.join(d, "wide.onnx"), feeds, list(M.HEADS), threads=1)
            self.assertEqual(outs["hps"].shape, (1, 16, 8, 16))
            fs = cv2.FileStorage(os.path.join(d, "wide.yaml"), cv2.FILE_STORAGE_READ)
            self.assertTrue(fs.getNode("input_size").empty())
            self.assertEqual(int(fs.getNode("input_width").real()), 64)
            self.assertEqual(int(fs.getNode("input_height").real()), 32)


if __name__ == "__main__":
    unittest.main()
