"""average.py: the mean of checkpoints' weights, and export.py writing it (and a
run's moving average) with a first line that says what the weights are."""
import io
import os
import sys
import tempfile
import unittest
from contextlib import redirect_stdout

import torch

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from centerpose_track_training import average as A  # noqa: E402
from centerpose_track_training import export as E  # noqa: E402
from centerpose_track_training import model as M  # noqa: E402

torch.set_num_threads(1)


def tiny_checkpoint(path, seed, step, name="tiny_run", **extra):
    torch.manual_seed(seed)
    net = M.build_network("tiny", pretrained=False)
    args = dict(backbone="tiny", name=name, input_size=64, category="box", labels="canonical")
    torch.save(dict(model=net.state_dict(), args=args, step=step, **extra), path)
    return net.state_dict()


class AverageTest(unittest.TestCase):
    def test_the_mean_of_two_checkpoints_is_exported_with_a_note_naming_both(self):
        with tempfile.TemporaryDirectory() as d:
            a = tiny_checkpoint(os.path.join(d, "a.pt"), 1, 100, name="run_a")
            b = tiny_checkpoint(os.path.join(d, "b.pt"), 2, 200, name="run_b")
            out = os.path.join(d, "mean.pt")
            with redirect_stdout(io.StringIO()):
                A.main(["--inputs", os.path.join(d, "a.pt"), os.path.join(d, "b.pt"), "--out", out])
            mean = torch.load(out)
            self.assertEqual(mean["step"], 200)
            self.assertEqual(mean["args"]["name"], "run_b")
            self.assertNotIn("optimizer", mean)
            key = next(k for k, v in b.items() if v.dtype.is_floating_point and v.numel() > 1)
            self.assertTrue(torch.allclose(mean["model"][key], 0.5 * (a[key] + b[key])))
            counter = next((k for k, v in b.items() if not v.dtype.is_floating_point), None)
            if counter:  # batch norm's counters: the last input's
                self.assertTrue(torch.equal(mean["model"][counter], b[counter]))
            with redirect_stdout(io.StringIO()):
                E.main(["--checkpoint", out, "--out-dir", d, "--name", "mean", "--threads", "1", "--no-front"])
            with open(os.path.join(d, "mean.yaml")) as f:
                first = next(line for line in f if line.startswith("#"))
            self.assertIn("run run_b, step 200", first)  # what from_onnx.py reads back
            self.assertIn("the mean of run_a step 100, run_b step 200", first)

    def test_different_networks_are_refused(self):
        b = M.build_network("tiny", pretrained=False).state_dict()
        a = dict(b)
        key = next(iter(a))
        a[key] = torch.zeros(a[key].numel() + 1)
        with self.assertRaises(ValueError):
            A.mean_state([a, b])
        with self.assertRaises(ValueError):
            A.mean_state([{k: v for k, v in b.items() if k != key}, b])

    def test_export_writes_a_runs_moving_average_when_asked(self):
        with tempfile.TemporaryDirectory() as d:
            ema = tiny_checkpoint(os.path.join(d, "other.pt"), 3, 0)
            path = os.path.join(d, "run.pt")
            tiny_checkpoint(path, 4, 300, ema=dict(state=ema, updates=300, decay=0.999))
            net, _, _ = E.load_checkpoint_net(path, "average")
            key = next(k for k, v in ema.items() if v.dtype.is_floating_point and v.numel() > 1)
            self.assertTrue(torch.equal(net.state_dict()[key], ema[key]))
            with redirect_stdout(io.StringIO()):
                E.main(["--checkpoint", path, "--out-dir", d, "--name", "avg", "--threads", "1", "--no-front",
                        "--weights", "average"])
            with open(os.path.join(d, "avg.yaml")) as f:
                first = next(line for line in f if line.startswith("#"))
            self.assertIn("step 300 (weights: moving average, decay 0.999 per step)", first)
            plain = os.path.join(d, "plain.pt")
            tiny_checkpoint(plain, 5, 1)
            with self.assertRaises(SystemExit):
                E.load_checkpoint_net(plain, "average")


if __name__ == "__main__":
    unittest.main()
