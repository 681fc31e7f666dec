#!/usr/bin/env bash
# Trains the CenterPoseTrack network from scratch on this CPU and exports it to
# models/ (training/README.md). Renders the synthetic data first if --data is
# missing; rerun the same command to resume after a kill. Extra arguments go to
# centerpose_track_training.train (e.g. --steps 2000 --batch-size 8 --threads 2).
set -euo pipefail
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export PYTHONPATH="$REPO/training${PYTHONPATH:+:$PYTHONPATH}"
export PYENV_VERSION=system
# glibc's default malloc returns and re-maps the large activation buffers every
# step: 2.5-5x slower torch CPU steps measured (training/pretrained/README.md).
# Kept if already set.
export MALLOC_MMAP_THRESHOLD_=${MALLOC_MMAP_THRESHOLD_:-33554432}
export MALLOC_TRIM_THRESHOLD_=${MALLOC_TRIM_THRESHOLD_:-4000000000}
export MALLOC_TOP_PAD_=${MALLOC_TOP_PAD_:-1000000000}
cd "$REPO"
exec /usr/bin/python3 -m centerpose_track_training.train "$@"
