"""A tiny stand-in for the C++ renderer, for tests and smoke runs only: one
cuboid per sequence, projected with a pinhole camera and drawn face by face,
written in the format of docs/sequence_format.md."""
import json
import os

import cv2
import numpy as np

SIGNS = np.array([[0, 0, 0], [-1, -1, -1], [-1, -1, 1], [-1, 1, -1], [-1, 1, 1],
                  [1, -1, -1], [1, -1, 1], [1, 1, -1], [1, 1, 1]], np.float64)
FACES = [[2, 6, 8, 4], [5, 1, 3, 7], [5, 7, 8, 6], [1, 2, 4, 3], [3, 4, 8, 7], [1, 5, 6, 2]]


def rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def write_sequence(folder, frames=6, width=160, height=120, seed=0, name="synthetic"):
    rng = np.random.default_rng(seed)
    os.makedirs(os.path.join(folder, "images"), exist_ok=True)
    fx = fy = 0.9 * width
    cx, cy = width / 2.0, height / 2.0
    dims = rng.uniform(0.3, 0.8, 3)
    yaw0, yaw_rate = rng.uniform(0, np.pi), rng.uniform(-0.1, 0.1)
    t0 = np.array([rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 0.2), rng.uniform(2.0, 3.0)])
    velocity = rng.uniform(-0.03, 0.03, 3) * np.array([1, 1, 0])
    colours = rng.integers(40, 255, (6, 3))
    background = rng.integers(0, 80, 3)
    ann = dict(format="centerpose_track/sequence", version=1, name=name, seed=seed, category="box",
               image_width=width, image_height=height, frame_rate=30.0,
               camera=dict(fx=fx, fy=fy, cx=cx, cy=cy, distortion=[]),
               objects=[dict(id=0, category="box", dimensions_m=dims.tolist(), T_world_object=np.eye(4).ravel().tolist())],
               frames=[])
    # World: z up along the box's y, origin under its first position (docs/sequence_format.md).
    R_camera_world = rot_x(-0.4) @ np.diag([1.0, -1.0, -1.0]) @ np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])
    T_camera_world = np.eye(4)
    T_camera_world[:3, :3] = R_camera_world
    T_camera_world[:3, 3] = t0 - R_camera_world[:, 2] * dims[1] / 2.0
    T_world_camera = np.linalg.inv(T_camera_world)
    for f in range(frames):
        # Object y up = camera -y, front (+z) towards the camera; the camera looks down a little.
        R = rot_x(-0.4) @ np.diag([1.0, -1.0, -1.0]) @ rot_y(yaw0 + yaw_rate * f)
        t = t0 + velocity * f
        pts = (SIGNS * dims / 2.0) @ R.T + t
        kp = np.stack([fx * pts[:, 0] / pts[:, 2] + cx, fy * pts[:, 1] / pts[:, 2] + cy], axis=1)
        img = np.empty((height, width, 3), np.uint8)
        img[:] = background
        img = cv2.add(img, rng.integers(0, 20, img.shape, dtype=np.uint8))
        # Painter's order: farthest face first.
        order = sorted(range(6), key=lambda i: -pts[FACES[i]].mean(axis=0)[2])
        for i in order:
            poly = np.round(kp[FACES[i]] * 16).astype(np.int32)
            cv2.fillConvexPoly(img, poly, colours[i].tolist(), lineType=cv2.LINE_AA, shift=4)
        image_name = f"images/{f:06d}.png"
        cv2.imwrite(os.path.join(folder, image_name), img)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, t
        inside = [bool(0 <= x < width and 0 <= y < height) for x, y in kp]
        lo, hi = kp[1:].min(axis=0), kp[1:].max(axis=0)
        box = [float(max(lo[0], 0)), float(max(lo[1], 0)), float(min(hi[0], width - 1)), float(min(hi[1], height - 1))]
        ann["frames"].append(dict(index=f, image=image_name, stamp=f / 30.0, T_world_camera=T_world_camera.ravel().tolist(),
                                  objects=[dict(id=0, T_camera_object=T.ravel().tolist(), keypoints_px=kp.tolist(),
                                                keypoint_visible=inside, box_px=box, visible_fraction=1.0)]))
    with open(os.path.join(folder, "annotation.json"), "w") as fobj:
        json.dump(ann, fobj)
    return folder


def write_dataset(root, sequences=2, frames=6, width=160, height=120, seed=0):
    return [write_sequence(os.path.join(root, f"seq_{i:04d}"), frames, width, height, seed + i, f"seq_{i:04d}")
            for i in range(sequences)]
