#!/usr/bin/env bash
# The methods' behaviour under heavy noise, as a user runs them: every method trained with the
# same configuration, steps and seed (trainer/configs/cpu-methods.yaml: asym-90, 64 x 64 x 8) and
# its predictions scored by `occnl eval` against the refined labels. A benchmark run, not a test.
#   benchmark/perf/methods_asym90.sh PACK KITTI_ROOT OUT [SEEDS...]     (default seed: 1)
# Defaults: the demo's pack and dataset (scripts/demo.sh), out/bench-methods.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${OCCNL_BUILD_DIR:-$root/build}
pack=${1:-$root/out/demo/pack-occnl-v1}
kitti=${2:-$root/out/demo/kitti}
out=${3:-$root/out/bench-methods}
shift $(( $# < 3 ? $# : 3 ))
seeds=("${@:-1}")
# OUT is this script's own: a non-empty folder without its marker is refused.
source "$root/benchmark/perf/own_out.sh"
own_out "$out" methods-asym90
printf '%-8s %4s %9s %9s %9s %8s\n' method seed "IoU %" "mIoU %" "wall s" "s/epoch"
for seed in "${seeds[@]}"; do
    sed "s/^  seed: 1$/  seed: $seed/" "$root/trainer/configs/cpu-methods.yaml" > "$out/config-$seed.yaml"
    for method in base agce anl jal vbl sntd dpr-occ; do
        run="$out/$method-seed$seed"
        rm -rf "$run"
        flag=()
        [[ $method != dpr-occ ]] && flag=(--method "$method")
        start=$(date +%s.%N)
        "$build/trainer/occnl-train" --config "$out/config-$seed.yaml" "${flag[@]}" --pack "$pack" \
            --input "$kitti" --out "$run" --predict > "$run.log" 2>&1
        end=$(date +%s.%N)
        "$build/tools/occnl" eval --dataset "$kitti" --predictions "$run/predictions" --sequences 08 \
            --labels "$pack" --output "$run/scores/" > "$run/scores.log"
        iou=$(awk '/^completion IoU/ {print $3}' "$run/scores.log")
        miou=$(awk '/^mIoU/ {print $2}' "$run/scores.log")
        awk -v m="$method" -v s="$seed" -v i="$iou" -v u="$miou" -v a="$start" -v b="$end" \
            'BEGIN { printf "%-8s %4s %9s %9s %9.1f %8.2f\n", m, s, i, u, b - a, (b - a) / 40 }'

    done
done
