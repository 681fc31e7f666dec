"""Prior heatmaps (pre_hm, pre_hm_hp) from the previous frame's ground truth with
the simulated test-time errors of SPEC section 6 / paper III-B: Gaussian position
noise, false negatives, false positives, peak k = max(1 - 2^(n - 4.5), 0)."""
from dataclasses import dataclass
import math

import numpy as np

from .targets import MIN_VISIBLE_FRACTION, draw_gaussian, heatmap_radius, input_width_height


@dataclass
class PriorNoiseParams:
    centre_sigma_box: float = 0.05   # std of the centre noise, fraction of box w (x) / h (y)
    centre_fn: float = 0.2
    centre_fp: float = 0.1
    centre_fp_peak: float = 0.4      # FP peak ~ U(0, this)
    centre_fp_offset_box: float = 1.0  # FP centre: true centre + U(-1, 1) * this * (w, h)
    corner_sigma_box: float = 0.03
    corner_fn: float = 0.1
    corner_fp: float = 0.05
    corner_fp_peak: float = 0.3
    corner_fp_offset_box: float = 0.5
    truncate_sigma: float = 3.0
    k_alpha: float = 2.0
    k_beta: float = 4.5
    # n in k is the noise magnitude in units of its own sigma, n = |z| for the 2D
    # standard-normal draw z (paper: "n ~ N(0, sigma^2), sigma = 1"); truncation
    # at 3 sigma per axis keeps n <= 4.24 < beta, so k stays in (0.19, 0.96].
    min_overlap: float = 0.7
    # Not in SPEC 6 (0 there): one error shared by the whole object, the kind a
    # tracker makes (lag behind motion, drift, a wrong size). Independent
    # per-point noise of 3-5 % of the box lets the network learn to copy the
    # prior's corners; at test time its own tracks then drift with it.
    object_shift_sigma_box: float = 0.0  # std of a shift of all points, fraction of box w / h
    object_scale_sigma: float = 0.0      # std of a relative scale of the keypoints about the centre
    # Also not in SPEC 6: the tracker's gross error, a track born from a detection
    # turned 180 deg about the up axis (front and back confused). Its prior then
    # names every corner wrongly; the network must read the labels from the image.
    object_flip_prob: float = 0.0
    # Likewise a quarter turn (either way): with canonical labels (labelling.py)
    # the network names a box's corners by the view, while a track keeps the
    # labels it was born with; past 45 degrees from its birth view the prior is
    # a quarter turn off, and the corners must still come from the image.
    object_quarter_turn_prob: float = 0.0


# Corner channel j (corner j + 1, bits x y z) after 180 deg about the up axis:
# x and z change sign, so the x and z bits flip.
YAW_180_CHANNEL = [j ^ 0b101 for j in range(8)]
# After a quarter turn: new (sx, sy, sz) is old (sz, sy, -sx) (cuboid.h's
# quarterTurnAboutUpCorner); three quarter turns are the other way round.
YAW_90_CHANNEL = [((j & 1) << 2) | (j & 0b010) | (((j >> 2) & 1) ^ 1) for j in range(8)]
YAW_270_CHANNEL = [YAW_90_CHANNEL[YAW_90_CHANNEL[YAW_90_CHANNEL[j]]] for j in range(8)]


def peak_from_noise(n, params=PriorNoiseParams()):
    """Paper III-B: k = max(1 - alpha^(n - beta), 0), n in sigma units."""
    return max(1.0 - params.k_alpha ** (n - params.k_beta), 0.0)


def truncated_normal(rng, size, limit):
    """Standard normal samples redrawn until |z| <= limit."""
    z = rng.standard_normal(size)
    bad = np.abs(z) > limit
    while bad.any():
        z[bad] = rng.standard_normal(int(bad.sum()))
        bad = np.abs(z) > limit
    return z


