#!/usr/bin/env bash
# Real annotated test sequences (docs/real_footage.md) from Debian's
# visp-images-data (GPL-2+, ViSP's own real footage): installs what is missing
# (the footage and libvisp-dev), builds annotate_with_visp, and writes
#   data/real/visp_mbt_cube/   218 frames of an 8.4 cm textured cube on a desk
#                              (ViSP "mbt/cube"), poses by ViSP's model-based
#                              tracker (edges + KLT) from ViSP's frame-0 pose
# with annotation.json, images/, visp_poses.txt and check.csv (the residuals).
# Idempotent: a sequence is written again only when it is missing.
# Environment: CPT_WS (workspace), CPT_REAL_DATA (output, default data/real).
set -euo pipefail
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
WS=${CPT_WS:-$REPO/.ws}
export CPT_WS=$WS
export PATH=/usr/bin:/bin:$PATH PYENV_VERSION=system
OUT=${CPT_REAL_DATA:-$REPO/data/real}

missing=()
for p in visp-images-data libvisp-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "[real] installing ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
# awk reads to the end: grep -m1 would close the pipe early (SIGPIPE under pipefail).
VISP=$(dpkg -L visp-images-data | awk '/\/ViSP-images$/ && !found { print; found = 1 }')
[ -d "$VISP/mbt/cube" ] || { echo "[real] visp-images-data has no ViSP-images/mbt/cube" >&2; exit 1; }

BIN=$WS/devel/lib/centerpose_track
[ -x "$BIN/annotate_with_visp" ] || bash "$REPO/scripts/build.sh" annotate_with_visp

# name, frames glob, ViSP config, model, first pose: one line per sequence.
# The cube's model axes: +z up (off the desk), -y its front (any face would
# do: the evaluation treats the cube's 24 labellings as one, --symmetry cube).
sequences=(
  "visp_mbt_cube|$VISP/mbt/cube/image*.pgm|$VISP/mbt/cube.xml|$VISP/mbt/cube.cao|$VISP/mbt/cube.0.pos"
)
mkdir -p "$OUT"
for line in "${sequences[@]}"; do
  IFS='|' read -r name glob config model pose <<< "$line"
  if [ -f "$OUT/$name/annotation.json" ]; then
    echo "[real] $OUT/$name exists"
    continue
  fi
  rm -rf "$OUT/$name.partial"
  "$BIN/annotate_with_visp" --images "$glob" --config "$config" --model "$model" --init-pose "$pose" \
    --output "$OUT/$name.partial" --name "$name" --up +z --front -y --symmetry cube --frame-rate 30 \
    > "$OUT/$name.log" 2>&1 || { cat "$OUT/$name.log" >&2; exit 1; }
  tail -2 "$OUT/$name.log"
  mv "$OUT/$name.partial" "$OUT/$name"
done
echo "[real] sequences in $OUT"
