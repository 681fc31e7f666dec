"""from_onnx.py: the weights of an exported `movenet` network come back out of
its ONNX graph exactly (heads un-fused), the run and step out of its
description; a batch-norm backbone is refused; and train.py resumes from such a
weights-only checkpoint (Adam restarting)."""
import io
import os
import sys
import tempfile
import unittest
from contextlib import redirect_stdout

import torch

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from centerpose_track_training import export as E  # noqa: E402
from centerpose_track_training import from_onnx as F  # noqa: E402
from centerpose_track_training import model as M  # noqa: E402
from centerpose_track_training import synthetic as S  # noqa: E402
from centerpose_track_training import train as TR  # noqa: E402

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


class WeightsOnlyResumeTest(unittest.TestCase):
    def test_a_run_resumes_from_weights_without_optimizer_state(self):
        with tempfile.TemporaryDirectory() as d:
            S.write_dataset(os.path.join(d, "data"), sequences=1, frames=4, width=96, height=72, seed=2)
            base = ["--data", os.path.join(d, "data"), "--backbone", "tiny", "--input-size", "64",
                    "--batch-size", "2", "--lr", "1e-3", "--warmup", "1", "--lr-drops", "--threads", "1",
                    "--workers", "0", "--no-augment", "--no-export"]
            TR.train(TR.parse_args(base + ["--out", os.path.join(d, "a"), "--steps", "3"]))
            full = torch.load(os.path.join(d, "a", "last.pt"))
            weights_only = os.path.join(d, "weights.pt")
            torch.save(dict(model=full["model"], step=full["step"], args=full["args"], history=[]), weights_only)
            log = io.StringIO()
            with redirect_stdout(log):
                TR.train(TR.parse_args(base + ["--out", os.path.join(d, "b"), "--steps", "5",
                                               "--resume-from", weights_only]))
            self.assertIn("Adam restarts", log.getvalue())
            resumed = torch.load(os.path.join(d, "b", "last.pt"))
            self.assertEqual(resumed["step"], 5)
            self.assertIn("optimizer", resumed)


if __name__ == "__main__":
    unittest.main()
