#!/usr/bin/env bash
# The installed-package test (docs/building.md "Packages"): makes the .deb with CPack, unpacks it
# into a throw-away root, checks its declared dependencies against the libraries its programs
# link, then runs a user's whole flow from the unpacked files alone: synth -> info --check ->
# voxelize -> pack build (the installed default recipe) -> a smoke training row (occnl-bench, the
# installed tables and profiles) -> eval, the Python reader and dataset from the installed module,
# the example method plugin built against the installed CMake package, and occnl-reproduce (Table
# I under the smoke profile on a small synthetic default). The flow runs in a
# bubblewrap namespace in which the source and build trees are empty directories and no OCCNL_*
# variable is set, from a directory outside both.
#   installed_flow.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(cd "$1" && pwd) src=$(cd "$2" && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/occnl-installed.XXXXXX")
trap 'rm -rf "$work"' EXIT
say() { echo "installed_flow: $*"; }
fail() { echo "installed_flow: FAILED: $*" >&2; exit 1; }

# 1. The package, as `cmake --build BUILD --target package` makes it (cpack on the built tree).
(cd "$work" && cpack --config "$build/CPackConfig.cmake" -B "$work/cpack" > "$work/cpack.log" 2>&1) ||
    { cat "$work/cpack.log"; fail "cpack"; }
deb=$(ls "$work"/cpack/occnl_*.deb)
say "built $(basename "$deb") ($(du -h "$deb" | cut -f1))"
root="$work/root"
dpkg-deb -x "$deb" "$root"
for f in usr/bin/occnl usr/bin/occnl-train usr/bin/occnl-bench usr/bin/occnl-reproduce \
         usr/share/occnl/semantic-kitti.yaml \
         usr/share/occnl/packs/occnl-v1.yaml usr/share/occnl/benchmark/tables/table1.yaml \
         usr/share/occnl/benchmark/profiles/smoke.yaml usr/share/occnl/benchmark/reference/paper.yaml \
         usr/share/occnl/trainer-configs/tiny-cpu.yaml usr/lib/python3/dist-packages/occnl_pack/__init__.py \
         usr/lib/python3/dist-packages/occnl_pack/torch.py \
         usr/share/occnl/benchmark/leaderboard/plugin-example/CMakeLists.txt; do
    [[ -f $root/$f ]] || fail "the package has no $f"
done
viz=$(find "$root/usr/lib" -name occnl-viz.so)
[[ -n $viz ]] || fail "the package has no occnl-viz.so"

# 2. Depends names the package of every library the programs and the plug-in link.
depends=$(dpkg-deb -f "$deb" Depends | tr -d ' ' | tr ',' '\n' | sed 's/(.*//')
ldconfig -p > "$work/ldconfig.txt"
for elf in "$root"/usr/bin/occnl "$root"/usr/bin/occnl-train "$root"/usr/bin/occnl-bench "$viz"; do
    if readelf -d "$elf" | grep -qE 'R(UN)?PATH'; then fail "$(basename "$elf") has an RPATH"; fi
    for lib in $(readelf -d "$elf" | sed -n 's/.*NEEDED.*\[\(.*\)\]/\1/p'); do
        path=$(awk -v l="$lib" '$1 == l && !found {print $NF; found = 1}' "$work/ldconfig.txt")
        [[ -n $path ]] || fail "$(basename "$elf") needs $lib, which is not installed here"
        # The package shipping it in that directory (/lib or /usr/lib alike: usrmerge).
        pkg=$(dpkg -S "*/$(basename "$(dirname "$path")")/$lib" 2>/dev/null | sed -n '1s/[:,].*//p')
        [[ -n $pkg ]] || fail "no Debian package ships $lib (needed by $(basename "$elf"))"
        grep -qx "$pkg" <<< "$depends" || fail "$(basename "$elf") needs $lib of $pkg; Depends lacks it"
    done
done
say "Depends covers every library the programs link"

