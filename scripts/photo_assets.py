#!/usr/bin/python3
"""Converts the chosen files of unpacked Debian packages into the photo folder
of the domain-randomised renders (see scripts/photo_assets.sh).

usage: photo_assets.py UNPACKED_DIR OUT_DIR ATTRIBUTION_MD

Every file's licence and copyright holder come from its package's DEP-5
copyright file (the last stanza whose Files pattern matches wins); files
under a non-commercial or no-derivatives licence, or under a licence not in
ALLOWED, are left out. Photos are stored at most 1024 px (cut-outs 512 px) on a
side, so the renderer's cache stays small; photos.txt is sorted, so a seed
picks the same file wherever the set is the same.
"""
import fnmatch
import os
import re
import sys
import zipfile

import cv2

ALLOWED = ("CC0", "CC-BY", "GPL", "LGPL", "MPL", "Apache", "BSD", "Expat", "MIT", "OFL", "public-domain",
           "bitstream", "Bitstream", "Vera")

# (package, glob inside the package, kind, category). Kinds: surface = tileable
# texture for floors, tables, walls and box backgrounds; scene = a photo of a
# scene (posters, prints, backgrounds); object = a cut-out with alpha.
SELECTION = [
    ("lomiri-wallpapers-16.04", "usr/share/backgrounds/*.jpg", "scene"),
    ("lomiri-wallpapers-20.04", "usr/share/backgrounds/*.jpg", "scene"),
    ("mate-backgrounds", "usr/share/backgrounds/mate/nature/Wood.jpg", "surface"),
    ("mate-backgrounds", "usr/share/backgrounds/mate/nature/*.jpg", "scene"),
    ("libreoffice-common", "usr/lib/libreoffice/share/palette/standard.sob:Pictures/*.jpg", "surface"),
] + [("tuxpaint-stamps-default", "usr/share/tuxpaint/stamps/%s/**/*.png" % c, "object")
     for c in ("food", "household", "hobbies", "vehicles", "plants", "clothes", "sports", "town", "animals")] + [
    ("fonts-dejavu-core", "usr/share/fonts/truetype/dejavu/*.ttf", "font"),
    ("fonts-dejavu-extra", "usr/share/fonts/truetype/dejavu/*.ttf", "font"),
    ("fonts-liberation2", "usr/share/fonts/truetype/liberation2/*.ttf", "font"),
    ("fonts-freefont-ttf", "usr/share/fonts/truetype/freefont/*.ttf", "font"),
]
MAX_SIDE = {"surface": 1024, "scene": 1024, "object": 512}
MIN_SIDE = {"surface": 200, "scene": 400, "object": 96}


def parse_copyright(path):
    """DEP-5 stanzas as (patterns, copyright, licence)."""
    stanzas, current, key = [], {}, None
    for line in open(path, encoding="utf-8", errors="replace").read().split("\n") + [""]:
        if not line.strip():
            if "files" in current:
                stanzas.append((current["files"].split(), current.get("copyright", "").strip(),
                                current.get("license", "").split("\n")[0].strip()))
            current, key = {}, None
            continue
        m = re.match(r"^([A-Za-z-]+):\s*(.*)$", line)
        if m and not line.startswith(" "):
            key = m.group(1).lower()
            current[key] = m.group(2)
        elif key == "copyright":
            current[key] += "; " + line.strip()
    return stanzas


def licence_of(stanzas, rel):
    base = os.path.basename(rel)
    found = None
    for patterns, holder, licence in stanzas:
        for p in patterns:
            if p == "*" or fnmatch.fnmatch(rel, "*" + p) or fnmatch.fnmatch(rel, "*/" + p) or (
                    "*" not in os.path.basename(p) and base == os.path.basename(p)):
                found = (holder, licence)
    return found or ("", "")


def allowed(licence):
    if not licence or re.search(r"\bNC\b|-NC|-ND|\bND\b", licence):
        return False
    return any(a.lower() in licence.lower() for a in ALLOWED)


