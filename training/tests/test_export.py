"""ONNX export of a tiny model: cv2.dnn loads it, outputs match torch, the
description YAML is readable by cv::FileStorage (via cv2.FileStorage); the
front graph (heatmaps + features) and its sparse-head initializers reproduce
the torch heads."""
import os
import re
import sys
import tempfile
import unittest

import cv2
import numpy as np
import onnx
import torch

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from centerpose_track_training import export as E  # noqa: E402
from centerpose_track_training import model as M  # noqa: E402

torch.set_num_threads(1)

SPARSE_HEADS = ["wh", "hps", "reg", "hp_offset", "scale", "tracking", "tracking_hp",
                "hps_uncertainty", "scale_uncertainty"]
FRONT_OUTPUTS = ["hm", "hm_hp", "features"]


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


def sparse_heads_by_loops(arrays, features, y, x, head_channels, padding="zero"):
    """The sparse-head formula written out cell by cell, independent of the
    export's vectorised one: head -> c_k values at feature cell (y, x).
    padding: "zero" (the conv's) or "edge" (a wrong one, to show the border matters)."""
    w_hidden, b_hidden = arrays[E.SPARSE_HIDDEN_WEIGHT], arrays[E.SPARSE_HIDDEN_BIAS]
    w_out, b_out = arrays[E.SPARSE_OUT_WEIGHT], arrays[E.SPARSE_OUT_BIAS]
    channels, height, width = features.shape
    mid, group = w_hidden.shape[0] // len(head_channels), w_out.shape[0] // len(head_channels)
    patch = np.zeros((channels, 3, 3))
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            yy, xx = y + dy, x + dx
            inside = 0 <= yy < height and 0 <= xx < width
            if inside or padding == "edge":
                patch[:, dy + 1, dx + 1] = features[:, min(max(yy, 0), height - 1), min(max(xx, 0), width - 1)]
    values = {}
    for k, (name, c) in enumerate(head_channels.items()):
        rows = slice(k * mid, (k + 1) * mid)
        hidden = np.maximum(b_hidden[rows] + (w_hidden[rows] * patch).sum(axis=(1, 2, 3)), 0.0)
        values[name] = b_out[k * group:k * group + c] + w_out[k * group:k * group + c] @ hidden
    return values


class ExportTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.net = randomised_tiny_net()
        cls.diffs = E.export_model(cls.net, cls.tmp.name, "tiny_test", "box", 64, threads=1)
        cls.onnx_path = os.path.join(cls.tmp.name, "tiny_test.onnx")
        cls.front_path = os.path.join(cls.tmp.name, "tiny_test_front.onnx")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_parity_with_torch(self):
        expected = (set(M.HEADS) | {f"front:{n}" for n in FRONT_OUTPUTS}
                    | {f"sparse:{n}" for n in SPARSE_HEADS})
        self.assertEqual(set(self.diffs), expected)
        self.assertLessEqual(max(self.diffs.values()), 1e-4)

    def test_parity_error_is_relative_above_one(self):
        # Absolute for values within [-1, 1], relative to the largest magnitude
        # above: a 1e-6 relative rounding of sizes near 50 passes, 1e-3 does not.
        self.assertAlmostEqual(E.parity_error([0.5, 0.2], [0.5, 0.3]), 0.1)
        self.assertAlmostEqual(E.parity_error([50.0, 1.0], [50.006, 1.0]), 0.006 / 50.006)
        self.assertLess(E.parity_error(np.float32([48.0001]), [48.0]), 1e-4)
        self.assertGreater(E.parity_error([48.05], [48.0]), 1e-4)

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

    def test_front_graph_names_and_ops(self):
        main, front = onnx.load(self.onnx_path), onnx.load(self.front_path)
        self.assertEqual([o.version for o in front.opset_import], [E.DEFAULT_OPSET])

        def shapes(values):
            return [(v.name, [d.dim_value for d in v.type.tensor_type.shape.dim]) for v in values]

        self.assertEqual(shapes(front.graph.input), shapes(main.graph.input))
        self.assertEqual([i.name for i in front.graph.input], list(M.INPUT_NAMES))
        self.assertEqual([o.name for o in front.graph.output], FRONT_OUTPUTS)
        ops = {n.op_type for n in front.graph.node}
        self.assertFalse(ops & {"Identity", "Clip", "TopK", "GridSample"})

    def test_front_graph_runs_in_cv2(self):
        feeds = {n: t.numpy() for n, t in zip(M.INPUT_NAMES, M.example_inputs(64))}
        front, _ = E.cv2_forward(self.front_path, feeds, FRONT_OUTPUTS, threads=1)
        self.assertEqual(front["hm"].shape, (1, 1, 16, 16))
        self.assertEqual(front["hm_hp"].shape, (1, 8, 16, 16))
        self.assertEqual(front["features"].shape, (1, 32, 16, 16))
        # The same heatmaps as the main graph's (probabilities, sigmoid applied).
        main, _ = E.cv2_forward(self.onnx_path, feeds, ["hm", "hm_hp"], threads=1)
        for name in ("hm", "hm_hp"):
            self.assertLess(float(np.abs(front[name] - main[name]).max()), 1e-5, name)

    def test_sparse_initializers_hold_the_heads_unused(self):
        graph = onnx.load(self.front_path).graph
        consumed = {name for node in graph.node for name in node.input} | {i.name for i in graph.input}
        for name in E.SPARSE_INITIALIZERS:
            self.assertNotIn(name, consumed)
        arrays = E.read_sparse_heads(self.front_path)
        k, c, mid, group = len(SPARSE_HEADS), 32, 16, 16
        expected = {E.SPARSE_HIDDEN_WEIGHT: (k * mid, c, 3, 3), E.SPARSE_HIDDEN_BIAS: (k * mid,),
                    E.SPARSE_OUT_WEIGHT: (k * group, mid), E.SPARSE_OUT_BIAS: (k * group,)}
        self.assertEqual({n: a.shape for n, a in arrays.items()}, expected)
        self.assertTrue(all(a.dtype == np.float32 for a in arrays.values()))
        # Row layout: head k's filters at rows k*M.., its 1x1 rows at k*G.., the rest zero.
        for i, name in enumerate(SPARSE_HEADS):
            head, ch = self.net.heads[name], M.HEADS[name]
            hidden, out = slice(i * mid, (i + 1) * mid), slice(i * group, i * group + ch)
            same = np.testing.assert_array_equal
            same(arrays[E.SPARSE_HIDDEN_WEIGHT][hidden], head.conv.weight.detach().numpy())
            same(arrays[E.SPARSE_HIDDEN_BIAS][hidden], head.conv.bias.detach().numpy())
            same(arrays[E.SPARSE_OUT_WEIGHT][out], head.out.weight.detach().numpy()[:, :, 0, 0])
            same(arrays[E.SPARSE_OUT_BIAS][out], head.out.bias.detach().numpy())
            padding = slice(i * group + ch, (i + 1) * group)
            self.assertFalse(arrays[E.SPARSE_OUT_WEIGHT][padding].any(), name)
            self.assertFalse(arrays[E.SPARSE_OUT_BIAS][padding].any(), name)

    def test_sparse_formula_reproduces_torch_heads_at_every_cell(self):
        # The formula from the stored initializers on the front graph's cv2
        # features, at all 16 x 16 cells (corners and borders included), against
        # the unfused torch heads on the same input.
        inputs = M.example_inputs(64, generator=torch.Generator().manual_seed(5))
        with torch.no_grad():
            ref = dict(zip(M.HEADS, (t.numpy()[0] for t in M.ExportWrapper(self.net).eval()(*inputs))))
        feeds = {n: t.numpy() for n, t in zip(M.INPUT_NAMES, inputs)}
        features = E.cv2_forward(self.front_path, feeds, ["features"], threads=1)[0]["features"][0]
        arrays = E.read_sparse_heads(self.front_path)
        heads = {n: M.HEADS[n] for n in SPARSE_HEADS}
        cells = [(y, x) for y in range(16) for x in range(16)]
        worst = {n: 0.0 for n in heads}
        border_edge_padding = 0.0
        for y, x in cells:
            got = sparse_heads_by_loops(arrays, features, y, x, heads)
            for n in heads:
                worst[n] = max(worst[n], float(np.abs(got[n] - ref[n][:, y, x]).max()))
            if y in (0, 15) or x in (0, 15):
                edge = sparse_heads_by_loops(arrays, features, y, x, heads, padding="edge")
                border_edge_padding = max(border_edge_padding,
                                          max(float(np.abs(edge[n] - ref[n][:, y, x]).max()) for n in heads))
        for n in heads:
            self.assertLess(worst[n], 1e-4, n)
        # The border cells do test the padding: another padding is far off there.
        self.assertGreater(border_edge_padding, 1e-3)
        # The export's vectorised formula (its parity check) agrees with the loops.
        vectorised = E.sparse_heads_at(arrays, features, cells, heads)
        ys, xs = (np.array(v) for v in zip(*cells))
        for n in heads:
            self.assertLess(float(np.abs(vectorised[n] - ref[n][:, ys, xs].T).max()), 1e-4, n)

    def test_description_yaml_names_the_front_graph(self):
        fs = cv2.FileStorage(os.path.join(self.tmp.name, "tiny_test.yaml"), cv2.FILE_STORAGE_READ)
        self.assertEqual(fs.getNode("front_model").string(), "tiny_test_front.onnx")
        self.assertTrue(os.path.isfile(os.path.join(self.tmp.name, fs.getNode("front_model").string())))
        sparse = fs.getNode("sparse_heads")
        self.assertTrue(sparse.isSeq())
        self.assertEqual([sparse.at(i).string() for i in range(sparse.size())], SPARSE_HEADS)

    def test_description_yaml_says_canonical_corner_labels(self):
        # Canonical labels are written; the renderer's (the default) leave the key out.
        for labels, expected in (("canonical", "canonical"), ("as-rendered", None)):
            path = os.path.join(self.tmp.name, f"labels_{labels}.yaml")
            with open(path, "w") as f:
                f.write(E.description_yaml("x", "box", 64, M.HEADS, corner_labels=labels))
            fs = cv2.FileStorage(path, cv2.FILE_STORAGE_READ)  # kept: a node needs its storage
            node = fs.getNode("corner_labels")
            self.assertEqual(None if node.empty() else node.string(), expected)

    def test_description_yaml_carries_tuned_tracker_constants(self):
        # What models/box.yaml carries, written by the export instead of by hand,
        # and read back as the C++ loader reads it (cv::FileStorage).
        constants = E.parse_tracker_constants(["process_noise_px2=0.32", "output_min_score=0.6",
                                               "confidence_a=6", "confidence_b=2",
                                               "confidence_weights=0.5,-2.5,-1.25,-1,-7.5"])
        path = os.path.join(self.tmp.name, "tuned.yaml")
        with open(path, "w") as f:
            f.write(E.description_yaml("x", "box", 64, M.HEADS, tracker_constants=constants,
                                       provenance="run r, step 7"))
        with open(path) as f:
            self.assertIn("export: run r, step 7.", f.readline() + f.readline() + f.readline())
        fs = cv2.FileStorage(path, cv2.FILE_STORAGE_READ)
        self.assertAlmostEqual(fs.getNode("process_noise_px2").real(), 0.32)
        self.assertAlmostEqual(fs.getNode("output_min_score").real(), 0.6)
        self.assertAlmostEqual(fs.getNode("confidence_a").real(), 6.0)
        self.assertAlmostEqual(fs.getNode("confidence_b").real(), 2.0)
        weights = fs.getNode("confidence_weights")
        self.assertEqual([weights.at(i).real() for i in range(weights.size())], [0.5, -2.5, -1.25, -1.0, -7.5])
        self.assertTrue(fs.getNode("pnp_min_confidence").empty())
        # Without constants the keys are left out (the tracker's defaults apply).
        self.assertNotIn("process_noise_px2", E.description_yaml("x", "box", 64, M.HEADS))

    def test_tracker_constants_are_the_ones_the_cpp_loader_reads(self):
        # kTunedConstants in model_description.cpp: the keys a description may tune.
        source = os.path.join(os.path.dirname(__file__), "..", "..", "src", "core", "model_description.cpp")
        with open(source) as f:
            text = f.read()
        table = text[text.index("kTunedConstants[] = {"):]
        table = table[:table.index("};")]
        self.assertEqual(tuple(re.findall(r'\{"(\w+)", &ModelDescription::', table)), E.TRACKER_CONSTANTS)
        self.assertIn('"%s"' % E.CONFIDENCE_WEIGHTS, text)

    def test_tracker_constants_are_checked_before_anything_is_written(self):
        for bad, message in ((["process_noise=0.3"], "unknown"), (["output_min_score=high"], "not a number"),
                             (["confidence_a=6"], "together"), (["process_noise_px2"], "KEY=VALUE"),
                             (["confidence_weights=1,2,3"], "five"), (["process_noise_px2=0.1,0.2"], "one number"),
                             (["output_min_score=nan"], "finite"),
                             (["output_min_score=0.5", "output_min_score=0.6"], "twice")):
            with self.assertRaises(ValueError) as raised:
                E.parse_tracker_constants(bad)
            self.assertIn(message, str(raised.exception), bad)
        self.assertEqual(E.parse_tracker_constants([]), {})
        # The command line refuses them before loading the checkpoint.
        with self.assertRaises(SystemExit):
            E.main(["--checkpoint", "missing.pt", "--tracker", "confidence_b=2"])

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
            self.assertIn("sparse:hps", diffs)  # the front graph's parity, in the max above
            front, _ = E.cv2_forward(os.path.join(d, "wide_front.onnx"), feeds, FRONT_OUTPUTS, threads=1)
            self.assertEqual(front["hm_hp"].shape, (1, 8, 8, 16))
            self.assertEqual(front["features"].shape, (1, 32, 8, 16))
            fs = cv2.FileStorage(os.path.join(d, "wide.yaml"), cv2.FILE_STORAGE_READ)
            self.assertTrue(fs.getNode("input_size").empty())
            self.assertEqual(int(fs.getNode("input_width").real()), 64)
            self.assertEqual(int(fs.getNode("input_height").real()), 32)
            self.assertEqual(fs.getNode("front_model").string(), "wide_front.onnx")


if __name__ == "__main__":
    unittest.main()
