#!/usr/bin/env bash
# Renders the demo sequence (synthetic, fixed seed) and writes it as a rosbag:
# /camera/image_raw + /camera/camera_info, /tf, /ground_truth/cuboids.
# The bag is generated, not committed: this one command reproduces it.
#   usage: scripts/make_demo_bag.sh [OUTPUT.bag]     (default: <repo>/data/demo/demo.bag)
#   env:   CPT_WS (workspace, default <repo>/.ws), CPT_DEMO_FRAMES (300),
#          CPT_DEMO_SIZE (320x240), CPT_DEMO_SEED (2022), CPT_DEMO_OBJECTS (2)
set -euo pipefail
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
WS=${CPT_WS:-$REPO/.ws}
OUT=${1:-$REPO/data/demo/demo.bag}
FRAMES=${CPT_DEMO_FRAMES:-300}
SIZE=${CPT_DEMO_SIZE:-320x240}
SEED=${CPT_DEMO_SEED:-2022}
OBJECTS=${CPT_DEMO_OBJECTS:-2}
BIN=$WS/devel/lib/centerpose_track

if [ ! -x "$BIN/render_sequences" ] || [ ! -x "$BIN/sequence_to_bag" ]; then
  echo "building render_sequences and sequence_to_bag in $WS ..."
  CPT_WS=$WS bash "$REPO/scripts/build.sh" render_sequences sequence_to_bag
fi

OUT_DIR=$(dirname "$OUT")
SEQ_ROOT=$OUT_DIR/$(basename "$OUT" .bag)_sequence
mkdir -p "$OUT_DIR"
rm -rf "$SEQ_ROOT"
start=$(date +%s.%N)
# The sequence folder stays beside the bag: the evaluate tool reads its ground truth.
"$BIN/render_sequences" --output "$SEQ_ROOT" --sequences 1 --frames "$FRAMES" \
  --width "${SIZE%x*}" --height "${SIZE#*x}" --seed "$SEED" --objects "$OBJECTS" --quiet
"$BIN/sequence_to_bag" --sequence "$SEQ_ROOT/seq_0000" --output "$OUT"
end=$(date +%s.%N)
echo "demo bag: $OUT ($(du -h "$OUT" | cut -f1), $FRAMES frames ${SIZE}, seed $SEED," \
     "$(awk "BEGIN{printf \"%.1f\", $end - $start}") s)"
