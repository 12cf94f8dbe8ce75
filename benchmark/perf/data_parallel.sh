#!/usr/bin/env bash
# Data-parallel training as a user runs it (docs/scale-out.md): `occnl-train` on the same frames
# as 1 process (the reference) and as 2 processes over c10d Gloo on localhost (RANK / WORLD_SIZE),
# one thread each, interleaved, whole processes timed (start-up, loading, rendezvous and the
# final checkpoint included). Prints per repeat the wall time, the samples/s of all processes
# together (log.json) and the all-reduce milliseconds per step, then the medians, the spread and
# the ratios 2 vs 1 process.
#   benchmark/perf/data_parallel.sh [PACK KITTI_ROOT] [--repeats 3] [--epochs 2] [--frames 16]
# Defaults: the demo's pack and dataset (scripts/demo.sh). Scratch goes to a temporary directory.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${OCCNL_BUILD_DIR:-$root/build}
pack=$root/out/demo/pack-occnl-v1
kitti=$root/out/demo/kitti
repeats=3 epochs=2 frames=16 downsample=2
args=()
while (($#)); do
    case $1 in
        --repeats) repeats=$2; shift 2 ;;
        --epochs) epochs=$2; shift 2 ;;
        --frames) frames=$2; shift 2 ;;
        --downsample) downsample=$2; shift 2 ;;
        *) args+=("$1"); shift ;;
    esac
done
if ((${#args[@]} == 2)); then pack=${args[0]}; kitti=${args[1]}; fi
[[ -f $pack/manifest.json ]] || { echo "data_parallel.sh: $pack is not a pack (run scripts/demo.sh, or give PACK KITTI_ROOT)" >&2; exit 1; }
train=$build/trainer/occnl-train
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cat > "$work/config.yaml" <<EOF
name: data-parallel-bench
data: {train_variant: refined, train_sequences: [0], valid_sequences: [], downsample: $downsample,
       workers: 0, max_train_frames: $frames, flip: true}
train: {epochs: $epochs, batch_size: 1, lr: 0.001, threads: 1, lr_steps: [100]}
EOF
echo "data_parallel: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores, $(date -u +%F)"
echo "data_parallel: occnl-train, LMSCNet-SS at the pack grid / $downsample, batch 1 per process, 1 thread each, $frames frames x $epochs epochs"
printf '%-9s %6s %9s %11s %13s\n' processes repeat "wall s" "samples/s" "all-reduce ms"

# One run: prints "wall samples_per_second sync_ms_per_step" (the last epoch's, as log.json has it).
run() {
    local n=$1 out=$work/run-$1-$2 port
    port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
    local common=(--config "$work/config.yaml" --pack "$pack" --input "$kitti" --out "$out")
    local t0 t1
    t0=$(date +%s.%N)
    if ((n == 1)); then
        OMP_NUM_THREADS=1 "$train" "${common[@]}" > "$out.log" 2>&1
    else
        local pids=()
        for ((r = 0; r < n; ++r)); do
            RANK=$r WORLD_SIZE=$n LOCAL_RANK=$r MASTER_ADDR=127.0.0.1 MASTER_PORT=$port OMP_NUM_THREADS=1 \
                "$train" "${common[@]}" > "$out.rank$r.log" 2>&1 &
            pids+=($!)
        done
        for p in "${pids[@]}"; do wait "$p"; done
    fi
    t1=$(date +%s.%N)
    python3 - "$out/log.json" "$t0" "$t1" <<'PY'
import json, sys
log = json.load(open(sys.argv[1]))
e = log["epochs"][-1]
sync = 1e3 * e.get("sync_seconds", 0.0) / max(1, e.get("steps", 1))
print(f"{float(sys.argv[3]) - float(sys.argv[2]):.2f} {e['samples_per_second']:.3f} {sync:.2f}")
PY
}

declare -A wall rate sync
for ((i = 1; i <= repeats; ++i)); do
    for n in 1 2; do
        read -r w s a < <(run "$n" "$i")
        wall[$n]+="$w " rate[$n]+="$s " sync[$n]+="$a "
        printf '%-9s %6s %9s %11s %13s\n' "$n" "$i" "$w" "$s" "$a"
    done
done
python3 - "${wall[1]}" "${wall[2]}" "${rate[1]}" "${rate[2]}" "${sync[2]}" <<'PY'
import statistics as st, sys
w1, w2, r1, r2, a2 = ([float(x) for x in s.split()] for s in sys.argv[1:])
def show(name, v, unit):
    print(f"{name:<28} median {st.median(v):8.2f} {unit}  (min {min(v):.2f}, max {max(v):.2f})")
show("1 process: wall", w1, "s")
show("2 processes: wall", w2, "s")
show("1 process: samples/s", r1, "")
show("2 processes: samples/s", r2, "")
show("2 processes: all-reduce", a2, "ms/step")
print(f"ratio 2 vs 1 process: samples/s x{st.median(r2) / st.median(r1):.2f}, "
      f"wall x{st.median(w2) / st.median(w1):.2f} (same frames and epochs)")
PY
