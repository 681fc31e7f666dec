#!/usr/bin/env bash
# The README's main command: installs what is missing, builds, makes the demo
# bag, replays it through the tracker (the nodelet, the shipped model) and
# leaves under output/demo/: summary.txt (frames, rate, latency, pose error
# against the bag's ground truth), strip.png + frames/*.jpg (the overlay),
# demo.avi when ffmpeg is there, and rviz.png when Xvfb + rviz are there.
# Environment: CPT_WS (workspace), CPT_DEMO_RATE (playback speed, default 1),
# CPT_DEMO_BAG / CPT_DEMO_MODEL (another bag / ONNX model),
# CPT_SKIP_INSTALL=1 (no apt), CPT_NO_RVIZ=1 (no screenshot),
# CPT_DEMO_SUPPORT_FRAME (default world; "" leaves the poses up to scale).
set -euo pipefail
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
WS=${CPT_WS:-$REPO/.ws}
export CPT_WS=$WS
export PATH=/usr/bin:/bin:$PATH PYENV_VERSION=system
OUT=$REPO/output/demo
BAG=${CPT_DEMO_BAG:-$REPO/data/demo/demo.bag}
MODEL=${CPT_DEMO_MODEL:-$REPO/models/box.onnx}
RATE=${CPT_DEMO_RATE:-1.0}

[ "${CPT_SKIP_INSTALL:-0}" = 1 ] || CPT_WITH_RVIZ=1 bash "$REPO/scripts/install_deps.sh"
bash "$REPO/scripts/build.sh"
# Returns at once when the bag is up to date.
[ -n "${CPT_DEMO_BAG:-}" ] || bash "$REPO/scripts/make_demo_bag.sh"
[ -f "$MODEL" ] || { echo "[demo] no model at $MODEL (the shipped one is models/box.onnx)" >&2; exit 1; }

# shellcheck disable=SC1091
set +u  # the catkin setup scripts read unset variables
source "$WS/devel/setup.bash"
set -u
rm -rf "$OUT" && mkdir -p "$OUT"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT

with_rviz=false
rviz_config=$REPO/config/centerpose_track.rviz
if [ "${CPT_NO_RVIZ:-0}" != 1 ] && command -v Xvfb >/dev/null && command -v rviz >/dev/null \
   && command -v import >/dev/null; then
  Xvfb :97 -screen 0 1280x1024x24 >/dev/null 2>&1 &
  pids+=($!)
  export DISPLAY=:97
  with_rviz=true
  # rviz under Xvfb draws in software: at its 30 fps it takes about half of a
  # 2-core host from the tracker (58 % of the frames answered against 94 % at
  # 5 fps), and the screenshot needs one frame.
  rviz_config=$OUT/demo.rviz
  sed 's/^\( *Frame Rate:\) [0-9]*/\1 5/' "$REPO/config/centerpose_track.rviz" > "$rviz_config"
fi

# The replay waits before playing so that demo_report (and rviz, ~15 s) is up.
delay=5
$with_rviz && delay=18
# support_frame:=world: the bag's world frame has the floor at z = 0, so the
# poses come out metric (summary.txt: the metric errors against the truth).
roslaunch centerpose_track replay.launch bag:="$BAG" model:="$MODEL" rate:="$RATE" delay:=$delay rviz:=$with_rviz \
  rviz_config:="$rviz_config" \
  support_frame:="${CPT_DEMO_SUPPORT_FRAME-world}" \
  > "$OUT/roslaunch.log" 2>&1 &
launch_pid=$!
pids+=($launch_pid)
until rostopic list >/dev/null 2>&1; do
  kill -0 $launch_pid 2>/dev/null || { tail -5 "$OUT/roslaunch.log"; echo "[demo] roslaunch failed" >&2; exit 1; }
  sleep 0.5
done

if $with_rviz; then
  # Screenshot half-way through the sequence.
  duration=$(rosbag info -y -k duration "$BAG")
  shot_at=$(/usr/bin/python3 -c "print($delay + 1 + 0.5 * $duration / $RATE)")
  ( sleep "$shot_at" && import -window root "$OUT/rviz.png" ) &
  pids+=($!)
fi

echo "[demo] replaying $BAG at rate $RATE ..."
"$WS/devel/lib/centerpose_track/demo_report" --output "$OUT" --idle-timeout 5 | tee "$OUT/summary_stdout.txt"

if command -v ffmpeg >/dev/null && ls "$OUT"/frames/*.jpg >/dev/null 2>&1; then
  ffmpeg -loglevel error -y -framerate 15 -i "$OUT/frames/%06d.jpg" -c:v mjpeg -q:v 3 "$OUT/demo.avi" || true
fi
echo "[demo] results in $OUT:"
ls "$OUT"
