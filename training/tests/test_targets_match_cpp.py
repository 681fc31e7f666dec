"""The Python training targets and the C++ HeadEncoder (tool encode_heads) give
the same heads on one hand-made annotation (docs/head_targets.md). Needs the
built tool: $CPT_WS/devel/lib/centerpose_track/encode_heads (CPT_WS defaults to
<repo>/.ws); skipped without it."""
import contextlib
import io
import json
import os
import subprocess
import sys
import tempfile
import unittest

import cv2
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from centerpose_track_training import synthetic as S  # noqa: E402
from centerpose_track_training import targets as T  # noqa: E402

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
WIDTH, HEIGHT, INPUT_SIZE = 320, 240, 128
FX = FY = 280.0
# Mask tensor of the C++ side covering each regression head.
CPP_MASK = {"wh": "wh_mask", "reg": "reg_mask", "hps": "hps_mask", "hp_offset": "hp_offset_mask",
            "scale": "scale_mask", "tracking": "tracking_mask", "tracking_hp": "tracking_mask"}


def encode_heads_binary():
    ws = os.environ.get("CPT_WS", os.path.join(REPO, ".ws"))
    return os.path.join(ws, "devel", "lib", "centerpose_track", "encode_heads")


def project_cuboid(dims, yaw, t):
    """Centre + 8 corners (Objectron order) of a cuboid at camera position t."""
    R = S.rot_x(-0.3) @ np.diag([1.0, -1.0, -1.0]) @ S.rot_y(yaw)
    pts = (S.SIGNS * np.asarray(dims) / 2.0) @ R.T + np.asarray(t)
    return np.stack([FX * pts[:, 0] / pts[:, 2] + WIDTH / 2.0, FY * pts[:, 1] / pts[:, 2] + HEIGHT / 2.0], axis=1)


def frame_object(oid, kp, visible):
    lo, hi = kp[1:].min(axis=0), kp[1:].max(axis=0)
    inside = [bool(0 <= x <= WIDTH - 1 and 0 <= y <= HEIGHT - 1) for x, y in kp]
    return dict(id=oid, T_camera_object=np.eye(4).ravel().tolist(), keypoints_px=kp.tolist(),
                keypoint_visible=inside, visible_fraction=visible,
                box_px=[float(max(lo[0], 0)), float(max(lo[1], 0)),
                        float(min(hi[0], WIDTH - 1)), float(min(hi[1], HEIGHT - 1))])


def write_sequence(folder):
    """Frame 0: objects 1 and 2. Frame 1: object 1 (inside), 2 (partly left of and
    below the image), 3 (visible_fraction 0.05: skipped) and 4 (absent from frame 0:
    no tracking target); all moved a little. Object 2 has visible_fraction 0.05 in
    frame 0, which does not remove its tracking target in frame 1."""
    dims = {1: [0.5, 0.7, 0.4], 2: [0.9, 0.6, 0.8], 3: [0.4, 0.4, 0.4], 4: [0.3, 0.5, 0.6]}
    poses = [  # frame -> id -> (yaw, t)
        {1: (0.40, [0.13, -0.07, 2.6]), 2: (1.10, [-1.21, 0.53, 2.3])},
        {1: (0.47, [0.17, -0.05, 2.55]), 2: (1.04, [-1.25, 0.56, 2.35]), 3: (0.2, [0.6, -0.4, 3.1]),
         4: (2.3, [0.81, 0.31, 2.9])},
    ]
    # Object 2 is barely visible in frame 0: it still gets tracking targets in frame 1.
    visible = [{1: 0.93, 2: 0.05}, {1: 0.93, 2: 0.41, 3: 0.05, 4: 0.77}]
    os.makedirs(os.path.join(folder, "images"), exist_ok=True)
    ann = dict(format="centerpose_track/sequence", version=1, name="match", category="box",
               image_width=WIDTH, image_height=HEIGHT, frame_rate=30.0,
               camera=dict(fx=FX, fy=FY, cx=WIDTH / 2.0, cy=HEIGHT / 2.0, distortion=[]),
               objects=[dict(id=i, category="box", dimensions_m=d, T_world_object=np.eye(4).ravel().tolist())
                        for i, d in dims.items()],
               frames=[])
    for f, objs in enumerate(poses):
        name = f"images/{f:06d}.png"
        cv2.imwrite(os.path.join(folder, name), np.zeros((HEIGHT, WIDTH, 3), np.uint8))
        ann["frames"].append(dict(index=f, image=name, stamp=f / 30.0, T_world_camera=np.eye(4).ravel().tolist(),
                                  objects=[frame_object(i, project_cuboid(dims[i], yaw, t), visible[f][i])
                                           for i, (yaw, t) in objs.items()]))
    with open(os.path.join(folder, "annotation.json"), "w") as fobj:
        json.dump(ann, fobj)
    return ann


