"""A 20-step training run on a tiny synthetic sequence: the loss goes down, and
a second call resumes from the checkpoint."""
import io
import os
import sys
import tempfile
import unittest
from contextlib import redirect_stderr, redirect_stdout

import cv2
import numpy as np
import torch

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from centerpose_track_training import synthetic as S  # noqa: E402
from centerpose_track_training import train as TR  # noqa: E402

torch.set_num_threads(1)


class TrainSmokeTest(unittest.TestCase):
    def test_loss_decreases_and_run_resumes(self):
        with tempfile.TemporaryDirectory() as d:
            S.write_dataset(os.path.join(d, "data"), sequences=1, frames=4, width=96, height=72, seed=2)
            args = ["--data", os.path.join(d, "data"), "--out", os.path.join(d, "run"), "--backbone", "tiny",
                    "--input-size", "64", "--batch-size", "4", "--steps", "20", "--lr", "2e-3", "--warmup", "1",
                    "--lr-drops", "--threads", "1", "--workers", "0", "--checkpoint-every", "10", "--no-augment",
                    "--no-export"]
            rc, _ = TR.train(TR.parse_args(args))
            self.assertEqual(rc, 0)
            ckpt = torch.load(os.path.join(d, "run", "last.pt"))
            losses = np.array([h["total"] for h in TR.unpack_history(ckpt["history"])])
            self.assertEqual(len(losses), 20)
            self.assertLess(losses[-5:].mean(), 0.8 * losses[:5].mean())
            self.assertTrue(os.path.isfile(os.path.join(d, "run", "losses.png")))
            args[args.index("--steps") + 1] = "23"
            rc, _ = TR.train(TR.parse_args(args))
            ckpt = torch.load(os.path.join(d, "run", "last.pt"))
            self.assertEqual(ckpt["step"], 23)
            history = TR.unpack_history(ckpt["history"])
            self.assertEqual([h["step"] for h in history], list(range(1, 24)))
            self.assertEqual(set(history[-1]["terms"]), set(history[0]["terms"]))

    def test_own_priors_go_into_the_steps_when_asked(self):
        calls = []
        real = TR.replace_with_own_priors

        def counting(net, batch, prob, rng, *rest):
            calls.append(prob)
            changed = real(net, batch, prob, rng, *rest)
            calls.append(changed)
            return changed
        with tempfile.TemporaryDirectory() as d:
            S.write_dataset(os.path.join(d, "data"), sequences=1, frames=4, width=96, height=72, seed=2)
            args = ["--data", os.path.join(d, "data"), "--out", os.path.join(d, "run"), "--backbone", "tiny",
                    "--input-size", "64", "--batch-size", "4", "--steps", "3", "--threads", "1", "--workers", "0",
                    "--no-augment", "--no-export", "--empty-prior-prob", "0"]
            TR.replace_with_own_priors = counting
            try:
                with redirect_stderr(io.StringIO()), redirect_stdout(io.StringIO()):
                    self.assertEqual(TR.train(TR.parse_args(args))[0], 0)
                    self.assertEqual(calls, [])  # off by default
                    args[args.index("--steps") + 1] = "6"
                    self.assertEqual(TR.train(TR.parse_args(args + ["--own-prior-prob", "1"]))[0], 0)
            finally:
                TR.replace_with_own_priors = real
        self.assertEqual(calls[0::2], [1.0] * 3)
        # Every sample with a prior is chosen at 1 (the simulated prior's false
        # negatives leave a few with none, which keep their zeros).
        self.assertTrue(all(1 <= n <= 4 for n in calls[1::2]), calls)
        self.assertGreater(sum(calls[1::2]), 8)

    def test_history_packs_into_columns_and_back(self):
        history = [dict(step=1, total=2.5, terms={"hm": 1.5}, grad_norm=3.0, lr=5e-4, time=1.7e9 + 0.25),
                   dict(step=2, total=2.0, terms={"hm": 1.0, "scale_l1": 0.5}, grad_norm=2.0, lr=5e-5,
                        time=1.7e9 + 0.75)]
        back = TR.unpack_history(TR.pack_history(history))
        self.assertEqual([h["step"] for h in back], [1, 2])
        self.assertEqual(back[0]["terms"], {"hm": 1.5})  # a term added later is absent, not NaN
        self.assertEqual(back[1]["terms"], {"hm": 1.0, "scale_l1": 0.5})
        self.assertAlmostEqual(back[1]["lr"], 5e-5, places=9)
        self.assertEqual(back[1]["time"], 1.7e9 + 0.75)  # seconds need float64
        self.assertIs(TR.unpack_history(history), history)  # older checkpoints hold the list

    def test_missing_data_is_rendered_with_the_renderer_cli(self):
        with tempfile.TemporaryDirectory() as d:
            fake = os.path.join(d, "render_sequences")
            log = os.path.join(d, "argv.txt")
            pkg = os.path.join(os.path.dirname(__file__), "..")
            with open(fake, "w") as f:  # stands in for the C++ binary: same flags
                f.write(f"""#!{sys.executable}
import argparse, sys
sys.path.insert(0, {pkg!r})
open({log!r}, "a").write(" ".join(sys.argv[1:]) + "\\n")
p = argparse.ArgumentParser()
for k in ("output", "sequences", "frames", "width", "height", "seed", "objects", "jpeg-quality"):
    p.add_argument("--" + k)
p.add_argument("--jpeg", action="store_true")
p.add_argument("--quiet", action="store_true")
a = p.parse_args()
from centerpose_track_training import synthetic
synthetic.write_dataset(a.output, int(a.sequences), int(a.frames), int(a.width), int(a.height), int(a.seed))
""")
            os.chmod(fake, 0o755)
            data = os.path.join(d, "data")
            a = TR.parse_args(["--data", data, "--renderer", fake, "--render-sequences", "3", "--render-frames", "3",
                               "--render-width", "64", "--render-height", "48", "--render-seed", "9",
                               "--render-processes", "2"])
            TR.ensure_data(a)
            # Two processes on seeds 9 (1 sequence) and 10 (2), renamed by global index.
            self.assertEqual([os.path.basename(p) for p in TR.list_sequences(data)],
                             ["seq_00000", "seq_00001", "seq_00002"])
            self.assertFalse(os.path.exists(data + ".partial"))
            common = "--frames 3 --width 64 --height 48"
            with open(log) as f:
                calls = sorted(f.read().splitlines())
            self.assertEqual(calls, [
                f"--output {data}.partial/part0 --sequences 1 {common} --seed 9 --objects 2 --quiet --jpeg --jpeg-quality 92",
                f"--output {data}.partial/part1 --sequences 2 {common} --seed 10 --objects 2 --quiet --jpeg --jpeg-quality 92"])

    def test_photos_reach_the_renderer_and_extra_data_is_mixed_in(self):
        a = TR.parse_args(["--render-photos", "data/photos", "--extra-data", "x", "y"])
        self.assertEqual(a.render_photos, "data/photos")
        self.assertEqual(a.extra_data, ["x", "y"])
        with tempfile.TemporaryDirectory() as d:
            fake = os.path.join(d, "render_sequences")
            log = os.path.join(d, "argv.txt")
            with open(fake, "w") as f:  # records its flags, renders nothing
                f.write(f"#!{sys.executable}\nimport sys\nopen({log!r}, 'a').write(' '.join(sys.argv[1:]))\n")
            os.chmod(fake, 0o755)
            a = TR.parse_args(["--data", os.path.join(d, "data"), "--renderer", fake, "--render-sequences", "1",
                               "--render-processes", "1", "--render-photos", "data/photos"])
            os.makedirs(os.path.join(d, "data.partial", "part0"))
            TR.ensure_data(a)
            with open(log) as f:
                self.assertTrue(f.read().endswith("--photos data/photos"))


