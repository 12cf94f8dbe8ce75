#!/usr/bin/env bash
# One command from raw SemanticKITTI to the report beside the paper's tables:
#   scripts/reproduce.sh [KITTI_ROOT]        (from a source tree: sets up and builds first)
#   occnl-reproduce [KITTI_ROOT]             (installed: the programs beside it, out in ./)
# With KITTI_ROOT (the dataset root holding sequences/00..21): builds the OccNL v1 packs from the
# raw scans (the dataset is only read), trains every table row under the `paper` profile (a GPU:
# profile device cuda) and writes the report. Without it: the `cpu-small` profile on the synthetic
# default (two synthetic sequences made here, Tables I-III with three seeds each: 123 runs, the
# wall time measured in docs/benchmark.md), and it says so. Re-running resumes: finished rows are kept, interrupted ones continue
# from their checkpoints.
#   OCCNL_REPRO_DIR      where everything goes (default <repo>/out/reproduce[-kitti])
#   OCCNL_REPRO_PROFILE  profile (default paper with KITTI_ROOT, cpu-small without)
#   OCCNL_REPRO_TABLES   tables (default "all" with KITTI_ROOT, "I II III" without)
#   OCCNL_REPRO_JOBS     rows at a time (default 1 with KITTI_ROOT, 2 without)
#   OCCNL_REPRO_SCANS, OCCNL_REPRO_PRESET, OCCNL_REPRO_FRAMES
#                        the synthetic default's scans per sequence (100), preset (standard) and
#                        voxel frames (0:45), without KITTI_ROOT
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
if [[ -f $here/setup.sh && -f $here/../CMakeLists.txt ]]; then
    # A source tree: set up and build, then its programs and recipe; output under out/.
    root=$(cd "$here/.." && pwd)
    build_dir=${OCCNL_BUILD_DIR:-$root/build}
    occnl="$build_dir/tools/occnl"
    bench="$build_dir/benchmark/occnl-bench"
    recipe=(--recipe "$root/benchmark/packs/occnl-v1.yaml")
    out_base=$root/out
    setup=("$root/scripts/setup.sh")
else
    # Installed (occnl-reproduce): the programs beside it, their installed recipe and data;
    # output under the current directory.
    occnl="$here/occnl"
    bench="$here/occnl-bench"
    recipe=()
    out_base=$PWD
    setup=(true)
fi
kitti=${1:-}
if [[ -n $kitti ]]; then
    [[ -d $kitti/sequences ]] || { echo "reproduce: $kitti: no sequences/ (not a SemanticKITTI root)" >&2; exit 1; }
    out=${OCCNL_REPRO_DIR:-$out_base/reproduce-kitti}
    profile=${OCCNL_REPRO_PROFILE:-paper}
    tables=${OCCNL_REPRO_TABLES:-all}
    jobs=${OCCNL_REPRO_JOBS:-1}
else
    out=${OCCNL_REPRO_DIR:-$out_base/reproduce}
    profile=${OCCNL_REPRO_PROFILE:-cpu-small}
    tables=${OCCNL_REPRO_TABLES:-I II III}
    jobs=${OCCNL_REPRO_JOBS:-2}
fi
# OUT is this script's own: a non-empty folder without its marker is someone else's, and refused.
marker="$out/.occnl-reproduce"
if [[ -d $out && -n $(ls -A "$out") && ! -f $marker ]]; then
    echo "reproduce: $out holds files this script did not write; set OCCNL_REPRO_DIR to another folder" >&2
    exit 1
fi
"${setup[@]}"
mkdir -p "$out"
touch "$marker"
pack="$out/pack-occnl-v1"

if [[ -z $kitti ]]; then
    echo "reproduce: no KITTI_ROOT given: profile $profile on the synthetic default (two synthetic"
    echo "reproduce: sequences, 00 for training and 08 for validation). These are not the paper's"
    echo "reproduce: data, backbone or grid; the report says so. Give a SemanticKITTI root for the real run."
    kitti="$out/kitti"
    if [[ ! -f $kitti/.occnl-reproduce-done ]]; then
        rm -rf "$kitti"   # this script's own, unfinished
        scans=${OCCNL_REPRO_SCANS:-100} preset=${OCCNL_REPRO_PRESET:-standard}
        "$occnl" synth "$kitti" --sequence 00 --scans "$scans" --seed 1 --preset "$preset" > "$out/synth-00.log"
        "$occnl" synth "$kitti" --sequence 08 --scans "$scans" --seed 8 --preset "$preset" > "$out/synth-08.log"
        for seq in 00 08; do
            # occnl never writes into its input: made beside it, then moved into place.
            "$occnl" voxelize "$kitti/sequences/$seq" "$out/voxels-$seq" --preset mild \
                --frames "${OCCNL_REPRO_FRAMES:-0:45}" > "$out/voxelize-$seq.log"
            mv "$out/voxels-$seq" "$kitti/sequences/$seq/voxels"
        done
        touch "$kitti/.occnl-reproduce-done"
    fi
    sequences=(--sequences 00,08)
else
    sequences=()
fi

if [[ ! -f $pack/manifest.json ]]; then
    echo "reproduce: building the OccNL v1 packs in $pack"
    "$occnl" pack build "$kitti" "$pack" "${recipe[@]}" "${sequences[@]}"
fi
"$occnl" pack verify "$pack"

results="$out/results-$profile"
read -r -a table_args <<< "$tables"
echo "reproduce: training the rows of tables ${tables} under profile $profile ($jobs at a time)"
status=0
"$bench" run "${table_args[@]}" --profile "$profile" --pack "$pack" --input "$kitti" \
    --results "$results" --jobs "$jobs" || status=$?
"$bench" report "$results" --out "$out/report-$profile" --force
echo "reproduce: report in $out/report-$profile/report.md (and .html, .tex, plots/)"
exit $status
