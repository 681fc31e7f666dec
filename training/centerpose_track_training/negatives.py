"""Real negatives: frames made of real photographs with no box in them.

A box detector trained on renders fires on printed pictures (posters, magazines,
packaging art lying flat): nothing in a render looks like a real photograph
that is not a box. A collage of the real photographs that the renderer uses as
textures (scripts/photo_assets.sh: wallpapers, object stamps, surfaces) is such
a picture: a base photo, photos pasted over it at any scale and angle (prints,
cut-outs with their alpha), sometimes seen obliquely as a poster on a table.
Its targets are all empty, so the network learns that a flat picture is not a
box. The previous frame is the same collage moved a little (a camera that
moves, as in a sequence)."""
import os

import cv2
import numpy as np

# Photos whose subject is box-shaped (buildings, wagons, bins, appliances): a
# picture of a box is left out rather than taught as "no box".
BOX_LIKE_WORDS = ("box", "crate", "carton", "book", "cube", "dice", "gift", "package", "bin", "computer", "camera",
                  "caboose", "tender", "bus", "truck", "tanker", "engine", "train", "house", "home", "cottage",
                  "inn", "tavern", "stables", "townhall", "university", "tower", "toilets", "farm", "fort",
                  "city", "monastery", "cathedral", "warehouse", "blacksmith", "carriage", "docks", "fishery",
                  "gate", "hunter", "mine", "obelisk", "well", "graveyard")
EXTENSIONS = (".jpg", ".jpeg", ".png")


def list_photos(folders):
    """Image files below folders (recursive, sorted), without box-like subjects."""
    paths = []
    for root in folders:
        for d, _, files in os.walk(root):
            for f in files:
                if f.lower().endswith(EXTENSIONS) and not any(w in f.lower() for w in BOX_LIKE_WORDS):
                    paths.append(os.path.join(d, f))
    return sorted(paths)


class PhotoCollage:
    """Collages of real photographs (module text), deterministic in the rng given."""

    def __init__(self, folders, max_side_px=480, grey_prob=0.2, oblique_prob=0.5):
        folders = [folders] if isinstance(folders, str) else list(folders)
        self.photos = []  # (BGR uint8, alpha float32 in [0, 1] or None), longer side <= max_side_px
        for path in list_photos(folders):
            im = cv2.imread(path, cv2.IMREAD_UNCHANGED)
            if im is None or im.ndim != 3:
                continue
            scale = min(1.0, max_side_px / max(im.shape[:2]))
            if scale < 1.0:
                im = cv2.resize(im, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
            alpha = im[:, :, 3].astype(np.float32) / 255.0 if im.shape[2] == 4 else None
            self.photos.append((np.ascontiguousarray(im[:, :, :3]), alpha))
        if not self.photos:
            raise FileNotFoundError(f"no photographs (.jpg/.png) under {folders}")
        # The base covers the frame: photos without transparency (wallpapers, surfaces) where there are any.
        self.opaque = [p for p in self.photos if p[1] is None] or self.photos
        self.grey_prob, self.oblique_prob = grey_prob, oblique_prob

    def __len__(self):
        return len(self.photos)

    def _pick(self, rng):
        return self.photos[int(rng.integers(len(self.photos)))]

    def _base(self, rng, width, height):
        # An opaque photo scaled to cover the frame, a random part of it.
        im, _ = self.opaque[int(rng.integers(len(self.opaque)))]
        s = max(width / im.shape[1], height / im.shape[0]) * rng.uniform(1.0, 1.6)
        im = cv2.resize(im, (max(width, int(im.shape[1] * s + 0.5)), max(height, int(im.shape[0] * s + 0.5))))
        x0 = int(rng.integers(0, im.shape[1] - width + 1))
        y0 = int(rng.integers(0, im.shape[0] - height + 1))
        return im[y0:y0 + height, x0:x0 + width].astype(np.float32)

    def _paste(self, rng, canvas):
        # A photo, its longer side 15-70 % of the frame's width, turned, anywhere (also over the border).
        h, w = canvas.shape[:2]
        im, alpha = self._pick(rng)
        side = rng.uniform(0.15, 0.7) * w
        s = side / max(im.shape[:2])
        M = cv2.getRotationMatrix2D((im.shape[1] / 2, im.shape[0] / 2), rng.uniform(-40, 40), s)
        M[:, 2] += np.array([rng.uniform(-0.1, 1.1) * w, rng.uniform(-0.1, 1.1) * h]) - M @ np.array(
            [im.shape[1] / 2, im.shape[0] / 2, 1.0])
        mask = np.ones(im.shape[:2], np.float32) if alpha is None else alpha
        warped = cv2.warpAffine(im, M, (w, h), flags=cv2.INTER_LINEAR).astype(np.float32)
        m = cv2.warpAffine(mask, M, (w, h), flags=cv2.INTER_LINEAR)[:, :, None]
        canvas *= 1.0 - m
        canvas += warped * m

    def _oblique(self, rng, canvas, width, height):
        # The collage as a poster on a table: its corners pulled in by up to a third, another photo around it.
        src = np.float32([[0, 0], [width, 0], [width, height], [0, height]])
        pull = rng.uniform(0.0, 0.33, (4, 2)) * np.float32([width, height])
        dst = src + pull * np.float32([[1, 1], [-1, 1], [-1, -1], [1, -1]])
        H = cv2.getPerspectiveTransform(src, dst.astype(np.float32))
        around = self._base(rng, width, height)
        mask = cv2.warpPerspective(np.ones((height, width), np.float32), H, (width, height))[:, :, None]
        return around * (1.0 - mask) + cv2.warpPerspective(canvas, H, (width, height)) * mask

    def frame_pair(self, rng, width, height):
        """(image, previous image): BGR uint8, height x width, no box in either."""
        canvas = self._base(rng, width, height)
        for _ in range(int(rng.integers(2, 9))):
            self._paste(rng, canvas)
        if rng.random() < self.oblique_prob:
            canvas = self._oblique(rng, canvas, width, height)
        if rng.random() < self.grey_prob:
            grey = cv2.cvtColor(np.clip(canvas, 0, 255).astype(np.uint8), cv2.COLOR_BGR2GRAY)
            canvas = cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR).astype(np.float32)
        image = np.clip(canvas, 0, 255).astype(np.uint8)
        # The camera moved a little since the previous frame: up to 3 % of the width, 2 deg, 3 % in scale.
        M = cv2.getRotationMatrix2D((width / 2, height / 2), rng.uniform(-2, 2), rng.uniform(0.97, 1.03))
        M[:, 2] += rng.uniform(-0.03, 0.03, 2) * width
        previous = cv2.warpAffine(image, M, (width, height), borderMode=cv2.BORDER_REFLECT)
        return image, previous
