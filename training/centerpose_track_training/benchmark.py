"""Speed of backbone candidates (README "Model choice"): parameters, MACs counted
by hooks, ms per frame in torch eager and in OpenCV DNN at several input sizes."""
import argparse
import os
import tempfile
import time

import numpy as np
import torch

from . import export as E
from . import model as M


def time_call(fn, repeats):
    fn()  # warm-up (allocations, OpenCV layer setup)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1000.0 * float(np.median(times)), 1000.0 * float(np.min(times))


def benchmark(preset, input_size, threads=2, repeats=10):
    torch.set_num_threads(threads)
    net = M.build_network(preset).eval()
    wrapper = M.ExportWrapper(net).eval()
    inputs = M.example_inputs(input_size)
    with torch.no_grad():
        torch_ms = time_call(lambda: wrapper(*inputs), repeats)
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "m.onnx")
        E.export_onnx(net, path, input_size)
        feeds = {n: t.numpy() for n, t in zip(M.INPUT_NAMES, inputs)}
        _, cvnet = E.cv2_forward(path, feeds, wrapper.names, threads)

        def run():
            for n, v in feeds.items():
                cvnet.setInput(v, n)
            cvnet.forward(wrapper.names)
        cv_ms = time_call(run, repeats)
        # The front graph (heatmaps + features) is what the C++ node runs by
        # default (sparse_heads: true); the other heads then cost next to nothing.
        front_path = os.path.join(d, "m_front.onnx")
        E.export_front_onnx(net, front_path, input_size)
        front_names = E.FrontWrapper(net).names
        _, cvfront = E.cv2_forward(front_path, feeds, front_names, threads)

        def run_front():
            for n, v in feeds.items():
                cvfront.setInput(v, n)
            cvfront.forward(front_names)
        front_ms = time_call(run_front, repeats)
    return dict(preset=preset, input_size=input_size, params_m=M.count_parameters(net) / 1e6,
                gmacs=M.count_macs(net, input_size) / 1e9, torch_ms=torch_ms, cv2_ms=cv_ms, front_ms=front_ms)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--presets", nargs="+", default=["tiny", "small", "base"], choices=M.BACKBONES)
    p.add_argument("--sizes", nargs="+", type=int, default=[192, 256, 320])
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--repeats", type=int, default=10)
    a = p.parse_args(argv)
    print("| backbone | input | heads | params (M) | GMACs | torch ms (median / min) | OpenCV DNN ms (median / min) "
          "| front graph ms (median / min) |")
    print("|---|---|---|---|---|---|---|---|")
    for preset in a.presets:
        for s in a.sizes:
            r = benchmark(preset, s, a.threads, a.repeats)
            print(f"| {preset} | {s} | {s // 4} | {r['params_m']:.2f} | {r['gmacs']:.2f} | "
                  f"{r['torch_ms'][0]:.1f} / {r['torch_ms'][1]:.1f} | {r['cv2_ms'][0]:.1f} / {r['cv2_ms'][1]:.1f} | "
                  f"{r['front_ms'][0]:.1f} / {r['front_ms'][1]:.1f} |",
                  flush=True)


if __name__ == "__main__":
    main()
