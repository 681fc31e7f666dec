"""Training samples from annotated sequences (docs/sequence_format.md): frame t
and a previous frame k with |k - t| < 3 (SPEC section 6), the letterbox of
SPEC section 1 with geometry-preserving augmentation, targets and noisy priors."""
import json
import math
import os

import cv2
import numpy as np
import torch
from torch.utils.data import Dataset

from .labelling import canonical_rotation, relabel, up_in_camera
from .prior_noise import PriorNoiseParams, noisy_prior_heatmaps
from .targets import apply_affine, encode_targets, input_width_height, letterbox_affine

MEAN_BGR = np.array([0.408, 0.447, 0.470], np.float32)
STD_BGR = np.array([0.289, 0.274, 0.278], np.float32)
# Horizontal flip: corner (sx, sy, sz) -> (-sx, sy, sz), i.e. 1<->5, 2<->6, 3<->7, 4<->8.
FLIP_KEYPOINTS = np.array([0, 5, 6, 7, 8, 1, 2, 3, 4])


# How the corners of a box are labelled in the targets: "canonical" (labelling.py,
# the image determines it) or "as-rendered" (the renderer's object frame; runs
# before the canonical labels).
LABELS = ("canonical", "as-rendered")


def load_sequence(folder):
    """annotation.json as a dict, plus "folder", "image_width", "image_height" and
    "dimensions" (object id -> [w, h, d] metres)."""
    with open(os.path.join(folder, "annotation.json")) as f:
        seq = json.load(f)
    seq["folder"] = folder
    seq["dimensions"] = {int(o["id"]): o["dimensions_m"] for o in seq.get("objects", [])}
    return seq


def list_sequences(root):
    """Sequence folders directly below root (sorted), or root itself if it is one."""
    if os.path.isfile(os.path.join(root, "annotation.json")):
        return [root]
    if not os.path.isdir(root):
        return []
    return sorted(os.path.join(root, d) for d in os.listdir(root)
                  if os.path.isfile(os.path.join(root, d, "annotation.json")))


def frame_objects(seq, index, categories=None, relabelling=None):
    """Per-object dicts of one frame for targets.encode_targets. relabelling:
    object id -> G (labelling.CUBE_ROTATIONS) to apply, e.g. canonical_labelling's."""
    frame = seq["frames"][index]
    objs = []
    for o in frame.get("objects", []):
        oid = int(o["id"])
        cat = seq.get("category", "")
        keypoints = np.asarray(o["keypoints_px"], np.float64)
        dims = seq["dimensions"].get(oid, [1.0, 1.0, 1.0])
        if relabelling and oid in relabelling:
            keypoints, dims = relabel(keypoints, dims, relabelling[oid])
        objs.append(dict(id=oid, keypoints_px=keypoints,
                         visible_fraction=float(o.get("visible_fraction", 1.0)),
                         dimensions_m=dims,
                         category_index=(categories.index(cat) if categories and cat in categories else 0)))
    return objs


def canonical_labelling(seq, index):
    """object id -> G making each box's labels in frame `index` canonical
    (labelling.py); empty when the frame lacks T_world_camera or a pose."""
    frame = seq["frames"][index]
    if "T_world_camera" not in frame:
        return {}
    up = up_in_camera(frame["T_world_camera"])
    out = {}
    for o in frame.get("objects", []):
        if "T_camera_object" in o:
            T = np.asarray(o["T_camera_object"], np.float64).reshape(4, 4)
            out[int(o["id"])] = canonical_rotation(T[:3, :3], up, T[:3, 3])
    return out


# SPEC section 1 (/255, minus mean, divided by std) per channel and 8-bit value,
# in float32: a table look-up gives the formula's numbers in a tenth of the time
# (the data loader shares the 2 cores with the training step).
_NORMALISE_TABLE = np.stack([(np.arange(256, dtype=np.float32) / 255.0 - np.float32(MEAN_BGR[c]))
                             / np.float32(STD_BGR[c]) for c in range(3)])


def normalise(image_bgr_u8):
    """SPEC section 1 normalisation: uint8 HWC BGR in, CHW float32 out."""
    out = np.empty((3,) + image_bgr_u8.shape[:2], np.float32)
    for c in range(3):
        np.take(_NORMALISE_TABLE[c], image_bgr_u8[:, :, c], out=out[c])
    return out


