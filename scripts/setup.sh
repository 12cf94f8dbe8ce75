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
build_type=${OCCNL_BUILD_TYPE:-Release}
werror=${OCCNL_WERROR:-OFF}

packages=(
    cmake ninja-build g++ pkg-config git
    libeigen3-dev libpcl-dev libopencv-dev libassimp-dev      # the user's four
    libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libzstd-dev libtbb-dev libgtest-dev
    libtorch-dev                                               # trainer only
    python3 python3-numpy python3-zstandard                    # interop helpers and their tests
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
generator=()
if [[ ! -f "$build_dir/CMakeCache.txt" ]]; then generator=(-G Ninja); fi
cmake -S "$root" -B "$build_dir" "${generator[@]}" -DCMAKE_BUILD_TYPE="$build_type" \
    -DOCCNL_WERROR="$werror" > "$build_dir/configure.log" 2>&1 || {
    cat "$build_dir/configure.log" >&2
    exit 1
}
cmake --build "$build_dir" --parallel "$(nproc)"