def tiny_run_args(d):
    """Writes a 4-frame sequence under d and returns the arguments of a tiny
    run on it (no export); add --out and --steps."""
    S.write_dataset(os.path.join(d, "data"), sequences=1, frames=4, width=96, height=72, seed=2)
    return ["--data", os.path.join(d, "data"), "--backbone", "tiny", "--input-size", "64",
            "--batch-size", "2", "--lr", "1e-3", "--warmup", "1", "--lr-drops", "--threads", "1",
            "--workers", "0", "--no-augment", "--no-export"]


class ReinitHeadsTest(unittest.TestCase):
    def test_reinit_heads_on_a_resume_from_another_run_only(self):
        with tempfile.TemporaryDirectory() as d:
            base = tiny_run_args(d)
            TR.train(TR.parse_args(base + ["--out", os.path.join(d, "a"), "--steps", "3"]))
            first = torch.load(os.path.join(d, "a", "last.pt"))["model"]
            # Zero steps past the checkpoint: what is saved is what was loaded (and reset).
            args = base + ["--out", os.path.join(d, "b"), "--steps", "3", "--resume-from",
                           os.path.join(d, "a", "last.pt"), "--reinit-heads", "tracking_hp"]
            TR.train(TR.parse_args(args))
            second = torch.load(os.path.join(d, "b", "last.pt"))["model"]
            self.assertFalse(torch.equal(first["heads.tracking_hp.conv.weight"],
                                         second["heads.tracking_hp.conv.weight"]))
            self.assertEqual(float(second["heads.tracking_hp.out.bias"].abs().max()), 0.0)
            self.assertTrue(torch.equal(first["heads.hps.conv.weight"], second["heads.hps.conv.weight"]))
            # Resuming its own checkpoint keeps the head it trained.
            TR.train(TR.parse_args(args))
            third = torch.load(os.path.join(d, "b", "last.pt"))["model"]
            self.assertTrue(torch.equal(second["heads.tracking_hp.conv.weight"],
                                        third["heads.tracking_hp.conv.weight"]))
        with self.assertRaises(SystemExit):
            TR.parse_args(["--reinit-heads", "tracking_hpx"])


