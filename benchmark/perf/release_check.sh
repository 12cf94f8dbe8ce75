#!/usr/bin/env bash
# What the voxel-release check (docs/formats.md, "The voxel release is checked") costs a command,
# as a user runs it: `occnl refine` of a sequence's voxels/ with the check (the default) against
# the same command with --allow-shifted-voxels (no check), whole processes, alternated, REPEATS
# times each; prints each wall time and the ratio of the medians. A benchmark run, not a test.
#   benchmark/perf/release_check.sh [SEQUENCE_DIR] [REPEATS] [OUT]
# Defaults: the demo's sequence 08 (scripts/demo.sh), 5 repeats, out/bench-release-check.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${OCCNL_BUILD_DIR:-$root/build}
seq=${1:-$root/out/demo/kitti/sequences/08}
repeats=${2:-5}
out=${3:-$root/out/bench-release-check}
source "$root/benchmark/perf/own_out.sh"
own_out "$out" release-check
occnl="$build/tools/occnl"
[[ -d $seq/voxels ]] || { echo "release_check: $seq/voxels: missing" >&2; exit 1; }
echo "release_check: occnl refine $seq/voxels ($(ls "$seq"/voxels/*.label | wc -l) frames), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(date -u +%F)"
"$occnl" info "$seq" --check | grep '^voxel release' | cut -c1-160
run() {  # run FLAG...: wall seconds of one refine
    rm -rf "$out/refined"
    local t0 t1
    t0=$(date +%s.%N)
    "$occnl" refine "$seq/voxels" "$seq" "$out/refined" "$@" > /dev/null
    t1=$(date +%s.%N)
    echo "$t1 - $t0" | bc
}
with=() without=()
for ((i = 0; i < repeats; ++i)); do
    without+=("$(run --allow-shifted-voxels)")
    with+=("$(run)")
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
printf 'without the check (--allow-shifted-voxels): %s s\n' "${without[*]}"
printf 'with the check (default):                   %s s\n' "${with[*]}"
mw=$(median "${with[@]}") mo=$(median "${without[@]}")
printf 'median %.2f s / %.2f s: ratio %.3f, the check costs %.2f s\n' "$mw" "$mo" \
    "$(echo "$mw / $mo" | bc -l)" "$(echo "$mw - $mo" | bc -l)"
rm -rf "$out/refined"