def crop_band(obj, y0, band_h):
    """An object of a frame cut to rows [y0, y0 + band_h): keypoints shifted, and
    its visible fraction scaled by the share of its corner box left in the band
    (one beyond the band would otherwise be a target in the letterbox bar)."""
    kp = obj["keypoints_px"].copy()
    kp[:, 1] -= y0
    obj["keypoints_px"] = kp
    lo, hi = kp[1:9, 1].min(), kp[1:9, 1].max()
    inside = max(0.0, min(hi, band_h) - max(lo, 0.0)) / max(hi - lo, 1e-9)
    obj["visible_fraction"] *= inside


def pyramid_levels(scale):
    """letterbox.h's Letterbox::pyramidLevels: halvings before a linear warp that
    would shrink by more than 2 (and skip source pixels)."""
    levels = 0
    while scale < 0.5:
        scale *= 2.0
        levels += 1
    return levels


def warp(image, affine, input_size, levels=0):
    """The node's preprocessing (Letterbox::warpToInput): `levels` pyrDowns, then one
    linear warp; level pixel u is image pixel 2^levels u. A frame over twice the
    input must be filtered here as in the node, or training shows the network
    aliasing that the node never feeds it."""
    for _ in range(levels):
        image = cv2.pyrDown(image)
    a = np.array(affine, np.float64)
    a[:, :2] *= float(1 << levels)
    return cv2.warpAffine(image, a, input_width_height(input_size), flags=cv2.INTER_LINEAR,
                          borderMode=cv2.BORDER_CONSTANT, borderValue=(0, 0, 0))


def augmentation_affine(rng, input_size, scale_range, shift_frac, flip):
    """3x3 map input -> input: zoom about the centre, shift, optional x-mirror
    (input_size: a square side or (width, height))."""
    size = np.array(input_width_height(input_size), np.float64)
    s = rng.uniform(1.0 - scale_range, 1.0 + scale_range)
    dx, dy = rng.uniform(-shift_frac, shift_frac, 2) * size
    cx, cy = 0.5 * (size - 1)  # pixel-centre convention of cv2.warpAffine
    a = np.array([[s, 0, cx - s * cx + dx], [0, s, cy - s * cy + dy], [0, 0, 1]], np.float64)
    if flip:
        a = np.array([[-1, 0, size[0] - 1], [0, 1, 0], [0, 0, 1]], np.float64) @ a
    return a


def colour_jitter(rng, images, strength):
    """Same brightness / contrast / per-channel gain on both frames (keeps them alike)."""
    if strength <= 0:
        return images
    b = rng.uniform(-strength, strength) * 255.0
    c = 1.0 + rng.uniform(-strength, strength)
    gain = 1.0 + rng.uniform(-strength / 2, strength / 2, 3)
    out = []
    levels = np.arange(256, dtype=np.float32)
    for im in images:
        mean = np.float32(im.mean(dtype=np.float64))
        # Per channel and 8-bit value: clip(((x - mean) c + mean + b) gain), as a look-up table.
        lut = np.stack([np.clip(((levels - mean) * np.float32(c) + mean + np.float32(b)) * np.float32(g), 0, 255)
                        for g in gain], axis=1).astype(np.uint8)
        out.append(cv2.LUT(im, lut.reshape(256, 1, 3)))
    return out


