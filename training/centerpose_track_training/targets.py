"""Training targets of every head, exactly as docs/head_targets.md (steps 1-10),
plus the CornerNet radius / Gaussian of heatmap_drawing.h and a CLI that writes
one annotation's targets to .npz for the comparison with the C++ HeadEncoder."""
import argparse
import math

import numpy as np

MIN_OVERLAP = 0.7
MIN_VISIBLE_FRACTION = 0.1
REGRESSION_HEADS = {"wh": 2, "reg": 2, "hps": 16, "hp_offset": 2, "scale": 3, "tracking": 2, "tracking_hp": 16}


def gaussian_radius(h, w, m=MIN_OVERLAP):
    """CornerNet radius with CenterNet's roots (docs/head_targets.md step 4)."""
    b1 = h + w
    c1 = w * h * (1.0 - m) / (1.0 + m)
    r1 = (b1 + math.sqrt(max(0.0, b1 * b1 - 4.0 * c1))) / 2.0
    b2 = 2.0 * (h + w)
    c2 = (1.0 - m) * w * h
    r2 = (b2 + math.sqrt(max(0.0, b2 * b2 - 16.0 * c2))) / 2.0
    b3 = -2.0 * m * (h + w)
    c3 = (m - 1.0) * w * h
    r3 = (b3 + math.sqrt(max(0.0, b3 * b3 - 16.0 * m * c3))) / 2.0
    return min(r1, r2, r3)


def heatmap_radius(h, w, m=MIN_OVERLAP):
    """Integer drawing radius: max(0, floor(gaussian_radius(ceil(h), ceil(w))))."""
    if not (math.isfinite(h) and math.isfinite(w)):
        return 0
    r = gaussian_radius(math.ceil(h), math.ceil(w), m)
    return int(math.floor(r)) if math.isfinite(r) and r > 0 else 0


def draw_gaussian(plane, cx, cy, radius, peak=1.0):
    """peak * exp(-(dx^2+dy^2)/(2 s^2)), s = (2r+1)/6, on |dx|,|dy| <= r around the
    integer cell (cx, cy), by per-pixel max into the 2D float array plane."""
    if radius < 0 or not (peak > 0.0) or not math.isfinite(peak):
        return
    height, width = plane.shape
    x0, x1 = max(cx - radius, 0), min(cx + radius, width - 1)
    y0, y1 = max(cy - radius, 0), min(cy + radius, height - 1)
    if x0 > x1 or y0 > y1:
        return
    s = (2.0 * radius + 1.0) / 6.0
    gx = np.exp(-np.arange(x0 - cx, x1 - cx + 1, dtype=np.float64) ** 2 / (2 * s * s))
    gy = np.exp(-np.arange(y0 - cy, y1 - cy + 1, dtype=np.float64) ** 2 / (2 * s * s))
    blob = (peak * gy[:, None] * gx[None, :]).astype(np.float32)
    np.maximum(plane[y0:y1 + 1, x0:x1 + 1], blob, out=plane[y0:y1 + 1, x0:x1 + 1])


def input_width_height(input_size):
    """(width, height) of an input size given as one square side or a (width, height) pair."""
    if isinstance(input_size, (tuple, list)):
        return int(input_size[0]), int(input_size[1])
    return int(input_size), int(input_size)


def letterbox_affine(image_width, image_height, input_size):
    """2x3 image -> network input map of SPEC section 1 / letterbox.h: centre to
    centre, as large as fits (input_size: a square side or (width, height))."""
    in_w, in_h = input_width_height(input_size)
    scale = min(in_w / float(image_width), in_h / float(image_height))
    return np.array([[scale, 0.0, 0.5 * in_w - scale * 0.5 * image_width],
                     [0.0, scale, 0.5 * in_h - scale * 0.5 * image_height]], dtype=np.float64)


def apply_affine(affine, points):
    points = np.asarray(points, dtype=np.float64)
    return points @ affine[:, :2].T + affine[:, 2]


def object_box_cells(corners_cells, out_w, out_h):
    """Step 2: box of the 8 corners in cells, clipped to [0, W-1] x [0, H-1]."""
    lo = corners_cells.min(axis=0)
    hi = corners_cells.max(axis=0)
    lo = np.array([min(max(lo[0], 0.0), out_w - 1.0), min(max(lo[1], 0.0), out_h - 1.0)])
    hi = np.array([min(max(hi[0], 0.0), out_w - 1.0), min(max(hi[1], 0.0), out_h - 1.0)])
    return lo, hi


