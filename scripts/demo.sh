#!/usr/bin/env bash
# The main job on the embedded synthetic default: set-up + build, then every pipeline stage that
# exists so far, saying what each made. Output goes to ${OCCNL_DEMO_DIR:-<repo>/out/demo}.
#   OCCNL_DEMO_SCANS   scans per synthetic sequence (default 100)
#   OCCNL_DEMO_PRESET  synthetic preset (default standard)
#   OCCNL_DEMO_FRAMES  voxel frames to make, FIRST:LAST (default 0:45)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir=${OCCNL_BUILD_DIR:-$root/build}
demo_dir=${OCCNL_DEMO_DIR:-$root/out/demo}
scans=${OCCNL_DEMO_SCANS:-100}
preset=${OCCNL_DEMO_PRESET:-standard}
frames=${OCCNL_DEMO_FRAMES:-0:45}
"$root/scripts/setup.sh"
occnl="$build_dir/tools/occnl"
echo "demo: $("$occnl" --version)"

kitti="$demo_dir/kitti"
# score PRED_ROOT SEQUENCE OUT_DIR: official SSC metrics against the pack's refined labels.
score() {
    "$occnl" eval --dataset "$kitti" --predictions "$1" --sequences "$2" --labels "$pack" --output "$3/" --force \
        > "$3.log"
    grep -E '^(completion IoU|mIoU)' "$3.log" | sed 's/^/demo:   /'
}
pack="$demo_dir/pack-occnl-v1"
# The demo writes only into its own directory: one it made (marked; demos before the mark left
# synth-00.log), or a new or empty one.
if [[ -d $demo_dir && -n $(ls -A "$demo_dir") && ! -f $demo_dir/.occnl-demo && ! -f $demo_dir/synth-00.log ]]; then
    echo "demo: error: $demo_dir is not empty and not a demo directory (no .occnl-demo); set OCCNL_DEMO_DIR" >&2
    exit 1
fi
mkdir -p "$demo_dir"
touch "$demo_dir/.occnl-demo"
echo
echo "demo: [1/8] synthetic SemanticKITTI: sequences 00 (train) and 08 (valid), $scans scans each ($preset preset)"
rm -rf "$kitti"   # the demo's own, made again
"$occnl" synth "$kitti" --sequence 00 --scans "$scans" --seed 1 --preset "$preset" > "$demo_dir/synth-00.log"
"$occnl" synth "$kitti" --sequence 08 --scans "$scans" --seed 8 --preset "$preset" > "$demo_dir/synth-08.log"
head -n 2 "$demo_dir/synth-08.log" | sed 's/^/demo:   /'

echo
echo "demo: [2/8] validating sequence 08 with the SemanticKITTI readers"
"$occnl" info "$kitti/sequences/08" --check > "$demo_dir/info-08.log"
head -n 8 "$demo_dir/info-08.log" | sed 's/^/demo:   /'

echo
echo "demo: [3/8] voxelizing frames $frames of both sequences with the official rules into their voxels/"
echo "demo:       (what SemanticKITTI released: the mild trailing of 70 future scans)"
for seq in 00 08; do
    # occnl never writes into its input: the frames are made beside it, then moved into place.
    rm -rf "$demo_dir/voxels-$seq"
    "$occnl" voxelize "$kitti/sequences/$seq" "$demo_dir/voxels-$seq" --preset mild --frames "$frames" \
        > "$demo_dir/voxelize-$seq.log"
    mv "$demo_dir/voxels-$seq" "$kitti/sequences/$seq/voxels"
    head -n 1 "$demo_dir/voxelize-$seq.log" | sed 's/^/demo:   /'
done

echo
echo "demo: [4/8] building the OccNL v1 packs (refined, asym-0..90, trail-mild/moderate/severe)"
rm -rf "$pack"
"$occnl" pack build "$kitti" "$pack" --recipe "$root/benchmark/packs/occnl-v1.yaml" --sequences 00,08 \
    | sed 's/^/demo:   /'
"$occnl" pack verify "$pack" | sed 's/^/demo:   /'
"$occnl" pack info "$pack" > "$demo_dir/pack-info.log"
sed -n '/^variant /,/^$/p' "$demo_dir/pack-info.log" | sed 's/^/demo:   /'

