#!/usr/bin/env bash
# Runs every test: set-up (packages, configure, build), then the whole CTest suite.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir=${OCCNL_BUILD_DIR:-$root/build}
"$root/scripts/setup.sh"
ctest --test-dir "$build_dir" --output-on-failure --parallel "$(nproc)" "$@"