def files_of(root, pkg, pattern):
    """(relative name, bytes reader) of the files matching pattern; 'a.zip:glob' looks inside a zip."""
    base = os.path.join(root, pkg)
    if ":" in pattern:
        archive, inner = pattern.split(":", 1)
        z = zipfile.ZipFile(os.path.join(base, archive))
        for name in sorted(z.namelist()):
            if fnmatch.fnmatch(name, inner):
                yield archive + ":" + name, (lambda n=name, zz=z: zz.read(n))
        return
    folder, glob = os.path.split(pattern)
    recursive = folder.endswith("/**")
    folder = folder[:-3] if recursive else folder
    full = os.path.join(base, folder)
    if not os.path.isdir(full):
        return
    names = []
    for d, _, files in os.walk(full) if recursive else [(full, None, os.listdir(full))]:
        names += [os.path.relpath(os.path.join(d, n), full) for n in files if fnmatch.fnmatch(n, glob)]
    for name in sorted(names):
        yield os.path.join(folder, name), (lambda p=os.path.join(full, name): open(p, "rb").read())


def main():
    root, out, attribution = sys.argv[1:4]
    import numpy as np
    rows, listing, taken = [], [], set()
    for pkg, pattern, kind in SELECTION:
        copyright_file = os.path.join(root, pkg, "usr/share/doc", pkg, "copyright")
        stanzas = parse_copyright(copyright_file) if os.path.exists(copyright_file) else []
        for rel, read in files_of(root, pkg, pattern):
            if (pkg, rel) in taken or "_mirror" in rel or "thumb" in rel.lower():
                continue
            holder, licence = licence_of(stanzas, rel.split(":")[-1].replace("Pictures/", ""))
            if not allowed(licence):
                print("skip (licence %r): %s %s" % (licence, pkg, rel))
                continue
            stem = re.sub(r"[^A-Za-z0-9._-]", "_", os.path.basename(rel.split(":")[-1]))
            if kind == "font":
                dest = os.path.join("fonts", stem)
                os.makedirs(os.path.join(out, "fonts"), exist_ok=True)
                with open(os.path.join(out, dest), "wb") as f:
                    f.write(read())
            else:
                data = np.frombuffer(read(), np.uint8)
                img = cv2.imdecode(data, cv2.IMREAD_UNCHANGED if kind == "object" else cv2.IMREAD_COLOR)
                if img is None or min(img.shape[:2]) < MIN_SIDE[kind]:
                    continue
                if kind == "object" and (img.ndim != 3 or img.shape[2] != 4):
                    continue  # a cut-out needs its alpha
                s = MAX_SIDE[kind] / max(img.shape[:2])
                if s < 1:
                    img = cv2.resize(img, (round(img.shape[1] * s), round(img.shape[0] * s)), interpolation=cv2.INTER_AREA)
                os.makedirs(os.path.join(out, kind), exist_ok=True)
                dest = os.path.join(kind, pkg + "__" + os.path.splitext(stem)[0] + (".png" if kind == "object" else ".jpg"))
                params = [cv2.IMWRITE_JPEG_QUALITY, 92] if kind != "object" else [cv2.IMWRITE_PNG_COMPRESSION, 6]
                cv2.imwrite(os.path.join(out, dest), img, params)
            taken.add((pkg, rel))
            listing.append("%s %s" % (kind, dest))
            rows.append((kind, pkg, rel, licence, holder.replace("|", "/")))
    listing.sort()
    with open(os.path.join(out, "photos.txt"), "w") as f:
        f.write("\n".join(listing) + "\n")
    rows.sort()
    counts = {}
    for r in rows:
        counts[(r[0], r[1], r[3])] = counts.get((r[0], r[1], r[3]), 0) + 1
    with open(attribution, "w") as f:
        f.write("# Photos and fonts of the domain-randomised renders\n\n")
        f.write("Written by `scripts/photo_assets.sh` (do not edit): every file it copies from a Debian\n"
                "package into the photo folder, with the licence and copyright holder that the\n"
                "package's `usr/share/doc/<package>/copyright` gives for it. Renders made with\n"
                "`--photos` contain parts of these works; CC-BY-SA and GPL licences may bind a\n"
                "published data set of such renders (keep this list with it).\n\n")
        f.write("## Summary\n\n| kind | package | licence | files |\n|---|---|---|---|\n")
        for (kind, pkg, licence), n in sorted(counts.items()):
            f.write("| %s | %s | %s | %d |\n" % (kind, pkg, licence, n))
        f.write("\n## Files\n\n| kind | package | file | licence | copyright |\n|---|---|---|---|---|\n")
        for kind, pkg, rel, licence, holder in rows:
            f.write("| %s | %s | `%s` | %s | %s |\n" % (kind, pkg, rel, licence, holder))
    print("%d files (%s) in %s" % (len(listing), ", ".join("%s %d" % (k, sum(1 for r in rows if r[0] == k))
                                                          for k in ("surface", "scene", "object", "font")), out))


if __name__ == "__main__":
    main()
