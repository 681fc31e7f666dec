"""Prior heatmaps from the network's own corners on the previous frame.

At test time the prior is the tracker's picture of the previous frame, and
its errors are the network's own: a plausible cuboid a few pixels off, not
the independent per-point noise of SPEC section 6 or a shift of the truth.
Probed open loop (training/README, "Own priors"), the shipped network moves
its corners 16-26 % of the way to such a prior, against 3 % for a truth
shifted by 8 px. Fed back through the tracker on the renders, that costs
AP. So a share of the training samples gets, in place of the simulated
prior, the one the network itself would give: its frame-by-frame corners on
the previous image (zero priors, that image as its own previous frame),
decoded at the object's previous centre, drawn as the tracker draws a track
(centre peak = the score, corner peaks = a corner confidence). The targets
stay the truth, so the loss rewards taking from the prior what is right in
it. Tried for `box_movenet_op1` (4000 steps, half of the samples with a
prior): the network followed its own corners as far afterwards, and its gain
matched as many further steps without own priors; after 8000 more
(`box_movenet_op2`) it followed them less, 0.21 of the way against 0.28
(training/README).
"""
import numpy as np
import torch

from .prior_noise import render_prior
from .targets import heatmap_radius

PEAK_SEARCH_CELLS = 2   # the previous centre's score peak is looked for this far from it
MIN_SCORE = 0.1         # SPEC 5: tracks drawn at or above this score; below, the object gets no prior
CORNER_PEAK_RANGE = (0.5, 1.0)  # a track's corner confidence k, drawn per corner


def previous_objects(hps_mask, tracking_mask, tracking):
    """{centre cell (x, y): previous centre (cells, float x y)} for each object of
    one sample that has a previous frame, from the targets (head_targets.md:
    tracking is the previous centre minus the integer cell). Arrays are
    C x H x W numpy."""
    ys, xs = np.nonzero((hps_mask[0] > 0) & (tracking_mask[0] > 0))
    return {(int(x), int(y)): np.array([x, y], np.float64) + tracking[:, y, x] for y, x in zip(ys, xs)}


def decode_peak(hm, hps, centre_cell, stride, search_cells=PEAK_SEARCH_CELLS):
    """(corners 8 x 2 input px, score, peak cell (x, y)) at the score peak within
    search_cells of centre_cell; None if that window is outside the map."""
    h, w = hm.shape
    cx, cy = int(np.floor(centre_cell[0])), int(np.floor(centre_cell[1]))
    x0, x1 = max(0, cx - search_cells), min(w, cx + search_cells + 1)
    y0, y1 = max(0, cy - search_cells), min(h, cy + search_cells + 1)
    if x1 <= x0 or y1 <= y0:
        return None
    window = hm[y0:y1, x0:x1]
    py, px = np.unravel_index(int(np.argmax(window)), window.shape)
    py, px = py + y0, px + x0
    corners = (np.array([px, py], np.float64) + hps[:, py, px].reshape(8, 2)) * stride
    return corners, float(hm[py, px]), (px, py)


def track_points(corners_px, score, input_wh, rng, corner_peak=None):
    """The points render_prior draws for one track: its centre blob (peak = score)
    at its box's middle and its 8 corner blobs (peak = a corner confidence:
    corner_peak, or drawn from CORNER_PEAK_RANGE per corner)."""
    limit = np.array(input_wh, np.float64) - 1.0
    lo = np.clip(corners_px.min(axis=0), 0.0, limit)
    hi = np.clip(corners_px.max(axis=0), 0.0, limit)
    box = hi - lo
    if box[0] <= 0 or box[1] <= 0:
        return []
    radius = heatmap_radius(box[1], box[0])
    points = [dict(kind="centre", channel=0, xy=0.5 * (lo + hi), radius=radius, peak=min(score, 1.0))]
    peaks = np.full(8, corner_peak) if corner_peak is not None else rng.uniform(*CORNER_PEAK_RANGE, 8)
    points += [dict(kind="corner", channel=j, xy=corners_px[j], radius=radius, peak=float(peaks[j]))
               for j in range(8)]
    return points


def replace_with_own_priors(net, batch, prob, rng, stride=4):
    """In place: for each sample that has a prior, with probability prob, its
    pre_hm / pre_hm_hp become the network's own picture of its previous frame.
    Returns the number of samples changed. The extra forward runs without
    gradients, in eval mode (batch norm's running statistics left alone)."""
    pre_hm, pre_hm_hp = batch["pre_hm"], batch["pre_hm_hp"]
    has_prior = pre_hm.flatten(1).amax(dim=1) > 0
    chosen = [i for i in range(pre_hm.shape[0]) if bool(has_prior[i]) and rng.random() < prob]
    if not chosen:
        return 0
    pre_img = batch["pre_img"][chosen]
    was_training = net.training
    net.eval()
    with torch.no_grad():
        out = net(pre_img, pre_img, torch.zeros_like(pre_hm[chosen]), torch.zeros_like(pre_hm_hp[chosen]))
    net.train(was_training)
    hm = torch.sigmoid(out["hm"]).amax(dim=1).numpy()  # the graph's raw logits; any category
    hps = out["hps"].numpy()
    in_h, in_w = pre_hm.shape[2:]
    for n, i in enumerate(chosen):
        targets = [batch[k][i].numpy() for k in ("hps_mask", "tracking_mask", "tracking")]
        points = []
        for centre_cell in previous_objects(*targets).values():
            decoded = decode_peak(hm[n], hps[n], centre_cell, stride)
            if decoded is not None and decoded[1] >= MIN_SCORE:
                points += track_points(decoded[0], decoded[1], (in_w, in_h), rng)
        h1, h8 = render_prior(points, (in_w, in_h))
        pre_hm[i] = torch.from_numpy(h1)
        pre_hm_hp[i] = torch.from_numpy(h8)
    return len(chosen)
