#!/usr/bin/env bash
# Paper Table I (ablation) and Table II (initialisation) on held-out synthetic
# sequences (docs/evaluation.md): renders them with seeds never used in
# training, runs `evaluate` with the simulated network and, when a model exists
# in models/, with that model; writes output/eval/table1.md, table2.md, the CSVs,
# the per-frame CSVs and one error/jitter plot per sequence.
# Environment (all optional): CPT_WS (workspace), CPT_EVAL_OUT (output folder),
# CPT_EVAL_DATA (sequence folder), CPT_EVAL_SEED (first seed, 900000),
# CPT_EVAL_SEQUENCES (4), CPT_EVAL_FRAMES (100), CPT_EVAL_ONNX_SEQUENCES (2),
# CPT_EVAL_MODEL (ONNX file; default: models/box.onnx; "none" skips it),
# CPT_EVAL_THREADS (OpenCV threads for the model, 2), CPT_EVAL_METRIC_SCALES
# ("height plane": each network is scored with the truth's height and again
# with the ground plane; see evaluate --metric-scale), CPT_EVAL_REAL (1: also
# the real-footage table of data/real, written by scripts/real_sequences.sh
# when missing; 0 skips it).
set -euo pipefail
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
WS=${CPT_WS:-$REPO/.ws}
export CPT_WS=$WS
export PATH=/usr/bin:/bin:$PATH PYENV_VERSION=system
OUT=${CPT_EVAL_OUT:-$REPO/output/eval}
DATA=${CPT_EVAL_DATA:-$REPO/data/eval}
SEED=${CPT_EVAL_SEED:-900000}
NSEQ=${CPT_EVAL_SEQUENCES:-4}
FRAMES=${CPT_EVAL_FRAMES:-100}
ONNX_NSEQ=${CPT_EVAL_ONNX_SEQUENCES:-2}
THREADS=${CPT_EVAL_THREADS:-2}
read -r -a SCALES <<< "${CPT_EVAL_METRIC_SCALES:-height plane}"
# Training renders seeds 1..120 at 320x240 with 2 objects: same look, other seeds.
RENDER_ARGS=(--sequences "$NSEQ" --frames "$FRAMES" --width 320 --height 240 --seed "$SEED" --objects 2)
# The simulated network's noise: harsher than its defaults, so that misses,
# false peaks and corner noise separate the rows.
SIM_ARGS=(--sim-disp-sigma 3 --sim-hm-sigma 3 --sim-dim-sigma 0.05 --sim-miss 0.1
          --sim-corner-miss 0.1 --sim-false-peak 0.1 --sim-seed 1)

BIN=$WS/devel/lib/centerpose_track
if [ ! -x "$BIN/evaluate" ] || [ ! -x "$BIN/render_sequences" ] || [ ! -x "$BIN/track_video" ]; then
  bash "$REPO/scripts/build.sh" evaluate render_sequences track_video
fi

# 1. Held-out sequences, rendered again only when the parameters change.
stamp="${RENDER_ARGS[*]}"
if [ ! -f "$DATA/render_args.txt" ] || [ "$(cat "$DATA/render_args.txt")" != "$stamp" ]; then
  echo "[eval] rendering $NSEQ held-out sequences (seed $SEED..) into $DATA"
  rm -rf "$DATA.partial"
  "$BIN/render_sequences" --output "$DATA.partial" "${RENDER_ARGS[@]}" --quiet
  echo "$stamp" > "$DATA.partial/render_args.txt"
  rm -rf "$DATA" && mv "$DATA.partial" "$DATA"
fi

rm -rf "$OUT" && mkdir -p "$OUT"
networks=()
status=0

# One network at every metric scale: output folder <name> (height) or
# <name>_plane; the names that succeed are added to networks.
run_network() {
  local name=$1; shift
  local scale dir
  for scale in "${SCALES[@]}"; do
    dir=$name; [ "$scale" = height ] || dir=${name}_$scale
    if "$BIN/evaluate" --sequences "$DATA" --metric-scale "$scale" --out-dir "$OUT/$dir" "$@" | tee "$OUT/$dir.txt"; then
      networks+=("$dir")
    else
      echo "[eval] $dir failed (see above): its rows are skipped" >&2
      status=1
    fi
  done
}

# 2. The simulated network (no image read; the prior heatmaps have no effect).
echo "[eval] simulated network"
run_network simulated "${SIM_ARGS[@]}"

