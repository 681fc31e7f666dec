#!/usr/bin/env bash
# The README's main command: installs what is missing, builds, makes the demo
# bag, replays it through the tracker (the nodelet, the shipped model) and
# leaves under output/demo/: summary.txt (frames, rate, latency, pose error
# against the bag's ground truth), strip.png + frames/*.jpg (the overlay),
# demo.avi when ffmpeg is there, and rviz.png when Xvfb + rviz are there.
# Environment: CPT_WS (workspace), CPT_DEMO_RATE (playback speed, default 1),
# CPT_SKIP_INSTALL=1 (no apt), CPT_NO_RVIZ=1 (no screenshot).
set -euo pipefail
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
WS=${CPT_WS:-$REPO/.ws}
export CPT_WS=$WS
export PATH=/usr/bin:/bin:$PATH PYENV_VERSION=system
OUT=$REPO/output/demo
BAG=$REPO/data/demo/demo.bag
RATE=${CPT_DEMO_RATE:-1.0}

[ "${CPT_SKIP_INSTALL:-0}" = 1 ] || CPT_WITH_RVIZ=1 bash "$REPO/scripts/install_deps.sh"
bash "$REPO/scripts/build.sh"
[ -f "$BAG" ] || bash "$REPO/scripts/make_demo_bag.sh"
[ -f "$REPO/models/box.onnx" ] || { echo "[demo] no shipped model at models/box.onnx" >&2; exit 1; }

# shellcheck disable=SC1091
source "$WS/devel/setup.bash"
rm -rf "$OUT" && mkdir -p "$OUT"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT

with_rviz=false
if [ "${CPT_NO_RVIZ:-0}" != 1 ] && command -v Xvfb >/dev/null && command -v rviz >/dev/null \
   && command -v import >/dev/null; then
  Xvfb :97 -screen 0 1280x1024x24 >/dev/null 2>&1 &
  pids+=($!)
  export DISPLAY=:97
  with_rviz=true
fi

# The replay waits 5 s before playing so that demo_report is subscribed.
roslaunch centerpose_track replay.launch bag:="$BAG" rate:="$RATE" delay:=5.0 rviz:=$with_rviz \
  > "$OUT/roslaunch.log" 2>&1 &
pids+=($!)
until rostopic list >/dev/null 2>&1; do sleep 0.5; done

if $with_rviz; then
  # Screenshot half-way through the sequence (rviz needs ~15 s to come up).
  ( sleep 20 && import -window root "$OUT/rviz.png" ) &
  pids+=($!)
fi

echo "[demo] replaying $BAG at rate $RATE ..."
rosrun centerpose_track demo_report --output "$OUT" --idle-timeout 5 | tee "$OUT/summary_stdout.txt"

if command -v ffmpeg >/dev/null && ls "$OUT"/frames/*.jpg >/dev/null 2>&1; then
  ffmpeg -loglevel error -y -framerate 15 -i "$OUT/frames/%06d.jpg" -c:v mjpeg -q:v 3 "$OUT/demo.avi" || true
fi
echo "[demo] results in $OUT:"
ls "$OUT"
