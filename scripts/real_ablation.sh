#!/usr/bin/env bash
# The real-image model's ablation (#22, docs/real_footage.md): each model on the
# real annotated sequences of data/real, frame by frame and full (the node's
# default flip mode), one table with a row pair per model.
#
#   scripts/real_ablation.sh [LABEL=MODEL.onnx ...]
#
# Without arguments: the four rows of the ablation, those whose model exists
# (the others are named and skipped). Environment: CPT_WS, CPT_REAL_DATA
# (data/real), CPT_ABLATION_OUT (output/real_ablation), CPT_EVAL_THREADS (2).
set -euo pipefail
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
WS=${CPT_WS:-$REPO/.ws}
export CPT_WS=$WS
export PATH=/usr/bin:/bin:$PATH PYENV_VERSION=system
REAL=${CPT_REAL_DATA:-$REPO/data/real}
OUT=${CPT_ABLATION_OUT:-$REPO/output/real_ablation}
THREADS=${CPT_EVAL_THREADS:-2}
BIN=$WS/devel/lib/centerpose_track
[ -x "$BIN/evaluate" ] || bash "$REPO/scripts/build.sh" evaluate
[ -d "$REAL" ] || bash "$REPO/scripts/real_sequences.sh"

if [ $# -eq 0 ]; then
  set -- "renders only (the first model)=$REPO/models/box_synthetic.onnx" \
         "randomised renders alone=$REPO/training/runs/box_tiny_dr/export/box_tiny_dr.onnx" \
         "pretrained features, first renders=$REPO/training/runs/box_movenet_r1/export/box_movenet_r1.onnx" \
         "both (shipped)=$REPO/models/box.onnx"
fi
mkdir -p "$OUT"
folders=()
i=0
for spec in "$@"; do
  label=${spec%%=*}
  model=${spec#*=}
  if [ ! -f "$model" ]; then
    echo "[ablation] skipped: $label (no $model)" >&2
    continue
  fi
  i=$((i + 1))
  dir="$OUT/row$i"
  echo "[ablation] $label: $model" >&2
  "$BIN/evaluate" --sequences "$REAL" --model "$model" --threads "$THREADS" --rows frame_by_frame,full \
    --tables 1 --metric-scale plane --flip-test alternate --out-dir "$dir" > "$dir.log" 2>&1 \
    || { cat "$dir.log" >&2; exit 1; }
  folders+=("$dir=$label")
done
[ ${#folders[@]} -gt 0 ] || { echo "[ablation] no model found" >&2; exit 1; }
/usr/bin/python3 "$REPO/scripts/real_footage_table.py" "${folders[@]}" \
  --title "Real footage ablation: $(ls "$REAL" | grep -vc '\.log$') sequence(s) of $REAL" | tee "$OUT/table.md"
