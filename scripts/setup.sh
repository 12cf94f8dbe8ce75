#!/usr/bin/env bash
# Installs what OccNL needs on Debian 12 (only the packages that are missing), then configures and
# builds. Idempotent and fast when nothing changed.
#   OCCNL_BUILD_DIR   build directory (default: <repo>/build)
#   OCCNL_BUILD_TYPE  CMake build type (default: Release)
#   OCCNL_WERROR      ON to turn warnings into errors (CI does)
#   OCCNL_NO_BUILD    1 to install packages only
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir=${OCCNL_BUILD_DIR:-$root/build}
# Options are passed only when asked for (or on the first configure), so that re-running never
# flips a configured build and triggers a full rebuild.
options=()
[[ -n "${OCCNL_BUILD_TYPE:-}" ]] && options+=(-DCMAKE_BUILD_TYPE="$OCCNL_BUILD_TYPE")
[[ -n "${OCCNL_WERROR:-}" ]] && options+=(-DOCCNL_WERROR="$OCCNL_WERROR")

packages=(
    cmake ninja-build g++ pkg-config git
    libeigen3-dev libpcl-dev libopencv-dev libassimp-dev      # the user's four
    libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libzstd-dev libtbb-dev libgtest-dev
    libpng-dev                                                 # image_2 (occ::io)
    libtorch-dev                                               # trainer only
    libgloo-dev                                                # multi-process training (c10d Gloo)
    slurm-wlm munge                                            # the Slurm tests (a localhost cluster)
    python3 python3-numpy python3-yaml python3-zstandard       # interop helpers and their tests
    python3-torch                                              # independent loss oracles (tests)
    python3-scipy python3-torchvision                          # ProtoOcc oracles: Hungarian, ResNet (tests)
    libopenblas0-pthread                                       # fast BLAS for LibTorch on CPU (4x)
    libgoogle-perftools-dev                                    # tcmalloc for the trainer (1.2-2x)
    bubblewrap                                                 # occnl-bench submit --sandbox
    strace                                                     # the kill tests (tests/pack/SafetyToolTest.cpp)
    clang-format                                               # the format check (scripts/check.sh)
    chromium-headless-shell                                    # the leaderboard page's browser test
)

missing=()
for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} > 0)); then
    echo "setup: installing ${#missing[@]} Debian package(s): ${missing[*]}" >&2
    sudo=""
    if [[ $(id -u) -ne 0 ]]; then sudo="sudo"; fi
    export DEBIAN_FRONTEND=noninteractive
    # A fresh machine has no package lists; refresh them before installing.
    $sudo apt-get update -q
    $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

[[ "${OCCNL_NO_BUILD:-0}" == 1 ]] && exit 0

mkdir -p "$build_dir"
if [[ ! -f "$build_dir/CMakeCache.txt" ]]; then
    options+=(-G Ninja)
    [[ -z "${OCCNL_BUILD_TYPE:-}" ]] && options+=(-DCMAKE_BUILD_TYPE=Release)
fi
cmake -S "$root" -B "$build_dir" "${options[@]}" > "$build_dir/configure.log" 2>&1 || {
    cat "$build_dir/configure.log" >&2
    exit 1
}
cmake --build "$build_dir" --parallel "$(nproc)"
