"""One-command training of the CenterPoseTrack network from scratch (SPEC section 6):
renders synthetic sequences if the data folder is missing, trains with Adam and
gradient-norm clipping, checkpoints / resumes, plots the losses, exports ONNX."""
import argparse
import copy
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import torch
from torch.utils.data import DataLoader

from . import export as E
from . import losses as L
from . import model as M
from .data import LABELS, SequenceDataset, list_sequences
from .negatives import PhotoCollage
from .own_prior import replace_with_own_priors
from .prior_noise import PriorNoiseParams

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--data", default=os.path.join(REPO, "data", "train"), help="folder of sequence folders")
    p.add_argument("--extra-data", nargs="*", default=[],
                   help="more folders of sequence folders mixed into the training set (not rendered here: e.g. "
                        "today's renders beside domain-randomised ones)")
    p.add_argument("--out", default=None, help="run folder (default: training/runs/<name>)")
    p.add_argument("--name", default="centerpose_track_box_tiny256", help="run and model name")
    p.add_argument("--category", default="box")
    p.add_argument("--backbone", default="tiny", choices=M.BACKBONES,
                   help="tiny / small / base: from scratch; movenet: pretrained MoveNet encoder + neck")
    p.add_argument("--input-size", type=int, default=256, help="network input width (and height), px")
    p.add_argument("--input-height", type=int, default=None,
                   help="network input height, px, when it differs from the width (256 x 192: a 4:3 frame fills "
                        "it with no letterbox rows)")
    p.add_argument("--steps", type=int, default=16000)
    p.add_argument("--resume-from", default=None,
                   help="checkpoint to start from when the run folder has none (default: from scratch)")
    p.add_argument("--batch-size", type=int, default=8)
    p.add_argument("--lr", type=float, default=5e-4, help="Adam learning rate after warm-up")
    p.add_argument("--backbone-lr-scale", type=float, default=1.0,
                   help="learning rate factor of a pretrained backbone's layers (movenet: encoder and neck, "
                        "not the stem, whose new input channels start at zero); below 1 keeps them near their "
                        "real-image values")
    p.add_argument("--backbone-lr-blocks", type=int, default=None, metavar="K",
                   help="with --backbone-lr-scale: only the encoder's first K blocks at the reduced rate, the "
                        "later blocks and the neck at the full rate (default: the whole encoder and neck)")
    p.add_argument("--reinit-heads", nargs="*", default=[], metavar="HEAD",
                   help="heads given fresh weights (and fresh Adam moments) when the run starts from --resume-from, "
                        "e.g. one whose hidden ReLUs all died (corner_check reports them); not on resuming its own "
                        "checkpoint")
    p.add_argument("--warmup", type=int, default=200, help="linear warm-up steps")
    p.add_argument("--lr-drops", type=float, nargs="*", default=[0.6, 0.85],
                   help="fractions of --steps where the rate drops 10x")
    p.add_argument("--clip-grad", type=float, default=100.0)
    p.add_argument("--ema-decay", type=float, default=0.0,
                   help="keep an exponential moving average of the weights with this decay per step (e.g. 0.999) "
                        "and export it instead of the last step's weights (0: off). Batches of 8 leave the "
                        "weights noisy from step to step; their average sits nearer the minimum")
    p.add_argument("--loss-weight", nargs="*", default=[], metavar="TERM=W",
                   help=f"override loss weights (terms: {', '.join(L.DEFAULT_WEIGHTS)})")
    p.add_argument("--kld-b", nargs="*", default=[], metavar="TERM=B", dest="kld_b_terms",
                   help=f"KLD+ label uncertainty b of hps or scale (default {L.KLD_BETA2})")
    p.add_argument("--threads", type=int, default=2, help="torch intra-op threads")
    p.add_argument("--workers", type=int, default=1, help="data loader processes")
    p.add_argument("--checkpoint-every", type=int, default=100)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--no-augment", action="store_true")
    p.add_argument("--wide-prob", type=float, default=0.0,
                   help="share of samples cut to a wide band (aspect 1.5-1.9) of their 4:3 frame, so that a "
                        "16:9 camera's letterbox is seen in training (default 0: off)")
    p.add_argument("--negative-photos", nargs="*", default=[], metavar="DIR",
                   help="folders of real photographs (e.g. data/photos/scene data/photos/object) for negative "
                        "samples: collages with no box (negatives.py)")
    p.add_argument("--negative-prob", type=float, default=0.0,
                   help="share of samples replaced by a real-photo negative (needs --negative-photos)")
    p.add_argument("--labels", choices=LABELS, default=None,
                   help="corner labels of the targets: canonical (y up, front to the camera; training/"
                        "centerpose_track_training/labelling.py) or as-rendered. Default: canonical for a new "
                        "run, and what the run's own checkpoint was trained with when it resumes")
    p.add_argument("--empty-prior-prob", type=float, default=0.35,
                   help="fraction of samples whose prior heatmaps are all zero (frame-by-frame mode)")
    p.add_argument("--prior-shift", type=float, default=0.1,
                   help="std of a whole-object shift of the prior, fraction of the box (0: SPEC 6 noise only)")
    p.add_argument("--prior-scale", type=float, default=0.08,
                   help="std of a whole-object relative scale error of the prior")
    p.add_argument("--prior-flip", type=float, default=0.1,
                   help="probability that an object's prior corners are labelled as if turned 180 deg about up")
    p.add_argument("--own-prior-prob", type=float, default=0.0,
                   help="share of the samples with a prior whose prior is the network's own corners on the "
                        "previous frame (own_prior.py) in place of the simulated one")
    p.add_argument("--prior-quarter-turn", type=float, default=0.0,
                   help="probability that an object's prior corners are labelled a quarter turn about up off "
                        "(either way), as a canonical-label track's prior is once the view has turned")
    p.add_argument("--export-dir", default=os.path.join(REPO, "models"), help="where the ONNX + YAML go at the end")
    p.add_argument("--no-export", action="store_true")
    p.add_argument("--export-tracker", action="append", default=[], metavar="KEY=VALUE",
                   help="a tracker constant tuned for this network, written into the exported description "
                        "(repeatable; export.py --tracker has the keys)")
    # Data generation (only when --data is missing or empty).
    p.add_argument("--renderer", default=None, help="render_sequences binary (default: found in the catkin workspace)")
    # Many short sequences: a scene is what the network must generalise over
    # (120 scenes x 50 frames overfit: held-out corner error 3x the training one),
    # and |k - t| < 3 needs only a few frames per scene.
    p.add_argument("--render-sequences", type=int, default=6000)
    p.add_argument("--render-frames", type=int, default=8)
    p.add_argument("--render-width", type=int, default=320)
    p.add_argument("--render-height", type=int, default=240)
    p.add_argument("--render-objects", type=int, default=2)
    p.add_argument("--render-seed", type=int, default=1000, help="sequence i uses seed S + i")
    p.add_argument("--render-jpeg-quality", type=int, default=92, help="0: PNG images (~5x the disk)")
    p.add_argument("--render-photos", default="",
                   help="render the data domain-randomised with these photos (render_sequences --photos DIR; "
                        "scripts/photo_assets.sh writes data/photos)")
    p.add_argument("--render-processes", type=int, default=2, help="renderer processes in parallel")
    a = p.parse_args(argv)
    a.loss_weights = parse_term_values(p, "--loss-weight", a.loss_weight, L.DEFAULT_WEIGHTS)
    a.kld_b = parse_term_values(p, "--kld-b", a.kld_b_terms, ("hps", "scale"))
    unknown = [h for h in a.reinit_heads if h not in M.HEADS]
    if unknown:
        p.error(f"--reinit-heads: unknown head(s) {', '.join(unknown)} (heads: {', '.join(M.HEADS)})")
    if any(v <= 0 for v in a.kld_b.values()):
        p.error("--kld-b: b must be positive")
    if a.negative_prob > 0 and not a.negative_photos:
        p.error("--negative-prob needs --negative-photos")
    try:  # refused here, not after hours of training
        a.tracker_constants = E.parse_tracker_constants(a.export_tracker)
    except ValueError as e:
        p.error(f"--export-tracker: {e}")
    return a