def read_cpp(path):
    fs = cv2.FileStorage(path, cv2.FILE_STORAGE_READ)
    h, w = int(fs.getNode("height").real()), int(fs.getNode("width").real())
    out = {}
    for name in list(T.REGRESSION_HEADS) + ["hm", "hm_hp"] + sorted(set(CPP_MASK.values())):
        m = fs.getNode(name).mat()
        if m is None:
            raise AssertionError(f"encode_heads wrote no {name}")
        out[name] = m.reshape(m.shape[0], h, w)
    fs.release()
    return out


@unittest.skipUnless(os.access(encode_heads_binary(), os.X_OK),
                     f"C++ tool missing: build it with `bash scripts/build.sh encode_heads` "
                     f"(looked for {encode_heads_binary()}; set CPT_WS to the catkin workspace)")
class TargetsMatchCppTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.seq = os.path.join(cls.tmp.name, "seq")
        cls.ann = write_sequence(cls.seq)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def encode_both(self, frame, previous, input_height=INPUT_SIZE):
        args = ["--sequence", self.seq, "--frame", str(frame), "--previous", str(previous),
                "--input-size", str(INPUT_SIZE), "--input-height", str(input_height)]
        npz = os.path.join(self.tmp.name, f"py_{frame}_{previous}_{input_height}.npz")
        yml = os.path.join(self.tmp.name, f"cpp_{frame}_{previous}_{input_height}.yml")
        with contextlib.redirect_stdout(io.StringIO()):
            T.main(args + ["--out", npz])
        subprocess.run([encode_heads_binary()] + args + ["--out", yml], check=True, capture_output=True)
        return dict(np.load(npz)), read_cpp(yml)

    def assert_heads_match(self, py, cpp):
        for name in ("hm", "hm_hp"):
            self.assertEqual(py[name].shape, cpp[name].shape, name)
            self.assertLess(np.abs(py[name] - cpp[name]).max(), 1e-5, name)
        for name, channels in T.REGRESSION_HEADS.items():
            self.assertEqual(py[name].shape, cpp[name].shape, name)
            py_mask = py[name + "_mask"]
            # Python repeats the mask over the channels; C++ has one plane.
            self.assertTrue((py_mask == py_mask[:1]).all(), name)
            mask = cpp[CPP_MASK[name]][0]
            np.testing.assert_array_equal(py_mask[0], mask, err_msg=name + " mask")
            on = mask > 0.5
            if on.any():
                self.assertLess(np.abs(py[name][:, on] - cpp[name][:, on]).max(), 1e-4, name)

    def test_frame_with_previous_frame(self):
        py, cpp = self.encode_both(1, 0)
        self.assert_heads_match(py, cpp)
        # The annotation exercises what it should: 3 encoded objects (3 skipped),
        # 2 with a previous frame (4 is new), object 2's corners partly off the map.
        self.assertEqual(int(cpp["reg_mask"].sum()), 3)
        self.assertEqual(int(cpp["tracking_mask"].sum()), 2)
        self.assertLess(int(cpp["hp_offset_mask"].sum()), 24)
        self.assertEqual(int((cpp["hm"] == 1.0).sum()), 3)

    def test_non_square_input(self):
        # 320 x 240 into 128 x 96: scale 0.4 with no letterbox rows, heads 32 x 24;
        # object 2 reaches below the image, so its box is clipped at the last row.
        py, cpp = self.encode_both(1, 0, input_height=96)
        self.assertEqual(cpp["hm"].shape, (1, 24, 32))
        self.assert_heads_match(py, cpp)
        self.assertEqual(int(cpp["reg_mask"].sum()), 3)

    def test_frame_as_its_own_previous(self):
        py, cpp = self.encode_both(0, 0)
        self.assert_heads_match(py, cpp)
        # Object 2 (visible_fraction 0.05 in frame 0) is not encoded at all.
        self.assertEqual(int(cpp["reg_mask"].sum()), 1)
        self.assertEqual(int(cpp["tracking_mask"].sum()), 1)
        self.assertLess(np.abs(cpp["tracking_hp"]).max(), 1e-6)


if __name__ == "__main__":
    unittest.main()
