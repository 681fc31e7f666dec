#!/usr/bin/env bash
# The test command: installs what is missing, builds, runs every test (gtest,
# rostest, the training code's unit tests) and exits non-zero if any fails.
set -euo pipefail
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
WS=${CPT_WS:-$REPO/.ws}
export CPT_WS=$WS
export PATH=/usr/bin:/bin:$PATH PYENV_VERSION=system
start=$(date +%s)

CPT_WITH_TRAINING=1 bash "$REPO/scripts/install_deps.sh"

# --force-cmake: a fresh workspace's first configure bakes an empty PYTHONPATH
# into setup_cached.sh; configuring again fixes the rostest Python environment.
bash "$REPO/scripts/build.sh" --force-cmake
bash "$REPO/scripts/build.sh" tests
# The demo bag (generated, a few seconds) feeds the replay rostests.
bash "$REPO/scripts/make_demo_bag.sh"
# The real annotated sequences (ViSP's footage, installed when missing) feed
# test_real_footage.
bash "$REPO/scripts/real_sequences.sh"
rm -rf "$WS/build/test_results"
status=0
bash "$REPO/scripts/build.sh" run_tests -j1 || status=$?

echo "=============================== test summary ==============================="
# catkin_make run_tests exits 0 on failures: the verdict is catkin_test_results'.
catkin_test_results --verbose "$WS/build/test_results" > "$WS/test_results.txt" 2>&1 || status=1
grep -E "^Summary|^Failure|failures|errors" "$WS/test_results.txt" | tail -20 || true
tail -1 "$WS/test_results.txt"

if [ -d "$REPO/training/tests" ]; then
  echo "------------------------ training unit tests (python) ------------------------"
  (cd "$REPO" && /usr/bin/python3 -m unittest discover -s training/tests 2>&1 | tail -5) || status=1
fi
echo "total time: $(( $(date +%s) - start )) s, exit $status"
exit $status
