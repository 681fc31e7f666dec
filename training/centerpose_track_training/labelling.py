"""Canonical labelling of a box's corners for training targets.

A cuboid is the same set of eight corners under any of the 24 rotations that
map its axes onto its axes (with its dimensions permuted to match), so which
corner is "1" is a convention. The renderer's own object frame is not visible
in the image: a box lying on a random face, or turned a quarter, shows the same
corners under another labelling, and a network trained on such labels learns
their average (corners pulled towards the centre). Each frame's labels are
therefore rewritten to one the image does determine (the normalisation of
symmetric poses, Pitteri et al. 2019):

1. +y is the box axis closest to the world's up (gravity; Objectron's y up, and
   the bottom face is the one that rests on the support plane);
2. of the four turns about that axis, +z (the front face, SPEC section 3) is the
   one that faces the camera most.

Ties (a view at 45 degrees) are rare and harmless. The corner order stays that
of SPEC section 3."""
import itertools

import numpy as np

# Corner k (1..8) has signs KEYPOINT_SIGNS[k - 1] in (x, y, z), lexicographic (SPEC section 3).
KEYPOINT_SIGNS = np.array(list(itertools.product([-1, 1], repeat=3)), np.int64)


def _cube_rotations():
    out = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product([1, -1], repeat=3):
            G = np.zeros((3, 3))
            G[list(perm), range(3)] = signs
            if np.linalg.det(G) > 0:
                out.append(G)
    return out


# The 24 rotations G (old frame <- new frame) of an axis-aligned cuboid; the identity first.
CUBE_ROTATIONS = _cube_rotations()


def corner_permutation(G):
    """Keypoint index array p (9 entries, p[0] = 0): new keypoint k is old keypoint p[k]
    under the relabelling R_new = R_old G (new corner k sits at G sign_k in the old frame)."""
    p = [0]
    for s in KEYPOINT_SIGNS:
        old = G @ s
        p.append(1 + int(np.flatnonzero((KEYPOINT_SIGNS == np.rint(old)).all(axis=1))[0]))
    return np.array(p)


def relabel(keypoints_px, dimensions_m, G):
    """The same box under R_new = R_old G: keypoints (9 x 2) and dimensions (x, y, z) of the new labelling."""
    dims = np.abs(G).T @ np.asarray(dimensions_m, np.float64)
    return np.asarray(keypoints_px)[corner_permutation(G)], dims


def canonical_rotation(R_camera_object, up_camera, t_camera_object):
    """G (one of CUBE_ROTATIONS) that makes R_camera_object G canonical (module text):
    y along up_camera (the world's up in the camera frame), z towards the camera."""
    R = np.asarray(R_camera_object, np.float64)
    up = np.asarray(up_camera, np.float64)
    to_camera = -np.asarray(t_camera_object, np.float64)
    to_camera = to_camera / max(np.linalg.norm(to_camera), 1e-12)
    best, best_key = None, None
    for G in CUBE_ROTATIONS:
        axes = R @ G  # columns: the new x, y, z in the camera frame
        # Up first, with a margin so that a box tilted a little keeps its up; then the front.
        key = (round(float(axes[:, 1] @ up), 3), float(axes[:, 2] @ to_camera))
        if best_key is None or key > best_key:
            best, best_key = G, key
    return best


def up_in_camera(T_world_camera):
    """The world's +z (up, as the renderer and docs/sequence_format.md define it) in the camera frame."""
    T = np.asarray(T_world_camera, np.float64).reshape(4, 4)
    return T[:3, :3].T @ np.array([0.0, 0.0, 1.0])
