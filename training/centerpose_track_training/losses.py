"""Training losses of CenterPoseTrack (SPEC section 6, paper III-C and eq. 3):
focal loss on hm / hm_hp, masked L1 on the offsets, KLD+ on hps and scale with
their uncertainty heads; the weighted sum of the
nine terms, plus L1 terms on hps and scale (see DEFAULT_WEIGHTS)."""
import math

import torch

KLD_BETA2 = 0.1  # b = beta^2, label uncertainty
DEFAULT_WEIGHTS = {
    "hm": 1.0, "hm_hp": 1.0, "wh": 0.1, "reg": 1.0, "hp_offset": 1.0,
    "tracking": 1.0, "tracking_hp": 0.5, "hps": 1.0, "scale": 1.0, "scale_l1": 1.0,
    "hps_l1": 1.0,
}
# Not in SPEC 6: L1 terms on `scale` and `hps` next to their KLD+ (CenterPose's
# own losses for both are L1, weight 1). KLD+'s gradient in y_hat is ~(y_hat - y)^3 / b for
# errors below sqrt(b) = 0.32, and relative dimensions err by 0.1-0.3: with
# KLD+ alone the head stayed close to the data set's mean box (measured:
# median error 0.19 / 0.28 on x / z against 0.25 / 0.33 for the constant mean).
# On hps, KLD+ lets hard samples buy a small loss with a large variance; the L1
# term keeps pulling their corners.
# b is a squared error in the head's unit. 0.1 suits hps (cells, errors of 1-3),
# but on scale (errors of 0.05-0.2) it floors the predicted variance: exp(s)
# stays near sqrt(1 + 2b) - 1 = 0.095 whatever the error, and the dimension
# filter's weights carry no information. `train --kld-b scale=0.001` gives the
# scale its own b (not in SPEC 6).


def focal_loss(logits, gt, alpha=2.0, beta=4.0):
    """CenterNet focal loss on logits (sigmoid clamped to [1e-4, 1 - 1e-4]):
    -(sum_pos (1-p)^a log p + sum_neg (1-y)^b p^a log(1-p)) / max(#pos, 1)."""
    p = torch.sigmoid(logits).clamp(1e-4, 1.0 - 1e-4)
    pos = gt.eq(1.0).float()
    neg = 1.0 - pos
    pos_loss = torch.log(p) * (1.0 - p) ** alpha * pos
    neg_loss = torch.log(1.0 - p) * p ** alpha * (1.0 - gt) ** beta * neg
    num_pos = pos.sum()
    return -(pos_loss.sum() + neg_loss.sum()) / torch.clamp(num_pos, min=1.0)


def masked_l1(pred, target, mask):
    """Sum |pred - target| over masked elements / (number of masked elements + 1e-4)."""
    return (torch.abs(pred - target) * mask).sum() / (mask.sum() + 1e-4)


def kld_plus_elementwise(pred, target, log_lambda_var, b=KLD_BETA2):
    """Paper eq. 3 with s = log(lambda sigma^2), a = (y - y_hat)^2:
    s - log b + (b exp(-a/b) + a) / exp(s) - 1 + 0.5 exp(s)."""
    a = (target - pred) ** 2
    s = log_lambda_var
    return s - math.log(b) + (b * torch.exp(-a / b) + a) * torch.exp(-s) - 1.0 + 0.5 * torch.exp(s)


def kld_plus(pred, target, log_lambda_var, mask, b=KLD_BETA2):
    """Masked mean of the KLD+ loss."""
    return (kld_plus_elementwise(pred, target, log_lambda_var, b) * mask).sum() / (mask.sum() + 1e-4)


def kld_plus_optimal_s(a, b=KLD_BETA2):
    """argmin over s of KLD+ for a squared error a: exp(s) = sqrt(1 + 2C) - 1, C = b exp(-a/b) + a."""
    c = b * math.exp(-a / b) + a
    return math.log(math.sqrt(1.0 + 2.0 * c) - 1.0)


def centerpose_track_loss(out, batch, weights=None, kld_b=None):
    """Total loss and the per-term values (floats) for one batch; out: raw network
    outputs (hm / hm_hp logits), batch: the SequenceDataset tensors; weights and
    kld_b ({"hps": b, "scale": b}) override DEFAULT_WEIGHTS and KLD_BETA2."""
    w = dict(DEFAULT_WEIGHTS)
    w.update(weights or {})
    b = {"hps": KLD_BETA2, "scale": KLD_BETA2}
    b.update(kld_b or {})
    terms = {
        "hm": focal_loss(out["hm"], batch["hm"]),
        "hm_hp": focal_loss(out["hm_hp"], batch["hm_hp"]),
    }
    for name in ("wh", "reg", "hp_offset", "tracking", "tracking_hp"):
        terms[name] = masked_l1(out[name], batch[name], batch[name + "_mask"])
    # The uncertainty heads are clamped for stability; the minimum of KLD+ lies well inside.
    terms["hps"] = kld_plus(out["hps"], batch["hps"], out["hps_uncertainty"].clamp(-10, 10), batch["hps_mask"],
                            b["hps"])
    terms["scale"] = kld_plus(out["scale"], batch["scale"], out["scale_uncertainty"].clamp(-10, 10),
                              batch["scale_mask"], b["scale"])
    terms["hps_l1"] = masked_l1(out["hps"], batch["hps"], batch["hps_mask"])
    terms["scale_l1"] = masked_l1(out["scale"], batch["scale"], batch["scale_mask"])
    total = sum(w[k] * v for k, v in terms.items())
    return total, {k: float(v.detach()) for k, v in terms.items()}
