#!/usr/bin/env bash
# Runs every test: set-up (packages, configure, build), then the whole CTest suite.
#   OCCNL_NO_SKIP=1   a test that cannot run here fails instead of skipping (CI sets it), and a
#                     suite with any skipped test fails
#   OCCNL_CHECKS=1    also the format check and the sanitizer build (scripts/check.sh; CI sets it)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir=${OCCNL_BUILD_DIR:-$root/build}
"$root/scripts/setup.sh"
if [[ "${OCCNL_CHECKS:-0}" == 1 ]]; then
    "$root/scripts/check.sh"
fi
log=$(mktemp)
trap 'rm -f "$log"' EXIT
status=0
ctest --test-dir "$build_dir" --output-on-failure --parallel "$(nproc)" "$@" | tee "$log" || status=$?
if [[ "${OCCNL_NO_SKIP:-0}" == 1 ]] && grep -q "(Skipped)" "$log"; then
    echo "test: skipped tests are failures here (OCCNL_NO_SKIP=1):" >&2
    grep "(Skipped)" "$log" >&2
    status=1
fi
exit "$status"