class WeightsOnlyResumeTest(unittest.TestCase):
    def test_a_run_resumes_from_weights_without_optimizer_state(self):
        # What from_onnx.py writes: weights, step and arguments, no Adam state.
        with tempfile.TemporaryDirectory() as d:
            base = tiny_run_args(d)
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


class WeightAverageTest(unittest.TestCase):
    def test_the_average_ramps_its_decay_and_follows_the_weights(self):
        net = torch.nn.Linear(2, 1)
        with torch.no_grad():
            net.weight.fill_(0.0)
        average = TR.WeightAverage(net, decay=0.9)
        with torch.no_grad():
            net.weight.fill_(1.0)
        average.update(net)  # decay min(0.9, 2 / 11): mostly the new weights
        self.assertAlmostEqual(float(average.state["weight"][0, 0]), 1.0 - 2.0 / 11.0, places=6)
        for _ in range(200):
            average.update(net)
        self.assertAlmostEqual(float(average.state["weight"][0, 0]), 1.0, places=6)
        with torch.no_grad():
            net.weight.fill_(2.0)
        average.update(net)  # now at the full decay
        self.assertAlmostEqual(float(average.state["weight"][0, 0]), 1.1, places=5)
        copy = average.averaged(net)
        self.assertAlmostEqual(float(copy.weight[0, 0]), 1.1, places=5)
        self.assertAlmostEqual(float(net.weight[0, 0]), 2.0)  # the network itself untouched

    def test_the_average_is_saved_resumed_and_exported(self):
        with tempfile.TemporaryDirectory() as d:
            base = [x for x in tiny_run_args(d) if x != "--no-export"] + ["--ema-decay", "0.99"]
            run = os.path.join(d, "run")
            out = os.path.join(d, "export")
            with redirect_stdout(io.StringIO()), redirect_stderr(io.StringIO()):
                TR.train(TR.parse_args(base + ["--out", run, "--steps", "3", "--no-export"]))
                first = torch.load(os.path.join(run, "last.pt"))
                self.assertEqual(first["ema"]["updates"], 3)
                rc, net = TR.train(TR.parse_args(base + ["--out", run, "--steps", "5", "--name", "tiny_ema",
                                                         "--export-dir", out]))
            self.assertEqual(rc, 0)
            second = torch.load(os.path.join(run, "last.pt"))
            self.assertEqual(second["ema"]["updates"], 5)  # carried on, not restarted
            key = next(k for k, v in second["model"].items() if v.dtype.is_floating_point and v.numel() > 1)
            self.assertFalse(torch.equal(second["ema"]["state"][key], second["model"][key]))
            with open(os.path.join(out, "tiny_ema.yaml")) as f:
                first_comment = next(line for line in f if line.startswith("#"))
            self.assertIn("run tiny_ema, step 5", first_comment)
            self.assertIn("moving average", first_comment)