class SequenceDataset(Dataset):
    """Samples (image, pre_img, pre_hm, pre_hm_hp, targets) from sequence folders."""

    def __init__(self, roots, input_size=256, augment=True, max_frame_gap=3, prior=PriorNoiseParams(),
                 scale_range=0.15, shift_frac=0.1, flip_prob=0.5, colour=0.2, empty_prior_prob=0.35, seed=0,
                 wide_prob=0.0, labels="canonical", negatives=None, negative_prob=0.0):
        roots = [roots] if isinstance(roots, str) else list(roots)
        self.sequences = [load_sequence(f) for r in roots for f in list_sequences(r)]
        if not self.sequences:
            raise FileNotFoundError(f"no sequence folders (annotation.json) under {roots}")
        self.index = [(si, t) for si, s in enumerate(self.sequences) for t in range(len(s["frames"]))]
        self.input_size, self.augment, self.max_frame_gap, self.prior = input_size, augment, max_frame_gap, prior
        self.scale_range, self.shift_frac, self.flip_prob, self.colour = scale_range, shift_frac, flip_prob, colour
        self.empty_prior_prob = empty_prior_prob
        self.wide_prob = wide_prob
        # negatives: a negatives.PhotoCollage; that share of the samples is one of
        # its real-photo frames (no box) in place of the drawn frame pair.
        self.negatives, self.negative_prob = negatives, negative_prob
        if negative_prob > 0 and negatives is None:
            raise ValueError("negative_prob > 0 needs negatives (a PhotoCollage)")
        if labels not in LABELS:
            raise ValueError(f"labels {labels!r}: one of {', '.join(LABELS)}")
        self.labels = labels
        self.seed = seed
        self.epoch = 0
        self.categories = sorted({s.get("category", "") for s in self.sequences})

    def __len__(self):
        return len(self.index)

    def _image(self, seq, t):
        path = os.path.join(seq["folder"], seq["frames"][t]["image"])
        image = cv2.imread(path, cv2.IMREAD_COLOR)
        if image is None:
            raise IOError(f"cannot read {path}")
        return image

    def sample(self, i, rng):
        si, t = self.index[i]
        seq = self.sequences[si]
        n = len(seq["frames"])
        # 1. Previous frame k with |k - t| < max_frame_gap (k may equal t or be later).
        g = self.max_frame_gap - 1
        k = int(rng.integers(max(0, t - g), min(n - 1, t + g) + 1))
        s = self.input_size
        if self.negative_prob > 0 and rng.random() < self.negative_prob:
            # 1'. A real-photo frame pair of the sequence's size, with no box (negatives.py).
            image, pre = self.negatives.frame_pair(rng, seq["image_width"], seq["image_height"])
            objs, prev_objs = [], []
        else:
            image, pre = self._image(seq, t), self._image(seq, k)
            # 1a. Labels: frame t's canonical labelling for both frames, so that the
            # tracking offsets and the prior join each corner to itself.
            relabelling = canonical_labelling(seq, t) if self.labels == "canonical" else None
            objs = frame_objects(seq, t, self.categories, relabelling)
            prev_objs = frame_objects(seq, k, self.categories, relabelling)
        h, w = image.shape[:2]
        # 1b. A wide camera from a 4:3 frame: a band of rows (aspect 1.5-1.9), so
        # that training sees a 16:9 frame's letterbox bars above and below.
        if self.augment and self.wide_prob > 0 and rng.random() < self.wide_prob:
            band_h = int(round(w / rng.uniform(1.5, 1.9)))
            if band_h < h:
                y0 = int(rng.integers(0, h - band_h + 1))
                image, pre = image[y0:y0 + band_h], pre[y0:y0 + band_h]
                h = band_h
                for o in objs + prev_objs:
                    crop_band(o, y0, band_h)
        # 2. One affine for both frames and all keypoints: letterbox, then augmentation.
        affine = letterbox_affine(w, h, s)
        levels = pyramid_levels(affine[0, 0])  # from the letterbox alone, as in the node
        flip = False
        if self.augment:
            flip = rng.random() < self.flip_prob
            a = augmentation_affine(rng, s, self.scale_range, self.shift_frac, flip)
            affine = (a @ np.vstack([affine, [0, 0, 1]]))[:2]
            image, pre = colour_jitter(rng, [image, pre], self.colour)
        if flip:
            # A mirror image of the scene is the scene with x -> -x; the object
            # frame R' = M R M (M = diag(-1, 1, 1)) is again a rotation, and its
            # corner (sx, sy, sz) is the old (-sx, sy, sz): permute 1<->5 ... 4<->8.
            for o in objs + prev_objs:
                o["keypoints_px"] = o["keypoints_px"][FLIP_KEYPOINTS]
        # 3. Targets (docs/head_targets.md) at stride 4.
        targets = encode_targets(objs, prev_objs, affine, s, num_categories=len(self.categories))
        # 4. Prior heatmaps from the previous frame's ground truth with simulated errors.
        # Some samples get none: the same network runs frame by frame (and on a
        # track's first frame) with zero priors, and without this it learns to copy
        # the prior's corners instead of reading them from the image.
        if rng.random() < self.empty_prior_prob:
            in_w, in_h = input_width_height(s)
            pre_hm = np.zeros((1, in_h, in_w), np.float32)
            pre_hm_hp = np.zeros((8, in_h, in_w), np.float32)
        else:
            prev_input = [dict(keypoints=apply_affine(affine, o["keypoints_px"]),
                               visible_fraction=o["visible_fraction"]) for o in prev_objs]
            pre_hm, pre_hm_hp = noisy_prior_heatmaps(prev_input, s, rng, self.prior)
        sample = dict(image=normalise(warp(image, affine, s, levels)), pre_img=normalise(warp(pre, affine, s, levels)),
                      pre_hm=pre_hm, pre_hm_hp=pre_hm_hp, frame_index=np.int64(t), previous_index=np.int64(k),
                      flipped=np.int64(flip))
        sample.update(targets)
        return sample

    def __getitem__(self, i):
        # Seed per (seed, epoch, item): reproducible and distinct across workers.
        rng = np.random.default_rng([self.seed, self.epoch, i])
        return {k: torch.as_tensor(v) for k, v in self.sample(i, rng).items()}
