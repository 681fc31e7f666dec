#!/usr/bin/env bash
# Two models side by side, the numbers a model to ship must show (models/README.md,
# #22): time on one host in one run, the 48 held-out renders, the real annotated
# sequences, the image sizes of #20, and the real tuning clip (by eye).
#
#   scripts/compare_models.sh [OLD.onnx] NEW.onnx
#
# The renders' rows: frame by frame, w/ filtering (the tracker with zero priors:
# what a model's prior heatmaps are worth) and the full tracker, each with its
# scene interval, and NEW minus OLD on paired scene resamples (paired_ap.py).
# Renders are scored with evaluate --any-labelling (a box's labels are a convention;
# docs/evaluation.md), the real cube by its 24 labellings anyway. OLD defaults to
# models/box.onnx. Time is only worth quoting from an idle host (no training
# beside it): both models run in the same call for that reason. Renders whatever held-out data is missing
# (data/eval48, data/res/WxH, data/res48/WxH, data/real). Environment: CPT_WS, CPT_COMPARE_OUT
# (output/compare), CPT_COMPARE_EVAL48 (data/eval48), CPT_EVAL_THREADS (2), CPT_COMPARE_SIZES ("640x480 1280x720
# 320x240 1280x960 640x360": 12 scenes each; "" skips them), CPT_COMPARE_SIZES48 ("640x480 1280x720": 48 scenes).
set -euo pipefail
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
WS=${CPT_WS:-$REPO/.ws}
export CPT_WS=$WS
export PATH=/usr/bin:/bin:$PATH PYENV_VERSION=system
if [ $# -eq 1 ]; then set -- "$REPO/models/box.onnx" "$1"; fi
[ $# -eq 2 ] || { sed -n 2,16p "$0" >&2; exit 2; }
OLD=$1
NEW=$2
for m in "$OLD" "$NEW"; do [ -f "$m" ] || { echo "[compare] no model $m" >&2; exit 1; }; done
OUT=${CPT_COMPARE_OUT:-$REPO/output/compare}
THREADS=${CPT_EVAL_THREADS:-2}
read -r -a SIZES <<< "${CPT_COMPARE_SIZES-640x480 1280x720 320x240 1280x960 640x360}"
read -r -a SIZES48 <<< "${CPT_COMPARE_SIZES48-640x480 1280x720}"
BIN=$WS/devel/lib/centerpose_track
for tool in evaluate render_sequences benchmark_pipeline track_video; do
  [ -x "$BIN/$tool" ] || bash "$REPO/scripts/build.sh" evaluate render_sequences benchmark_pipeline track_video
done
mkdir -p "$OUT"
name() { basename "$1" .onnx; }
table() { grep -E "^CenterPose" "$1" || cat "$1" >&2; }
# NEW minus OLD on paired resamples of the same scenes (scripts/paired_ap.py):
# paired LABEL SEQUENCES NEW_CSV OLD_CSV METHOD
paired() {
  echo "$1, $(name "$NEW") minus $(name "$OLD"), $5: $(/usr/bin/python3 "$REPO/scripts/paired_ap.py" "$3:$5" "$4:$5" \
    --sequences "$2" | tail -1)"
}

echo "== time: network + tracker, node default flip (alternate), real cube, $THREADS threads, one run"
[ -d "$REPO/data/real" ] || bash "$REPO/scripts/real_sequences.sh"
for m in "$OLD" "$NEW"; do
  "$BIN/benchmark_pipeline" --sequence "$REPO/data/real/visp_mbt_cube" --model "$m" --threads "$THREADS" \
    --flip-test alternate --max-frames 60 --runs 3 | grep -E "^(benchmark_pipeline|network|track|total)"
done | tee "$OUT/time.txt"

echo "== real annotated sequences"
CPT_ABLATION_OUT="$OUT/real" bash "$REPO/scripts/real_ablation.sh" "$(name "$OLD")=$OLD" "$(name "$NEW")=$NEW"

echo "== 48 held-out renders (frame by frame: flip off; w/ filtering and full: alternate)"
E48=${CPT_COMPARE_EVAL48:-$REPO/data/eval48}
[ -d "$E48" ] || "$BIN/render_sequences" --output "$E48" --sequences 48 --frames 100 --width 320 --height 240 \
  --seed 900000 --objects 2 > /dev/null
for m in "$OLD" "$NEW"; do
  for row in "frame_by_frame off" "filtering alternate" "full alternate"; do
    read -r r flip <<< "$row"
    log="$OUT/eval48_$(name "$m")_$r.txt"
    "$BIN/evaluate" --sequences "$E48" --model "$m" --threads "$THREADS" --rows "$r" --tables 1 \
      --metric-scale plane --any-labelling --flip-test "$flip" --out-dir "$OUT/eval48_$(name "$m")_$r" > "$log" 2>&1
    echo "$(name "$m"): $(table "$log")"
  done
done
for r in frame_by_frame full; do
  paired "48 held-out renders" "$E48" "$OUT/eval48_$(name "$NEW")_$r/per_frame.csv" \
    "$OUT/eval48_$(name "$OLD")_$r/per_frame.csv" "$r"
done

# Both models on N scenes of seeds SEED.. (blur, noise, 60 frames) rendered at each size
# under data/DIR/WxH: image_sizes DIR N SEED SIZE...
image_sizes() {
  local set=$1 n=$2 seed=$3 size dir m log
  shift 3
  for size in "$@"; do
    echo "== image size $size ($n scenes of seeds $seed.., blur, noise)"
    dir=$REPO/data/$set/$size
    [ -d "$dir" ] || "$BIN/render_sequences" --output "$dir" --sequences "$n" --frames 60 --seed "$seed" --objects 2 \
      --fov-deg 50 --blur --noise --width "${size%x*}" --height "${size#*x}" > /dev/null
    for m in "$OLD" "$NEW"; do
      log="$OUT/${set}_${size}_$(name "$m").txt"
      "$BIN/evaluate" --sequences "$dir" --model "$m" --threads "$THREADS" --rows frame_by_frame,filtering,full --tables 1 \
        --metric-scale plane --any-labelling --flip-test alternate --out-dir "${log%.txt}" > "$log" 2>&1
      table "$log" | sed "s/^/$(name "$m"): /"
    done
    paired "$set $size" "$dir" "$OUT/${set}_${size}_$(name "$NEW")/per_frame.csv" \
      "$OUT/${set}_${size}_$(name "$OLD")/per_frame.csv" full
  done
}
image_sizes res 12 910000 "${SIZES[@]}"
# 12 scenes are too few for gaps of a few hundredths (two sets of 12 disagree by
# more): 48 scenes of other seeds at the two sizes the image-size lines name.
image_sizes res48 48 940000 "${SIZES48[@]}"

echo "== real tuning clip (by eye): ViSP's video/cube.mpeg and cube/"
for m in "$OLD" "$NEW"; do
  bash "$REPO/scripts/tuning_clips.sh" "$m" "$OUT/eye_$(name "$m")" || true
done
