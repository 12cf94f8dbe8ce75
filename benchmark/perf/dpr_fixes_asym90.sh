#!/usr/bin/env bash
# Issue #28's evidence, as a user runs it: DPR-Occ and the base method on the demo pack's asym-90
# (trainer/configs/cpu-methods.yaml), first with every setting as it was before the fixes, then
# with the fixes added one at a time:
#   before      train.ema_buffers average, no ramp, d 0.97; lr x0.1 from 32; gamma 2 a epoch; bank
#               0.01 a step; prototype top-K over all classes; L_NL clamped; CE weight 1
#   +teacher    the teacher copies the student's BatchNorm statistics, Mean Teacher's ramp
#   +candidates the prototype top-K among classes that have a prototype
#   +schedules  the paper's schedule at twice its epochs (lr from 35, gamma 1, EMA horizon 8.33
#               epochs, bank horizon 0.83)
#   +balance    CE weight 10 (ProtoOcc's) and L_NL in log-sum-exp form: cpu-methods.yaml itself
# The base method depends only on the schedule and the CE weight, so it runs at before,
# +schedules and +balance. Every run validates every 2 epochs (student and teacher); the summary
# prints the teacher's and the student's IoU per validation, DPR-Occ's logged sets, and the final
# scores from `occnl eval` at the pack grid. A benchmark run, not a test.
#   benchmark/perf/dpr_fixes_asym90.sh [PACK KITTI_ROOT OUT [SEED]]
# Defaults: the demo's pack and dataset (scripts/demo.sh), out/bench-dpr-fixes, seed 1.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${OCCNL_BUILD_DIR:-$root/build}
pack=${1:-$root/out/demo/pack-occnl-v1}
kitti=${2:-$root/out/demo/kitti}
out=${3:-$root/out/bench-dpr-fixes}
seed=${4:-1}
# OUT is this script's own: a non-empty folder without its marker is refused.
source "$root/benchmark/perf/own_out.sh"
own_out "$out" dpr-fixes

# One configuration per step, each the previous one plus its fix (python3-yaml, a helper here).
python3 - "$root/trainer/configs/cpu-methods.yaml" "$out" "$seed" <<'EOF'
import sys, yaml
base = yaml.safe_load(open(sys.argv[1]))
out, seed = sys.argv[2], int(sys.argv[3])
steps = [
    ("before", {"train": {"lr_steps": [32], "ema_momentum": 0.97, "ema_ramp": False,
                          "ema_horizon_epochs": 0, "ema_buffers": "average"},
                "loss": {"ce_weight": 1.0},
                "method": {"gamma": 2, "proto_horizon_epochs": 0, "proto_topk": "all",
                           "nl_form": "clamp"}}),
    ("teacher", {"train": {"ema_buffers": "copy", "ema_ramp": True}}),
    ("candidates", {"method": {"proto_topk": "valid"}}),
    ("schedules", {"train": {"lr_steps": [35], "ema_horizon_epochs": 8.3334},
                   "method": {"gamma": 1, "proto_horizon_epochs": 0.83334}}),
    ("balance", {"loss": {"ce_weight": 10.0}, "method": {"nl_form": "logsumexp"}}),
]
config = base
config["train"].update({"seed": seed, "validate_every": 2, "threads": 1})
for name, change in steps:
    for section, keys in change.items():
        config[section].update(keys)
    with open(f"{out}/{name}.yaml", "w") as f:
        yaml.safe_dump(config, f, sort_keys=False)
EOF

train_one() {  # STEP METHOD
    local run="$out/$1-$2"
    rm -rf "$run"
    local start end
    start=$(date +%s.%N)
    # The configurations' own method section is DPR-Occ with its keys; --method would replace it
    # by the defaults, so only the base method is named.
    local flag=()
    [[ $2 == base ]] && flag=(--method base)
    "$build/trainer/occnl-train" --config "$out/$1.yaml" "${flag[@]}" --pack "$pack" \
        --input "$kitti" --out "$run" --predict > "$run.log" 2>&1
    end=$(date +%s.%N)
    "$build/tools/occnl" eval --dataset "$kitti" --predictions "$run/predictions" --sequences 08 \
        --labels "$pack" --output "$run/scores/" > "$run/scores.log"
    echo "$start $end" > "$run/wall"
}

runs=(before:dpr-occ before:base teacher:dpr-occ candidates:dpr-occ schedules:dpr-occ
      schedules:base balance:dpr-occ balance:base)
# Two at a time, one thread each (the machine's two cores).
for ((i = 0; i < ${#runs[@]}; i += 2)); do
    pids=()
    for r in "${runs[@]:i:2}"; do
        train_one "${r%%:*}" "${r##*:}" &
        pids+=($!)
    done
    for p in "${pids[@]}"; do wait "$p"; done
done

python3 - "$out" "${runs[@]}" <<'EOF'
import json, sys
out, runs = sys.argv[1], sys.argv[2:]
def scores(run):
    iou = miou = None
    for line in open(f"{out}/{run}/scores.log"):
        if line.startswith("completion IoU"): iou = float(line.split()[2])
        if line.startswith("mIoU"): miou = float(line.split()[1])
    return iou, miou
print("final scores (occnl eval, pack grid, valid 08):")
print(f"{'step':<11} {'method':<8} {'IoU %':>7} {'mIoU %':>7} {'wall s':>7}")
for r in runs:
    step, method = r.split(":")
    iou, miou = scores(f"{step}-{method}")
    a, b = map(float, open(f"{out}/{step}-{method}/wall").read().split())
    print(f"{step:<11} {method:<8} {iou:>7.2f} {miou:>7.2f} {b - a:>7.1f}")
print()
print("teacher vs student valid IoU % (training grid) by epoch, and DPR-Occ's sets:")
for r in runs:
    step, method = r.split(":")
    log = json.load(open(f"{out}/{step}-{method}/log.json"))
    epochs = log["epochs"] if isinstance(log, dict) else log
    cells = []
    for e in epochs:
        if "valid" in e:
            cells.append(f"{e['epoch']}:{100*e['valid_ema']['iou']:.0f}/{100*e['valid']['iou']:.0f}")
    print(f"{step}-{method}: " + " ".join(cells))
    if method == "dpr-occ":
        sets = []
        for e in epochs:
            t = e.get("terms", {})
            if "pl_size" in t:
                sets.append(f"{e['epoch']}:K{t['k']:.0f} PL{t['pl_size']:.1f}"
                            f" proto{t.get('proto_classes', float('nan')):.1f}")
        print("    " + " ".join(sets))
EOF
