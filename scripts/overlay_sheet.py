#!/usr/bin/python3
"""Contact sheet of a video (e.g. track_video's overlay.avi) or an image folder:
evenly spaced frames (or the given indices) tiled in a grid.

usage: scripts/overlay_sheet.py --input overlay.avi|DIR --output FILE.png
           [--frames 0,40,80] [--count 6] [--columns 3] [--scale 0.5] [--title TEXT]
"""
import argparse
import os

import cv2
import numpy as np


def read_frames(path):
    if os.path.isdir(path):
        names = sorted(n for n in os.listdir(path) if n.lower().endswith((".jpg", ".png", ".pgm")))
        return [cv2.imread(os.path.join(path, n), cv2.IMREAD_COLOR) for n in names]
    capture = cv2.VideoCapture(path)
    frames = []
    while True:
        ok, frame = capture.read()
        if not ok:
            break
        frames.append(frame)
    return frames


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--input", required=True)
    parser.add_argument("--output", required=True)
    parser.add_argument("--frames", default="")
    parser.add_argument("--count", type=int, default=6)
    parser.add_argument("--columns", type=int, default=3)
    parser.add_argument("--scale", type=float, default=0.5)
    parser.add_argument("--title", default="")
    args = parser.parse_args()

    frames = read_frames(args.input)
    if not frames:
        raise SystemExit("overlay_sheet: no frame in %s" % args.input)
    if args.frames:
        wanted = [int(i) for i in args.frames.split(",")]
    else:
        wanted = [int(round(i * (len(frames) - 1) / max(args.count - 1, 1))) for i in range(args.count)]
    tiles = [cv2.resize(frames[i], None, fx=args.scale, fy=args.scale, interpolation=cv2.INTER_AREA) for i in wanted]
    while len(tiles) % args.columns:
        tiles.append(np.zeros_like(tiles[0]))
    sheet = np.vstack([np.hstack(tiles[r:r + args.columns]) for r in range(0, len(tiles), args.columns)])
    if args.title:
        bar = np.full((24, sheet.shape[1], 3), 255, np.uint8)
        cv2.putText(bar, args.title, (6, 17), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
        sheet = np.vstack([bar, sheet])
    cv2.imwrite(args.output, sheet)
    print("wrote %s (%d frames of %d)" % (args.output, len(wanted), len(frames)))


if __name__ == "__main__":
    main()
