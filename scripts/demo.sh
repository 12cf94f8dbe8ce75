#!/usr/bin/env bash
# The main job on the embedded synthetic default: set-up + build, then run the pipeline stages that
# exist so far, saying what each did. Output goes to ${OCCNL_DEMO_DIR:-<repo>/out/demo}.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir=${OCCNL_BUILD_DIR:-$root/build}
"$root/scripts/setup.sh"
occnl="$build_dir/tools/occnl"
echo "demo: $("$occnl" --version)"
echo "demo: the data pipeline stages (synthetic sequences, voxelization, packs, training, evaluation)"
echo "demo: are not built yet; this build provides the SemanticKITTI readers and 'occnl info'."