# 3. The flow, with the source and build trees hidden.
cat > "$work/flow.sh" <<'FLOW'
set -euo pipefail
cd "$WORK"
[[ ! -e $SRC/CMakeLists.txt && ! -e $BUILD/CMakeCache.txt ]] || { echo "the trees are visible" >&2; exit 1; }
export PATH="$ROOT/usr/bin:$PATH" PYTHONPATH="$ROOT/usr/lib/python3/dist-packages"
[[ $(command -v occnl) == "$ROOT/usr/bin/occnl" ]]
k=kitti
occnl synth $k --sequence 00 --scans 30 --seed 1 --preset tiny > synth-00.log
occnl synth $k --sequence 08 --scans 30 --seed 8 --preset tiny > synth-08.log
occnl info $k/sequences/08 --check > info.log
for s in 00 08; do
    occnl voxelize $k/sequences/$s voxels-$s --preset mild --frames 0:10 > voxelize-$s.log
    mv voxels-$s $k/sequences/$s/voxels
done
occnl pack build $k pack --sequences 00,08 --variants asym-50 > pack.log
grep -q "\"$ROOT/usr/share/occnl/packs/occnl-v1.yaml\"" pack/manifest.json
occnl pack verify pack > verify.log
occnl render pack --variant refined --sequence 00 --frame 0 --bev bev.png > render.log
occnl-bench run I --profile smoke --pack pack --input $k --results bench --rows I/asym-50 \
    --keep-predictions > bench.log
occnl-bench report bench --out report > report.log
pred=$(dirname "$(find bench -path '*predictions/sequences/08' -type d | head -n1)")
pred=$(dirname "$pred")
occnl eval --dataset $k --predictions "$pred" --sequences 08 --labels pack --output scores/ > eval.log
grep -E '^completion IoU' eval.log
python3 -m occnl_pack pack --variant asym-50 --sequence 00 --frame 0 --verify > reader.log
python3 -c "
from occnl_pack.torch import PackDataset
ds = PackDataset('pack', 'asym-50', 'train', 'kitti', downsample=2)
x, y = ds[0]
assert tuple(x.shape) == (16, 128, 128) and tuple(y.shape) == (128, 128, 16), (x.shape, y.shape)
print('PackDataset', len(ds), 'frames', tuple(x.shape), tuple(y.shape))" > dataset.log
# The one-command reproduction, installed: a small synthetic default and Table I's smoke rows.
mkdir repro && (cd repro && OCCNL_REPRO_SCANS=30 OCCNL_REPRO_PRESET=tiny OCCNL_REPRO_FRAMES=0:10 \
    OCCNL_REPRO_PROFILE=smoke OCCNL_REPRO_TABLES=I occnl-reproduce > ../reproduce.log 2>&1)
[[ -s repro/reproduce/report-smoke/report.md ]]
ex=$ROOT/usr/share/occnl/benchmark/leaderboard/plugin-example
cmake -S "$ex" -B plugin-build -G Ninja -DCMAKE_PREFIX_PATH="$ROOT/usr" -DCMAKE_BUILD_TYPE=Release > plugin.log 2>&1 ||
    { cat plugin.log >&2; exit 1; }
cmake --build plugin-build >> plugin.log 2>&1 || { cat plugin.log >&2; exit 1; }
[[ -f plugin-build/gce.so ]]
FLOW
hide=(--tmpfs "$src")
[[ $build == "$src"/* ]] || hide+=(--tmpfs "$build")
env -i HOME="$work" PATH=/usr/bin:/bin LANG=C.UTF-8 WORK="$work" ROOT="$root" SRC="$src" BUILD="$build" \
    bwrap --ro-bind / / --dev /dev --proc /proc "${hide[@]}" --bind "$work" "$work" --chdir "$work" \
    bash "$work/flow.sh" || {
    for l in "$work"/*.log; do echo "== $l"; tail -n 20 "$l"; done
    fail "the flow from the installed files"
}
head -n 1 "$work/pack.log" | sed 's/^/installed_flow: /'
sed 's/^/installed_flow: /' "$work/dataset.log"
# What each step made, from the installed files alone.
[[ -s $work/bev.png && -s $work/report/report.md ]] || fail "no BEV figure or report"
grep -q "asym-50" "$work/report/report.md" || fail "the report has no asym-50 row"
grep -q "verified" "$work/reader.log" || fail "the installed Python reader did not verify the frame"
grep -q "asym-90" "$work/repro/reproduce/report-smoke/report.md" || fail "occnl-reproduce's report has no asym-90 row"
say "passed: synth, info, voxelize, pack build, render, occnl-bench run + report, eval, occnl_pack, occnl-reproduce, the plugin"
