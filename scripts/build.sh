#!/usr/bin/env bash
# Builds the package in a catkin workspace (default: .ws/ in the repository,
# ignored by git; CPT_WS overrides it). Extra arguments go to catkin_make.
set -euo pipefail
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
WS=${CPT_WS:-$REPO/.ws}
mkdir -p "$WS/src"
[ -L "$WS/src/centerpose_track" ] || ln -sfn "$REPO" "$WS/src/centerpose_track"
# ROS tools need Debian's python3, not whatever python3 is first on PATH.
export PATH=/usr/bin:/bin:$PATH
export PYENV_VERSION=system
cd "$WS"
catkin_make -DCMAKE_BUILD_TYPE=Release -DPYTHON_EXECUTABLE=/usr/bin/python3 \
  -DPython3_EXECUTABLE=/usr/bin/python3 -DCATKIN_ENABLE_TESTING=ON \
  -j"${CPT_JOBS:-$(nproc)}" "$@"