echo
echo "demo: [5/8] figures: class distribution per noise rate, bird's-eye views, a mesh and the camera view"
"$occnl" pack stats "$pack" --plot "$demo_dir/class-distribution.png" --force > "$demo_dir/pack-stats.log"
first=${frames%%:*}
for variant in refined asym-50 trail-severe; do
    "$occnl" render "$pack" --variant "$variant" --sequence 00 --frame "${first:-0}" \
        --bev "$demo_dir/bev-00-$variant.png" --force > /dev/null
done
"$occnl" render "$pack" --variant refined --sequence 00 --frame "${first:-0}" --mesh "$demo_dir/frame-00.glb" --force \
    | sed 's/^/demo:   /'
# The first figure to check a calibration: the refined voxels over the frame's image_2 photo
# (P2 and Tr of calib.txt, occluded voxels left out).
"$occnl" render "$pack" --variant refined --sequence 00 --frame "${first:-0}" --input "$kitti" \
    --camera "$demo_dir/camera-00.png" --force | sed 's/^/demo:   /'
echo "demo:   $demo_dir/class-distribution.png, $demo_dir/bev-00-{refined,asym-50,trail-severe}.png, $demo_dir/camera-00.png"
# Where the noise lives: the realised clean -> noisy transition matrices the manifest records.
"$occnl" pack stats "$pack" --transitions --variants asym-50,trail-severe \
    --transitions-out "$demo_dir/transitions" --force > "$demo_dir/transitions.log"
grep -E '^(asym-50|trail-severe), train|^largest changes' "$demo_dir/transitions.log" \
    | sed 's/^/demo:   /'
echo "demo:   $demo_dir/transitions/{transitions.json,*.csv,*.png} (clean -> noisy matrices, log-scale heat maps)"

echo
echo "demo: [6/8] scoring the 50 % noisy training labels against the clean (refined) ones with the"
echo "demo:       official SSC metric: what the noise costs"
rm -rf "$demo_dir/pred-asym-50" "$demo_dir/export-asym-50"
"$occnl" pack export "$pack" "$demo_dir/export-asym-50" --variant asym-50 --sequences 00 > /dev/null
mkdir -p "$demo_dir/pred-asym-50/sequences/00"
mv "$demo_dir/export-asym-50/sequences/00/voxels" "$demo_dir/pred-asym-50/sequences/00/predictions"
score "$demo_dir/pred-asym-50" 00 "$demo_dir/scores-asym-50"

echo
echo "demo: [7/8] training LMSCNet (tiny CPU configuration: 64 x 64 x 8, a few epochs) on the 50 % noisy"
echo "demo:       labels of 00, validating on the refined labels of 08, and scoring its predictions"
run="$demo_dir/run-tiny"
rm -rf "$run"
"$build_dir/trainer/occnl-train" --config "$root/trainer/configs/tiny-cpu.yaml" --pack "$pack" --input "$kitti" \
    --out "$run" --predict | sed 's/^/demo:   /'
score "$run/predictions" 08 "$run/scores"

echo
echo "demo: [8/8] the paper's method under heavy noise: DPR-Occ against the base method on the 90 %"
echo "demo:       noisy labels (trainer/configs/cpu-methods.yaml: the paper's schedule at twice its"
echo "demo:       epochs, 40 with DPR-Occ's warm-up 24; the CE weighs 10 as in ProtoOcc), same steps and"
echo "demo:       seed, each scored by occnl eval (the other baselines: benchmark/perf/methods_asym90.sh;"
echo "demo:       what the comparison shows over seeds: docs/benchmark.md)"
for method in base dpr-occ; do
    mrun="$demo_dir/run-asym90-$method"
    rm -rf "$mrun"
    # The configuration's own method section is DPR-Occ with its warm-up scaled to 40 epochs.
    flag=()
    [[ $method == base ]] && flag=(--method base)
    "$build_dir/trainer/occnl-train" --config "$root/trainer/configs/cpu-methods.yaml" "${flag[@]}" \
        --pack "$pack" --input "$kitti" --out "$mrun" --predict > "$mrun.log"
    echo "demo:   $method:"
    score "$mrun/predictions" 08 "$mrun/scores"
done

echo
echo "demo: done. The dataset is in $kitti (SemanticKITTI layout; truth/ holds the true object boxes),"
echo "demo: the packs in $pack, figures and scores in $demo_dir, the training run in $run"
echo "demo: (config.yaml, log.json, checkpoints/, predictions/, scores/), the asym-90 runs in $demo_dir/run-asym90-*."
echo "demo: every table row of the paper, with a report beside the paper's numbers: scripts/reproduce.sh"
echo "demo: (the cpu-small profile on this synthetic default, or the paper profile on a SemanticKITTI root)."