def parse_term_values(parser, option, items, terms):
    """["scale_l1=4", ...] -> {"scale_l1": 4.0}; terms outside `terms` are an error."""
    values = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or name not in terms:
            parser.error(f"{option} {item}: expected TERM=VALUE with TERM one of {', '.join(terms)}")
        try:
            values[name] = float(value)
        except ValueError:
            parser.error(f"{option} {item}: {value!r} is not a number")
    return values


def find_renderer(explicit=None):
    """render_sequences in the catkin workspace (CPT_WS or .ws), built if missing."""
    if explicit:
        return explicit
    ws = os.environ.get("CPT_WS", os.path.join(REPO, ".ws"))
    path = os.path.join(ws, "devel", "lib", "centerpose_track", "render_sequences")
    if not os.path.isfile(path):
        print(f"building render_sequences in {ws} ...", flush=True)
        env = dict(os.environ, CPT_WS=ws)
        subprocess.run(["bash", os.path.join(REPO, "scripts", "build.sh"), "render_sequences"], check=True, env=env)
    if not os.path.isfile(path):
        raise FileNotFoundError(f"render_sequences not found at {path}")
    return path


def ensure_data(a):
    if list_sequences(a.data):
        return
    renderer = find_renderer(a.renderer)
    tmp = a.data.rstrip("/") + ".partial"  # renamed when complete, so a kill cannot leave half a data set
    # P renderer processes, each on a contiguous block of seeds; its folders are
    # then renamed to seq_<global index>, so the result equals one single render.
    n, procs = a.render_sequences, max(1, min(a.render_processes, a.render_sequences))
    starts = [n * i // procs for i in range(procs + 1)]
    jobs = []
    for i in range(procs):
        cmd = [renderer, "--output", os.path.join(tmp, f"part{i}"), "--sequences", str(starts[i + 1] - starts[i]),
               "--frames", str(a.render_frames), "--width", str(a.render_width), "--height", str(a.render_height),
               "--seed", str(a.render_seed + starts[i]), "--objects", str(a.render_objects), "--quiet"]
        if a.render_jpeg_quality > 0:
            cmd += ["--jpeg", "--jpeg-quality", str(a.render_jpeg_quality)]
        if a.render_photos:
            cmd += ["--photos", a.render_photos]
        print("rendering training data: " + " ".join(cmd), flush=True)
        jobs.append(subprocess.Popen(cmd))
    if any(j.wait() != 0 for j in jobs):
        raise RuntimeError("render_sequences failed")
    for i in range(procs):
        part = os.path.join(tmp, f"part{i}")
        for j, folder in enumerate(sorted(os.listdir(part))):
            os.replace(os.path.join(part, folder), os.path.join(tmp, f"seq_{starts[i] + j:05d}"))
        os.rmdir(part)
    if os.path.isdir(a.data):
        os.rmdir(a.data)  # exists but holds no sequence
    os.replace(tmp, a.data)


def learning_rate(a, step, warmup_from=0):
    """The rate at a step: linear warm-up over a.warmup steps from warmup_from
    (0, or the step where Adam restarted on a checkpoint: its moments are new,
    and the full rate at once upsets pretrained layers), then 10x per drop."""
    lr = a.lr * min(1.0, (step - warmup_from + 1) / max(1, a.warmup))
    for frac in a.lr_drops:
        if step >= frac * a.steps:
            lr *= 0.1
    return lr


# Per-step fields of a history record besides its loss terms, and their column types.
_HISTORY_FIELDS = {"step": torch.int64, "total": torch.float32, "grad_norm": torch.float32, "lr": torch.float32,
                   "time": torch.float64}


def pack_history(history):
    """The per-step records as tensor columns: 80k steps take ~5 MB in a
    checkpoint instead of ~19 MB of pickled dicts. A term missing at a step (a
    loss term added on resume) is NaN."""
    terms = sorted({k for h in history for k in h["terms"]})
    packed = {k: torch.tensor([h.get(k, float("nan")) for h in history], dtype=t) for k, t in _HISTORY_FIELDS.items()}
    packed["terms"] = {k: torch.tensor([h["terms"].get(k, float("nan")) for h in history], dtype=torch.float32)
                       for k in terms}
    return packed


def unpack_history(packed):
    """pack_history's inverse; a list (checkpoints before the packing) is returned as it is."""
    if isinstance(packed, list):
        return packed
    columns = {k: packed[k].tolist() for k in _HISTORY_FIELDS}
    terms = {k: v.tolist() for k, v in packed["terms"].items()}
    history = []
    for i in range(len(columns["step"])):
        h = {k: columns[k][i] for k in _HISTORY_FIELDS}
        h["terms"] = {k: v[i] for k, v in terms.items() if not np.isnan(v[i])}
        history.append(h)
    return history


def parameter_groups(net, backbone_lr_scale, early_blocks=None):
    """Adam parameter groups: the pretrained layers at backbone_lr_scale of the
    rate (their "lr_scale"), everything else at the full rate. One group when
    the scale is 1 or the network has no pretrained part. early_blocks K: only
    the encoder's first K blocks count as pretrained layers to keep (general
    image features); the later blocks and the neck learn at the full rate."""
    pretrained = []
    if backbone_lr_scale != 1.0 and hasattr(net, "encoder") and hasattr(net, "neck"):
        stem = set(id(q) for q in net.encoder.stem.parameters()) if hasattr(net.encoder, "stem") else set()
        if early_blocks is None:
            kept = list(net.encoder.parameters()) + list(net.neck.parameters())
        else:
            kept = [q for block in net.encoder.blocks[:early_blocks] for q in block.parameters()]
        pretrained = [q for q in kept if id(q) not in stem]
    if not pretrained:
        return [dict(params=list(net.parameters()), lr_scale=1.0)]
    ids = set(id(q) for q in pretrained)
    rest = [q for q in net.parameters() if id(q) not in ids]
    return [dict(params=rest, lr_scale=1.0), dict(params=pretrained, lr_scale=backbone_lr_scale)]


class WeightAverage:
    """An exponential moving average of a network's weights (its state dict's
    floating-point tensors; other tensors are copied). The decay ramps up as
    (1 + n) / (10 + n) over the first updates n, so that the average is not
    held at the weights it began from."""

    def __init__(self, net, decay, state=None, updates=0):
        self.decay = decay
        self.updates = updates
        own = net.state_dict()
        self.state = {k: v.detach().clone() for k, v in own.items()} if state is None else \
            {k: state[k].clone() for k in own}

    def update(self, net):
        self.updates += 1
        d = min(self.decay, (1.0 + self.updates) / (10.0 + self.updates))
        with torch.no_grad():
            for k, v in net.state_dict().items():
                if v.dtype.is_floating_point:
                    self.state[k].mul_(d).add_(v.detach(), alpha=1.0 - d)
                else:
                    self.state[k].copy_(v)

    def checkpoint(self):
        return dict(state=self.state, updates=self.updates, decay=self.decay)

    def averaged(self, net):
        """A copy of net holding the averaged weights."""
        out = copy.deepcopy(net)
        out.load_state_dict(self.state)
        return out


def save_checkpoint(path, net, opt, step, a, history, average=None):
    tmp = path + ".tmp"
    ckpt = dict(model=net.state_dict(), optimizer=opt.state_dict(), step=step, args=vars(a),
                history=pack_history(history))
    if average is not None:
        ckpt["ema"] = average.checkpoint()
    torch.save(ckpt, tmp)
    os.replace(tmp, path)  # atomic: a kill during the save keeps the previous checkpoint


def plot_losses(history, png_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if not history:
        return
    steps = np.array([h["step"] for h in history])
    # Terms added during a run (resumed with a newer loss) are NaN before they exist.
    keys = ["total"] + [k for k in history[-1]["terms"]]
    fig, axes = plt.subplots(3, 4, figsize=(18, 10))
    for ax in axes.ravel()[len(keys):]:
        ax.axis("off")
    for ax, key in zip(axes.ravel(), keys):
        y = np.array([h["total"] if key == "total" else h["terms"].get(key, np.nan) for h in history])
        ax.plot(steps, y, lw=0.5, alpha=0.4)
        win = max(1, len(y) // 50)
        if len(y) >= win:
            ax.plot(steps[win - 1:], np.convolve(y, np.ones(win) / win, mode="valid"), lw=1.5)
        ax.set_title(key)
        ax.set_xlabel("step")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(png_path, dpi=80)
    plt.close(fig)


def batches(loader, dataset, start_epoch):
    epoch = start_epoch
    while True:
        dataset.epoch = epoch  # reseeds the augmentation / prior noise of this pass
        for b in loader:
            yield b
        epoch += 1


def run_labels(requested, own_checkpoint):
    """The corner labels a run trains with: the requested ones; else those its own
    checkpoint was trained with (a run saved before the option: as-rendered), so
    that a resumed run does not change its targets; else canonical."""
    if requested:
        return requested
    if os.path.isfile(own_checkpoint):
        return torch.load(own_checkpoint, map_location="cpu").get("args", {}).get("labels", "as-rendered")
    return "canonical"


def train(a):
    torch.set_num_threads(a.threads)
    torch.manual_seed(a.seed)
    out = a.out or os.path.join(REPO, "training", "runs", a.name)
    os.makedirs(out, exist_ok=True)
    ckpt_path = os.path.join(out, "last.pt")
    ensure_data(a)
    input_px = (a.input_size, a.input_height or a.input_size)  # width, height
    for extra in a.extra_data:
        if not list_sequences(extra):
            raise FileNotFoundError(f"--extra-data {extra}: no sequence folders (annotation.json) there")
    a.labels = run_labels(a.labels, ckpt_path)
    negatives = PhotoCollage(a.negative_photos) if a.negative_prob > 0 else None
    dataset = SequenceDataset([a.data] + list(a.extra_data), input_px, augment=not a.no_augment, seed=a.seed,
                              empty_prior_prob=a.empty_prior_prob, wide_prob=a.wide_prob, labels=a.labels,
                              negatives=negatives, negative_prob=a.negative_prob,
                              prior=PriorNoiseParams(object_shift_sigma_box=a.prior_shift,
                                                     object_scale_sigma=a.prior_scale,
                                                     object_flip_prob=a.prior_flip,
                                                     object_quarter_turn_prob=a.prior_quarter_turn))
    loader = DataLoader(dataset, batch_size=a.batch_size, shuffle=True, num_workers=a.workers, drop_last=True,
                        generator=torch.Generator().manual_seed(a.seed))
    if len(loader) == 0:
        raise ValueError(f"{len(dataset)} samples: fewer than one batch of {a.batch_size}")
    start_from = ckpt_path if os.path.isfile(ckpt_path) else a.resume_from
    # Pretrained weights only for a fresh run: a checkpoint replaces them.
    net = M.build_network(a.backbone, num_categories=len(dataset.categories), pretrained=not start_from)
    opt = torch.optim.Adam(parameter_groups(net, a.backbone_lr_scale, a.backbone_lr_blocks), lr=a.lr)
    step, history = 0, []
    restarted = False
    a.warmup_from = 0
    if start_from:
        # The run's own checkpoint first; else --resume-from (e.g. the committed
        # checkpoint of the shipped model, so a later session continues it).
        ckpt = torch.load(start_from, map_location="cpu")
        net.load_state_dict(ckpt["model"])
        try:
            if "optimizer" not in ckpt:  # weights only (from_onnx.py): nothing to carry on
                raise ValueError("no optimizer state")
            opt.load_state_dict(ckpt["optimizer"])
        except ValueError:
            # Another grouping (--backbone-lr-scale changed, or a checkpoint of
            # another run), or none: the weights carry on, Adam's moments start afresh.
            print("optimizer state of %s missing or not fitting these parameter groups: Adam restarts, with a warm-up"
                  % start_from)
            restarted = True
        step, history = ckpt["step"], unpack_history(ckpt.get("history") or [])
        # A warm-up begun at a restart carries on when this run resumes its own checkpoint.
        a.warmup_from = step if restarted else int(ckpt.get("args", {}).get("warmup_from", 0))
        print(f"resumed from {start_from} at step {step}", flush=True)
        if start_from != ckpt_path:
            for name in a.reinit_heads:
                net.heads[name].reset()
                for param in net.heads[name].parameters():
                    opt.state.pop(param, None)
                print(f"head {name}: fresh weights", flush=True)
    # The weight average carries on from the run's own checkpoint; a run begun
    # from another one's starts its average at the weights it loaded.
    average = None
    if a.ema_decay > 0:
        saved = ckpt.get("ema") if start_from == ckpt_path else None
        average = WeightAverage(net, a.ema_decay, saved["state"], saved["updates"]) if saved else \
            WeightAverage(net, a.ema_decay)
    print(f"{len(dataset)} samples in {len(dataset.sequences)} sequences, {M.count_parameters(net) / 1e6:.2f} M "
          f"parameters, input {input_px[0]}x{input_px[1]}, batch {a.batch_size}, {a.steps} steps -> {out}", flush=True)

    stop = {"signal": None}

    def on_signal(signum, frame):
        stop["signal"] = signum  # finish the step, then checkpoint and leave
    old_handlers = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}

    from tqdm import tqdm
    net.train()
    it = batches(loader, dataset, step // len(loader))
    bar = tqdm(total=a.steps, initial=step, dynamic_ncols=True, mininterval=2.0)
    try:
        while step < a.steps and stop["signal"] is None:
            try:
                batch = next(it)
            except Exception:
                if stop["signal"] is not None:
                    break  # the loader's workers saw the same signal
                raise
            for g in opt.param_groups:
                g["lr"] = learning_rate(a, step, a.warmup_from) * g.get("lr_scale", 1.0)
            if a.own_prior_prob > 0:
                # Seeded by the step: a resumed run draws the same choices.
                replace_with_own_priors(net, batch, a.own_prior_prob, np.random.default_rng([a.seed, 7, step]))
            outputs = net(batch["image"], batch["pre_img"], batch["pre_hm"], batch["pre_hm_hp"])
            total, terms = L.centerpose_track_loss(outputs, batch, a.loss_weights, a.kld_b)
            opt.zero_grad()
            total.backward()
            grad_norm = torch.nn.utils.clip_grad_norm_(net.parameters(), a.clip_grad)
            opt.step()
            if average is not None:
                average.update(net)
            step += 1
            history.append(dict(step=step, total=float(total.detach()), terms=terms, grad_norm=float(grad_norm),
                                lr=opt.param_groups[0]["lr"], time=time.time()))
            bar.update(1)
            bar.set_postfix(loss=f"{history[-1]['total']:.3f}", hm=f"{terms['hm']:.3f}", hps=f"{terms['hps']:.3f}")
            if step % a.checkpoint_every == 0:
                save_checkpoint(ckpt_path, net, opt, step, a, history, average)
                plot_losses(history, os.path.join(out, "losses.png"))
    finally:
        bar.close()
        save_checkpoint(ckpt_path, net, opt, step, a, history, average)
        plot_losses(history, os.path.join(out, "losses.png"))
        with open(os.path.join(out, "history.json"), "w") as f:
            json.dump(history, f)
        for s, h in old_handlers.items():
            signal.signal(s, h)
    if stop["signal"] is not None:
        print(f"stopped by signal {stop['signal']} at step {step}; checkpoint {ckpt_path} (rerun to resume)",
              flush=True)
        return 128 + stop["signal"], net
    if not a.no_export:
        exported = average.averaged(net) if average is not None else net
        provenance = f"run {a.name}, step {step}"
        if average is not None:
            provenance += f" ({E.moving_average_note(a.ema_decay)})"
        diffs = E.export_model(exported.eval(), a.export_dir, a.name, a.category, input_px, threads=a.threads,
                               corner_labels=a.labels, tracker_constants=a.tracker_constants,
                               provenance=provenance)
        if max(diffs.values()) > 1e-4:
            print("WARNING: torch vs cv2.dnn parity above 1e-4 of max(1, |value|)", flush=True)
            return 1, net
        print(f"exported {os.path.join(a.export_dir, a.name)}.onnx / .yaml", flush=True)
    return 0, net


def main(argv=None):
    rc, _ = train(parse_args(argv))
    sys.exit(rc)


if __name__ == "__main__":
    main()