# 3. The shipped model, on fewer sequences (it reads and runs every image).
# Default: the shipped models/box.onnx, else the newest model with a description
# beside it (a front graph such as box_front.onnx has none: it is a part).
default_model() {
  if [ -f "$REPO/models/box.onnx" ]; then echo "$REPO/models/box.onnx"; return; fi
  local m
  for m in $(ls -t "$REPO"/models/*.onnx 2>/dev/null); do
    [ -f "${m%.onnx}.yaml" ] && { echo "$m"; return; }
  done
}
MODEL=${CPT_EVAL_MODEL:-$(default_model)}
if [ -n "${CPT_EVAL_MODEL:-}" ] && [ "$MODEL" != none ] && [ ! -f "$MODEL" ]; then
  echo "[eval] CPT_EVAL_MODEL=$MODEL: no such file" >&2
  status=1
fi
if [ -n "$MODEL" ] && [ "$MODEL" != none ] && [ -f "$MODEL" ]; then
  echo "[eval] model $MODEL on $ONNX_NSEQ sequences"
  run_network onnx --max-sequences "$ONNX_NSEQ" --model "$MODEL" --threads "$THREADS"
else
  echo "[eval] no models/*.onnx: the model rows are skipped"
fi

# 4. Both tables in one file each (one section per network), CSVs with a
#    network column (onnx_plane: the model on the ground plane), and plots of
#    frame-by-frame against the full tracker.
for t in table1 table2; do
  : > "$OUT/$t.md"
  for n in "${networks[@]}"; do
    title="simulated network"
    [ "${n%_plane}" = onnx ] && title="model $(basename "$MODEL")"
    if [ "${n%_plane}" = "$n" ]; then title="$title, at the truth's height"; else title="$title, on the ground plane"; fi
    { echo "# $title"; echo; cat "$OUT/$n/$t.md"; } >> "$OUT/$t.md"
  done
  head -1 "$OUT/${networks[0]}/$t.csv" | sed 's/^/network,/' > "$OUT/$t.csv"
  for n in "${networks[@]}"; do
    tail -n +2 "$OUT/$n/$t.csv" | sed "s/^/$n,/" >> "$OUT/$t.csv"
  done
done
for n in "${networks[@]}"; do
  awk -F, 'NR == 1 || $2 == "frame_by_frame" || $2 == "full"' "$OUT/$n/per_frame.csv" > "$OUT/$n/plot_input.csv"
  /usr/bin/python3 "$REPO/scripts/plot_sequence_errors.py" "$OUT/$n/plot_input.csv" --out-dir "$OUT/plots/$n" \
    > /dev/null || echo "[eval] no plots for $n (no predictions)" >&2
done
# 5. Real footage beside the renders: the model on the annotated real
#    sequences (ground plane = the desk), frame by frame and full, and on
#    ViSP's unannotated cube videos (by eye: overlay contact sheets).
if [ "${CPT_EVAL_REAL:-1}" = 1 ] && [ -n "$MODEL" ] && [ "$MODEL" != none ] && [ -f "$MODEL" ]; then
  REAL=${CPT_REAL_DATA:-$REPO/data/real}
  bash "$REPO/scripts/real_sequences.sh"
  echo "[eval] model $MODEL on the real sequences in $REAL"
  if "$BIN/evaluate" --sequences "$REAL" --model "$MODEL" --threads "$THREADS" --rows frame_by_frame,full \
      --tables 1 --metric-scale plane --flip-test alternate --out-dir "$OUT/real" > "$OUT/real.txt"; then
    /usr/bin/python3 "$REPO/scripts/real_footage_table.py" "$OUT/real" \
      --title "Real footage: model $(basename "$MODEL") on $(ls "$REAL" | grep -vc '\.log$') sequence(s)" \
      | tee "$OUT/real_table.md"
  else
    cat "$OUT/real.txt" >&2
    echo "[eval] the real-footage evaluation failed" >&2
    status=1
  fi
  bash "$REPO/scripts/tuning_clips.sh" "$MODEL" "$OUT/real_by_eye" | sed "s/^/[eval] /" || status=1
fi
echo "[eval] results in $OUT: table1.md table2.md table1.csv table2.csv, <network>/per_frame.csv, plots/<network>/*.png"
[ -f "$OUT/real_table.md" ] && echo "[eval] real footage: $OUT/real_table.md, $OUT/real_by_eye/*.png"
exit $status
