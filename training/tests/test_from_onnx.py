"""from_onnx.py: the weights of an exported `movenet` network come back out of
its ONNX graph exactly (heads un-fused), the run, the step and the note on
the weights out of its description; a batch-norm backbone is refused (train.py resuming from such a
weights-only checkpoint: test_train)."""
import os
import sys
import tempfile
import unittest

import torch

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from centerpose_track_training import export as E  # noqa: E402
from centerpose_track_training import from_onnx as F  # noqa: E402
from centerpose_track_training import model as M  # noqa: E402

torch.set_num_threads(1)


def randomised(net, seed=0):
    """Every parameter random, so a head sliced from the wrong rows shows."""
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for p in net.parameters():
            p.copy_(torch.randn(p.shape, generator=g) * 0.05)
    return net.eval()


class RecoverTest(unittest.TestCase):
    def test_movenet_weights_come_back_exactly_with_the_run_and_step(self):
        net = randomised(M.build_network("movenet", pretrained=False))
        with tempfile.TemporaryDirectory() as d:
            E.export_model(net, d, "m", "box", (96, 64), check=False, front=False, corner_labels="canonical",
                           provenance="run r7, step 1234")
            ckpt, diffs = F.recover_checkpoint(os.path.join(d, "m.onnx"), os.path.join(d, "m.yaml"), "movenet")
        self.assertLess(max(diffs.values()), 1e-4)
        original = net.state_dict()
        self.assertEqual(set(ckpt["model"]), set(original))
        for key, tensor in original.items():
            self.assertTrue(torch.equal(ckpt["model"][key], tensor), key)
        self.assertEqual(ckpt["step"], 1234)
        self.assertEqual(ckpt["args"]["name"], "r7")
        self.assertEqual((ckpt["args"]["input_size"], ckpt["args"]["input_height"]), (96, 64))
        self.assertEqual(ckpt["args"]["labels"], "canonical")
        self.assertNotIn("optimizer", ckpt)

    def test_the_note_on_the_weights_comes_back_and_exports_the_same_description(self):
        net = randomised(M.build_network("movenet", pretrained=False), seed=1)
        provenance = "run r9, step 76000 (weights: moving average, decay 0.999 per step)"
        with tempfile.TemporaryDirectory() as d:
            E.export_model(net, d, "m", "box", (96, 64), check=False, front=False, provenance=provenance)
            ckpt, _ = F.recover_checkpoint(os.path.join(d, "m.onnx"), os.path.join(d, "m.yaml"), "movenet")
            self.assertEqual(ckpt["note"], "weights: moving average, decay 0.999 per step")
            self.assertEqual(ckpt["step"], 76000)
            path = os.path.join(d, "r.pt")
            torch.save(ckpt, path)
            E.main(["--checkpoint", path, "--out-dir", os.path.join(d, "again"), "--name", "m", "--no-front"])
            with open(os.path.join(d, "m.yaml")) as f, open(os.path.join(d, "again", "m.yaml")) as g:
                self.assertEqual(f.read(), g.read())
        # Without parentheses after the step there is no note.
        with tempfile.TemporaryDirectory() as d:
            E.export_model(net, d, "m", "box", (96, 64), check=False, front=False, provenance="run r7, step 12")
            ckpt, _ = F.recover_checkpoint(os.path.join(d, "m.onnx"), os.path.join(d, "m.yaml"), "movenet")
            self.assertNotIn("note", ckpt)

    def test_a_batch_norm_backbone_is_refused_naming_what_is_missing(self):
        net = M.build_network("tiny").eval()
        with tempfile.TemporaryDirectory() as d:
            E.export_model(net, d, "t", "box", 64, check=False, front=False)
            with self.assertRaises(ValueError) as raised:
                F.recover_state_dict(net, F.onnx_initializers(os.path.join(d, "t.onnx")))
            self.assertIn("batch norm", str(raised.exception))
            self.assertIn("missing", str(raised.exception))
            # The command line writes nothing then.
            out = os.path.join(d, "x", "last.pt")
            with self.assertRaises(SystemExit):
                F.main(["--model", os.path.join(d, "t.onnx"), "--backbone", "tiny", "--out", out])
            self.assertFalse(os.path.exists(out))


if __name__ == "__main__":
    unittest.main()
