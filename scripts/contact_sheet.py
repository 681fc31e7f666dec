#!/usr/bin/python3
"""Contact sheet of a sequence folder (docs/sequence_format.md): a grid of
frames with the ground-truth cuboids drawn, edges coloured per object, the
keypoints 0..8 numbered on the largest object (filled = visible, ring = hidden).

usage: scripts/contact_sheet.py --sequence DIR --output FILE.png
           [--frames 0,50,100,...] [--columns 3] [--scale 1.0]
       scripts/contact_sheet.py --root DIR --output FILE.png [--frames 5]
           one frame (the first of --frames) of every sequence folder in DIR
           (e.g. one per seed), with --plain to leave out the cuboids
"""
import argparse
import json
import os

import cv2
import numpy as np

# Edges of kCuboidEdges (include/centerpose_track/core/cuboid.h).
EDGES = [(1, 5), (2, 6), (3, 7), (4, 8), (1, 3), (5, 7), (2, 4), (6, 8), (1, 2), (3, 4), (5, 6), (7, 8)]
FRONT_FACE = (2, 6, 8, 4)  # +z
COLOURS = [(0, 220, 255), (255, 160, 0), (80, 255, 80), (255, 80, 255), (0, 80, 255), (255, 255, 0)]


def draw_frame(image, frame, scale, label_object):
    shift = 4  # sub-pixel drawing
    def pt(p):
        return (int(round(p[0] * scale * (1 << shift))), int(round(p[1] * scale * (1 << shift))))
    for obj in frame["objects"]:
        kp = obj["keypoints_px"]
        vis = obj["keypoint_visible"]
        colour = COLOURS[obj["id"] % len(COLOURS)]
        for a, b in EDGES:
            front = a in FRONT_FACE and b in FRONT_FACE
            cv2.line(image, pt(kp[a]), pt(kp[b]), colour, 2 if front else 1, cv2.LINE_AA, shift)
        if obj["id"] != label_object:
            continue
        for k in range(9):
            c = pt(kp[k])
            cv2.circle(image, c, 4 << shift, colour, -1 if vis[k] else 1, cv2.LINE_AA, shift)
            org = (c[0] // (1 << shift) + 5, c[1] // (1 << shift) - 4)
            cv2.putText(image, str(k), org, cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 3, cv2.LINE_AA)
            cv2.putText(image, str(k), org, cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
    cv2.putText(image, "frame %d" % frame["index"], (6, image.shape[0] - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                (255, 255, 255), 1, cv2.LINE_AA)
    return image


def sheet_of_sequences(args):
    index = int(args.frames.split(",")[0]) if args.frames else 0
    tiles = []
    for name in sorted(os.listdir(args.root)):
        folder = os.path.join(args.root, name)
        if not os.path.exists(os.path.join(folder, "annotation.json")):
            continue
        with open(os.path.join(folder, "annotation.json")) as f:
            seq = json.load(f)
        frame = seq["frames"][min(index, len(seq["frames"]) - 1)]
        image = cv2.imread(os.path.join(folder, frame["image"]), cv2.IMREAD_COLOR)
        if args.scale != 1.0:
            image = cv2.resize(image, None, fx=args.scale, fy=args.scale, interpolation=cv2.INTER_LINEAR)
        if not args.plain:
            draw_frame(image, frame, args.scale, -1)
        cv2.putText(image, "seed %d" % seq["seed"], (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1,
                    cv2.LINE_AA)
        tiles.append(image)
    while len(tiles) % args.columns:
        tiles.append(np.zeros_like(tiles[0]))
    rows = [np.hstack(tiles[r:r + args.columns]) for r in range(0, len(tiles), args.columns)]
    cv2.imwrite(args.output, np.vstack(rows))
    print("wrote %s (%d sequences)" % (args.output, len(tiles)))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sequence", help="sequence folder (holds annotation.json)")
    parser.add_argument("--root", help="folder of sequence folders: one frame of each")
    parser.add_argument("--plain", action="store_true", help="no cuboids drawn")
    parser.add_argument("--output", required=True)
    parser.add_argument("--frames", default="", help="comma-separated frame indices (default: 6 spread out)")
    parser.add_argument("--columns", type=int, default=3)
    parser.add_argument("--scale", type=float, default=1.0)
    args = parser.parse_args()
    if args.root:
        return sheet_of_sequences(args)

    with open(os.path.join(args.sequence, "annotation.json")) as f:
        seq = json.load(f)
    frames = seq["frames"]
    if args.frames:
        wanted = [int(i) for i in args.frames.split(",")]
    else:
        wanted = [int(round(i * (len(frames) - 1) / 5.0)) for i in range(6)] if len(frames) > 1 else [0]
    # Number the keypoints of the largest object (the clearest to read).
    label_object = max(seq["objects"], key=lambda o: np.prod(o["dimensions_m"]))["id"] if seq["objects"] else -1
    tiles = []
    for i in wanted:
        frame = frames[i]
        image = cv2.imread(os.path.join(args.sequence, frame["image"]), cv2.IMREAD_COLOR)
        if args.scale != 1.0:
            image = cv2.resize(image, None, fx=args.scale, fy=args.scale, interpolation=cv2.INTER_LINEAR)
        tiles.append(draw_frame(image, frame, args.scale, label_object))
    while len(tiles) % args.columns:
        tiles.append(np.zeros_like(tiles[0]))
    rows = [np.hstack(tiles[r:r + args.columns]) for r in range(0, len(tiles), args.columns)]
    cv2.imwrite(args.output, np.vstack(rows))
    print("wrote %s (%d frames)" % (args.output, len(wanted)))


if __name__ == "__main__":
    main()
