#!/usr/bin/env bash
# Renders the demo sequence (synthetic, fixed seed) and writes it as a rosbag:
# /camera/image_raw/compressed (JPEG; launch/decompress.launch turns it back into
# /camera/image_raw) + /camera/camera_info, /tf, /ground_truth/cuboids.
# The bag is generated, not committed: this one command reproduces it, and does
# nothing when the bag already matches the settings (a stamp file beside it).
#   usage: scripts/make_demo_bag.sh [OUTPUT.bag]     (default: <repo>/data/demo/demo.bag)
#   env:   CPT_WS (workspace, default <repo>/.ws), CPT_DEMO_FRAMES (300),
#          CPT_DEMO_SIZE (320x240), CPT_DEMO_SEED (2022), CPT_DEMO_OBJECTS (2),
#          CPT_DEMO_FORMAT (jpeg | png | raw), CPT_DEMO_JPEG_QUALITY (90),
#          CPT_DEMO_FORCE=1 (regenerate even when up to date)
set -euo pipefail
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
WS=${CPT_WS:-$REPO/.ws}
OUT=${1:-$REPO/data/demo/demo.bag}
FRAMES=${CPT_DEMO_FRAMES:-300}
SIZE=${CPT_DEMO_SIZE:-320x240}
SEED=${CPT_DEMO_SEED:-2022}
OBJECTS=${CPT_DEMO_OBJECTS:-2}
FORMAT=${CPT_DEMO_FORMAT:-jpeg}
QUALITY=${CPT_DEMO_JPEG_QUALITY:-90}
BIN=$WS/devel/lib/centerpose_track

OUT_DIR=$(dirname "$OUT")
SEQ_ROOT=$OUT_DIR/$(basename "$OUT" .bag)_sequence
STAMP=$OUT.settings
# Everything the bag depends on: the settings, and the sources of the renderer and the writer.
settings() {
  echo "frames=$FRAMES size=$SIZE seed=$SEED objects=$OBJECTS format=$FORMAT quality=$QUALITY"
  cat "$REPO"/src/render/*.cpp "$REPO"/src/tools/render_sequences.cpp "$REPO"/src/ros_tools/sequence_to_bag.cpp \
    "$REPO"/src/io/*.cpp 2>/dev/null | cksum
}
wanted=$(settings)
megabytes() { awk "BEGIN{printf \"%.1f MB\", $(stat -c %s "$1") / 1e6}"; }
if [ "${CPT_DEMO_FORCE:-0}" != 1 ] && [ -f "$OUT" ] && [ -d "$SEQ_ROOT/seq_0000" ] && [ -f "$STAMP" ] \
   && [ "$(cat "$STAMP")" = "$wanted" ]; then
  echo "demo bag: $OUT is up to date ($(megabytes "$OUT"), $FRAMES frames $SIZE $FORMAT, seed $SEED)"
  exit 0
fi

if [ ! -x "$BIN/render_sequences" ] || [ ! -x "$BIN/sequence_to_bag" ]; then
  echo "building render_sequences and sequence_to_bag in $WS ..."
  CPT_WS=$WS bash "$REPO/scripts/build.sh" render_sequences sequence_to_bag
fi

mkdir -p "$OUT_DIR"
rm -rf "$SEQ_ROOT" "$STAMP"
start=$(date +%s.%N)
# The sequence folder stays beside the bag: the evaluate tool reads its ground truth.
"$BIN/render_sequences" --output "$SEQ_ROOT" --sequences 1 --frames "$FRAMES" \
  --width "${SIZE%x*}" --height "${SIZE#*x}" --seed "$SEED" --objects "$OBJECTS" --quiet
# Written to a temporary name first, so that an interrupted run leaves no half bag.
"$BIN/sequence_to_bag" --sequence "$SEQ_ROOT/seq_0000" --output "$OUT.tmp" \
  --image-format "$FORMAT" --jpeg-quality "$QUALITY"
mv -f "$OUT.tmp" "$OUT"
echo "$wanted" > "$STAMP"
end=$(date +%s.%N)
bytes=$(stat -c %s "$OUT")
echo "demo bag: $OUT ($(megabytes "$OUT"), $FRAMES frames ${SIZE} $FORMAT," \
     "seed $SEED, $(awk "BEGIN{printf \"%.1f\", $end - $start}") s)"
if [ "$bytes" -ge 10000000 ]; then
  echo "warning: the demo bag is $bytes bytes, over the 10 MB target" >&2
fi
