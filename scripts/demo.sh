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
"$root/scripts/setup.sh"
occnl="$build_dir/tools/occnl"
echo "demo: $("$occnl" --version)"

kitti="$demo_dir/kitti"
echo
echo "demo: [1/5] synthetic SemanticKITTI: sequences 00 (train) and 08 (valid), $scans scans each ($preset preset)"
mkdir -p "$demo_dir"
"$occnl" synth "$kitti" --sequence 00 --scans "$scans" --seed 1 --preset "$preset" --force
"$occnl" synth "$kitti" --sequence 08 --scans "$scans" --seed 8 --preset "$preset" --force > "$demo_dir/synth-08.log"
head -n 2 "$demo_dir/synth-08.log"

echo
echo "demo: [2/5] validating sequence 08 with the SemanticKITTI readers"
"$occnl" info "$kitti/sequences/08" --check > "$demo_dir/info-08.log"
head -n 8 "$demo_dir/info-08.log"

frames=${OCCNL_DEMO_FRAMES:-0:45}
echo
echo "demo: [3/5] voxelizing sequence 08, frames $frames, with the official rules (mild = SemanticKITTI's voxels/)"
"$occnl" voxelize "$kitti/sequences/08" "$kitti/sequences/08/voxels" --preset mild --frames "$frames"
"$occnl" voxelize "$kitti/sequences/08" "$demo_dir/voxels-08-moderate" --preset moderate --frames "$frames"

echo
echo "demo: [4/5] refining the mild labels (removing the trails of moving objects)"
"$occnl" refine "$kitti/sequences/08/voxels" "$kitti/sequences/08" "$demo_dir/voxels-08-refined"

echo
echo "demo: [5/5] scoring the released-style (mild) labels as if they were predictions against the"
echo "demo:       refined labels, with the official SSC metric: what the trails cost"
pred="$demo_dir/pred-mild/sequences/08/predictions"
rm -rf "$demo_dir/pred-mild" && mkdir -p "$pred"
cp "$kitti/sequences/08/voxels"/*.label "$pred"/
"$occnl" eval --dataset "$kitti" --predictions "$demo_dir/pred-mild" --sequences 08 \
    --labels "$demo_dir/voxels-08-refined" --output "$demo_dir/scores-mild/" > "$demo_dir/eval-mild.log"
grep -E '^(completion IoU|mIoU)' "$demo_dir/eval-mild.log" | sed 's/^/demo:   /'

echo
echo "demo: done. The dataset is in $kitti (SemanticKITTI layout, truth/ holds the true object boxes);"
echo "demo: voxel frames in $kitti/sequences/08/voxels (mild) and $demo_dir/voxels-08-{moderate,refined};"
echo "demo: scores in $demo_dir/scores-mild/ (scores.json, official scores.txt)."
echo "demo: not built yet: noisy packs, training."