def simulate_prior_points(objects_input, input_size, rng, params=PriorNoiseParams()):
    """The points to render, as dicts: kind ("centre", "corner"), channel, xy (input
    px, float), peak, radius, false_positive, noise (px offset, None for FPs).

    objects_input: list of dicts with "keypoints" (9 x 2 network-input px) and
    "visible_fraction" (the previous frame's ground truth mapped by the current
    frame's input affine). input_size: a square side or (width, height), px.
    """
    points = []
    limit = np.array(input_width_height(input_size), np.float64) - 1.0
    for obj in objects_input:
        if obj.get("visible_fraction", 1.0) < MIN_VISIBLE_FRACTION:
            continue
        corners = np.asarray(obj["keypoints"], np.float64)[1:9]
        if params.object_shift_sigma_box > 0 or params.object_scale_sigma > 0:
            extent = corners.max(axis=0) - corners.min(axis=0)
            mid = 0.5 * (corners.max(axis=0) + corners.min(axis=0))
            scale = 1.0 + params.object_scale_sigma * float(truncated_normal(rng, 1, params.truncate_sigma)[0])
            shift = truncated_normal(rng, 2, params.truncate_sigma) * params.object_shift_sigma_box * extent
            corners = mid + scale * (corners - mid) + shift
        if params.object_flip_prob > 0 and rng.random() < params.object_flip_prob:
            corners = corners[YAW_180_CHANNEL]
        if params.object_quarter_turn_prob > 0 and rng.random() < params.object_quarter_turn_prob:
            corners = corners[YAW_90_CHANNEL if rng.random() < 0.5 else YAW_270_CHANNEL]
        lo = np.clip(corners.min(axis=0), 0.0, limit)
        hi = np.clip(corners.max(axis=0), 0.0, limit)
        box = hi - lo
        if box[0] <= 0 or box[1] <= 0:
            continue
        radius = heatmap_radius(box[1], box[0], params.min_overlap)
        centre = 0.5 * (lo + hi)
        # Centre false positive: a distractor near the object.
        if rng.random() < params.centre_fp:
            off = rng.uniform(-1.0, 1.0, 2) * params.centre_fp_offset_box * box
            points.append(dict(kind="centre", channel=0, xy=centre + off, radius=radius,
                               peak=float(rng.uniform(0.0, params.centre_fp_peak)), false_positive=True, noise=None))
        # Centre false negative: the object and its corners are left out.
        if rng.random() < params.centre_fn:
            continue
        z = truncated_normal(rng, 2, params.truncate_sigma)
        noise = z * params.centre_sigma_box * box
        peak = peak_from_noise(float(np.hypot(*z)), params)
        if peak <= 0.0:
            continue  # k = 0 draws nothing: the centre is not drawn, nor its corners
        points.append(dict(kind="centre", channel=0, xy=centre + noise, radius=radius, peak=peak,
                           false_positive=False, noise=noise))
        for j in range(8):
            if rng.random() < params.corner_fp:
                off = rng.uniform(-1.0, 1.0, 2) * params.corner_fp_offset_box * box
                points.append(dict(kind="corner", channel=j, xy=corners[j] + off, radius=radius,
                                   peak=float(rng.uniform(0.0, params.corner_fp_peak)), false_positive=True, noise=None))
            if rng.random() < params.corner_fn:
                continue
            z = truncated_normal(rng, 2, params.truncate_sigma)
            points.append(dict(kind="corner", channel=j, xy=corners[j] + z * params.corner_sigma_box * box,
                               radius=radius, peak=peak_from_noise(float(np.hypot(*z)), params),
                               false_positive=False, noise=z * params.corner_sigma_box * box))
    return points


def render_prior(points, input_size):
    """pre_hm (1 x H x W) and pre_hm_hp (8 x H x W) in 0..1 by per-pixel max."""
    w, h = input_width_height(input_size)
    pre_hm = np.zeros((1, h, w), np.float32)
    pre_hm_hp = np.zeros((8, h, w), np.float32)
    for p in points:
        plane = pre_hm[0] if p["kind"] == "centre" else pre_hm_hp[p["channel"]]
        x, y = p["xy"]
        if not (math.isfinite(x) and math.isfinite(y)):
            continue
        draw_gaussian(plane, int(math.floor(x)), int(math.floor(y)), p["radius"], p["peak"])
    return pre_hm, pre_hm_hp


def noisy_prior_heatmaps(objects_input, input_size, rng, params=PriorNoiseParams()):
    return render_prior(simulate_prior_points(objects_input, input_size, rng, params), input_size)
