#!/usr/bin/env bash
# The real tuning clip (training/README, "The real-image model"): ViSP's
# unannotated video/cube.mpeg and cube/ through track_video with one model, a
# contact sheet of each for judging by eye. No frame of the annotated real
# sequences (data/real) is used here.
#
#   scripts/tuning_clips.sh MODEL.onnx OUT_DIR [LABEL]
#
# Writes OUT_DIR/<clip>/ (track_video's output), OUT_DIR/<clip>.png and
# OUT_DIR/<clip>.log, and prints one summary line per clip, prefixed with LABEL
# (default: the model's file name). Exit status 1 if a clip failed.
set -euo pipefail
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
WS=${CPT_WS:-$REPO/.ws}
export PATH=/usr/bin:/bin:$PATH PYENV_VERSION=system
[ $# -ge 2 ] || { sed -n 2,11p "$0" >&2; exit 2; }
MODEL=$1
OUT=$2
LABEL=${3:-$(basename "$MODEL" .onnx)}
BIN=$WS/devel/lib/centerpose_track
[ -x "$BIN/track_video" ] || bash "$REPO/scripts/build.sh" track_video
VISP=$(dpkg -L visp-images-data | awk '/\/ViSP-images$/ && !found { print; found = 1 }')
[ -n "$VISP" ] || { echo "[clips] visp-images-data is not installed" >&2; exit 1; }
mkdir -p "$OUT"
status=0
for clip in "video_cube|$VISP/video/cube.mpeg" "dotted_cube|$VISP/cube/image.*.pgm"; do
  IFS='|' read -r name input <<< "$clip"
  # No calibration ships with these clips: a 50 degree field of view is guessed.
  if ! "$BIN/track_video" --input "$input" --hfov-deg 50 --model "$MODEL" --output "$OUT/$name" \
      > "$OUT/$name.log" 2>&1; then
    cat "$OUT/$name.log" >&2
    status=1
    continue
  fi
  /usr/bin/python3 "$REPO/scripts/overlay_sheet.py" --input "$OUT/$name/overlay.avi" --output "$OUT/$name.png" \
    --count 6 --columns 3 --scale 1.0 --title "$name: $LABEL" > /dev/null
  echo "$LABEL $name: $(grep -E "frames_with_output|tracks_per_frame_mean|distinct_track_ids" "$OUT/$name/summary.txt" \
    | tr '\n' ' ')sheet $OUT/$name.png"
done
exit $status