def empty_targets(out_w, out_h, num_categories=1):
    t = {"hm": np.zeros((num_categories, out_h, out_w), np.float32),
         "hm_hp": np.zeros((8, out_h, out_w), np.float32)}
    for name, c in REGRESSION_HEADS.items():
        t[name] = np.zeros((c, out_h, out_w), np.float32)
        t[name + "_mask"] = np.zeros((c, out_h, out_w), np.float32)
    return t


def encode_targets(objects, previous_objects, affine_input, input_size, stride=4, num_categories=1):
    """Dense targets (C x H x W) and 0/1 masks of every head for one frame.

    objects / previous_objects: lists of dicts with "id", "keypoints_px" (9 x 2 image
    px), "visible_fraction", "dimensions_m" (w, h, d), optional "category_index".
    affine_input: 2x3 image -> network input (letterbox, possibly with augmentation).
    input_size: a square side or (width, height), px.
    """
    in_w, in_h = input_width_height(input_size)
    out_w, out_h = in_w // stride, in_h // stride
    t = empty_targets(out_w, out_h, num_categories)
    to_cells = affine_input / stride
    previous = {o["id"]: o for o in (previous_objects or [])}
    for obj in objects:
        # 1-2. Corners and their clipped box in cells.
        q = apply_affine(to_cells, np.asarray(obj["keypoints_px"], np.float64)[1:9])
        lo, hi = object_box_cells(q, out_w, out_h)
        bw, bh = hi[0] - lo[0], hi[1] - lo[1]
        if bw <= 0 or bh <= 0 or obj.get("visible_fraction", 1.0) < MIN_VISIBLE_FRACTION:
            continue
        # 3. Centre, integer cell, sub-cell offset, size.
        c = 0.5 * (lo + hi)
        cx, cy = int(math.floor(c[0])), int(math.floor(c[1]))
        # 4-5. Radius and centre heatmap.
        r = heatmap_radius(bh, bw)
        draw_gaussian(t["hm"][obj.get("category_index", 0)], cx, cy, r)

        def put(name, values, x=cx, y=cy):
            t[name][:, y, x] = values
            t[name + "_mask"][:, y, x] = 1.0
        put("reg", c - np.array([cx, cy]))
        put("wh", [bw, bh])
        # 6. Displacements of all 8 corners from the centre cell.
        put("hps", (q - np.array([cx, cy])).reshape(-1))
        # 7. Corner heatmaps and offsets for corners inside the head map.
        for i in range(8):
            if 0 <= q[i, 0] < out_w and 0 <= q[i, 1] < out_h:
                fx, fy = int(math.floor(q[i, 0])), int(math.floor(q[i, 1]))
                draw_gaussian(t["hm_hp"][i], fx, fy, r)
                put("hp_offset", q[i] - np.array([fx, fy]), fx, fy)
        # 8. Relative dimensions (h = 1).
        dims = np.asarray(obj["dimensions_m"], np.float64)
        put("scale", dims / dims[1])
        # 9. Tracking offsets to the same object in the previous frame.
        prev = previous.get(obj["id"])
        if prev is not None:
            qp = apply_affine(to_cells, np.asarray(prev["keypoints_px"], np.float64)[1:9])
            plo, phi = object_box_cells(qp, out_w, out_h)
            put("tracking", 0.5 * (plo + phi) - np.array([cx, cy]))
            put("tracking_hp", (qp - q).reshape(-1))
    return t


def main(argv=None):
    from . import data as D
    p = argparse.ArgumentParser(description="Write the head targets of one annotated frame to .npz "
                                "(no augmentation; letterbox of SPEC section 1).")
    p.add_argument("--sequence", required=True, help="sequence folder (annotation.json)")
    p.add_argument("--frame", type=int, required=True, help="frame index")
    p.add_argument("--previous", type=int, default=None, help="previous frame for tracking (default: frame - 1, or frame)")
    p.add_argument("--input-size", type=int, default=256, help="network input width (and height), px")
    p.add_argument("--input-height", type=int, default=None, help="network input height when not square, px")
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    seq = D.load_sequence(a.sequence)
    prev_index = a.previous if a.previous is not None else max(a.frame - 1, 0)
    input_px = (a.input_size, a.input_height or a.input_size)
    affine = letterbox_affine(seq["image_width"], seq["image_height"], input_px)
    t = encode_targets(D.frame_objects(seq, a.frame), D.frame_objects(seq, prev_index), affine, input_px)
    np.savez(a.out, input_size=a.input_size, input_height=input_px[1], output_stride=4, frame=a.frame,
             previous=prev_index, affine_input=affine, **t)
    print(f"wrote {a.out}: " + ", ".join(f"{k}{tuple(v.shape)}" for k, v in t.items() if not k.endswith('_mask')))


if __name__ == "__main__":
    main()