class ExportAtTheEndTest(unittest.TestCase):
    def test_the_export_says_run_and_step_and_carries_tracker_constants(self):
        with tempfile.TemporaryDirectory() as d:
            args = [x for x in tiny_run_args(d) if x != "--no-export"]
            out = os.path.join(d, "export")
            with redirect_stdout(io.StringIO()), redirect_stderr(io.StringIO()):
                rc, _ = TR.train(TR.parse_args(args + ["--out", os.path.join(d, "run"), "--steps", "2",
                                                       "--name", "tiny_end", "--export-dir", out,
                                                       "--export-tracker", "process_noise_px2=0.5",
                                                       "--export-tracker", "output_min_score=0.7"]))
            self.assertEqual(rc, 0)
            path = os.path.join(out, "tiny_end.yaml")
            with open(path) as f:
                first_comment = next(line for line in f if line.startswith("#"))
            self.assertIn("run tiny_end, step 2", first_comment)  # what from_onnx.py reads back
            fs = cv2.FileStorage(path, cv2.FILE_STORAGE_READ)
            self.assertAlmostEqual(fs.getNode("process_noise_px2").real(), 0.5)
            self.assertAlmostEqual(fs.getNode("output_min_score").real(), 0.7)

    def test_a_bad_tracker_constant_is_refused_before_training(self):
        for bad in ("process_noise=1", "output_min_score", "confidence_a=9"):
            with self.assertRaises(SystemExit), redirect_stderr(io.StringIO()):
                TR.parse_args(["--export-tracker", bad])


class LossWeightArgumentTest(unittest.TestCase):
    def test_learning_rate_warms_up_again_after_an_adam_restart(self):
        a = TR.parse_args(["--lr", "1e-3", "--warmup", "100", "--steps", "1000", "--lr-drops", "0.8"])
        self.assertAlmostEqual(TR.learning_rate(a, 0), 1e-5)
        self.assertAlmostEqual(TR.learning_rate(a, 500), 1e-3)
        # Restarted at step 500: the same ramp from there, and the drops where they were.
        self.assertAlmostEqual(TR.learning_rate(a, 500, warmup_from=500), 1e-5)
        self.assertAlmostEqual(TR.learning_rate(a, 549, warmup_from=500), 5e-4)
        self.assertAlmostEqual(TR.learning_rate(a, 700, warmup_from=500), 1e-3)
        self.assertAlmostEqual(TR.learning_rate(a, 850, warmup_from=500), 1e-4)

    def test_overrides_are_parsed_and_checked(self):
        a = TR.parse_args(["--loss-weight", "scale_l1=4", "hps=0.5"])
        self.assertEqual(a.loss_weights, {"scale_l1": 4.0, "hps": 0.5})
        self.assertEqual(TR.parse_args([]).loss_weights, {})
        for bad in ("scale_l2=1", "scale_l1", "scale_l1=x"):
            with self.assertRaises(SystemExit):
                TR.parse_args(["--loss-weight", bad])
        self.assertEqual(TR.parse_args(["--kld-b", "scale=0.001"]).kld_b, {"scale": 0.001})
        for bad in ("hm=0.1", "scale=0", "scale=-1"):
            with self.assertRaises(SystemExit):
                TR.parse_args(["--kld-b", bad])


if __name__ == "__main__":
    unittest.main()
