#!/usr/bin/env bash
# The checks CI runs besides the test suite (scripts/test.sh runs this one when OCCNL_CHECKS=1):
#   1. format: clang-format --dry-run -Werror over every C++ file of the tree (.clang-format);
#   2. sanitizers: a Debug build of libocc, the occnl tool and libocc's tests with AddressSanitizer
#      and UndefinedBehaviorSanitizer, and those tests run under them (any report fails).
#   OCCNL_SAN_BUILD_DIR   the sanitizer build directory (default: <repo>/build-sanitize)
#   OCCNL_CHECKS_ONLY     "format" or "sanitize" to run one of the two
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
san_dir=${OCCNL_SAN_BUILD_DIR:-$root/build-sanitize}
only=${OCCNL_CHECKS_ONLY:-}
cd "$root"

if [[ -z "$only" || "$only" == format ]]; then
    mapfile -t files < <(git ls-files '*.cpp' '*.hpp')
    log=$(mktemp)
    if ! clang-format --dry-run -Werror "${files[@]}" 2> "$log"; then
        grep -E '^[^ ].*(warning|error):' "$log" | cut -d: -f1 | sort -u |
            sed 's/^/check: not clang-formatted (run clang-format -i on it): /' >&2
        rm -f "$log"
        exit 1
    fi
    rm -f "$log"
    echo "check: format: ${#files[@]} files clang-formatted"
fi

if [[ -z "$only" || "$only" == sanitize ]]; then
    # The build directory is this script's own: new, empty, or a CMake build. Anything else
    # (a user's folder given as OCCNL_SAN_BUILD_DIR) is refused and left as it is.
    if [[ -e "$san_dir" && ! -f "$san_dir/CMakeCache.txt" ]] &&
        [[ ! -d "$san_dir" || -n "$(ls -A "$san_dir")" ]]; then
        echo "check: $san_dir: exists and is not a build directory (no CMakeCache.txt); choose another OCCNL_SAN_BUILD_DIR" >&2
        exit 1
    fi
    mkdir -p "$san_dir"
    if [[ ! -f "$san_dir/CMakeCache.txt" ]]; then
        cmake -S "$root" -B "$san_dir" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DOCCNL_SANITIZE=ON \
            -DOCCNL_BUILD_TRAINER=OFF -DOCCNL_BUILD_BENCHMARKS=OFF \
            -DOCCNL_WERROR=OFF > "$san_dir/configure.log" 2>&1 || {
            cat "$san_dir/configure.log" >&2
            exit 1
        }
    fi
    # Warnings are the main build's business (-Werror there): GCC's instrumentation adds
    # sign-conversion warnings of its own to code that builds clean without it.
    cmake --build "$san_dir" --parallel "$(nproc)"
    export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_stack_use_after_return=1}
    export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
    # The strace kill tests (Safety.*KilledAtAnyRename*) are left to the main build: LeakSanitizer
    # stops the world with ptrace at exit, which fails under strace's ptrace and turns a finished
    # run into an error; the code they drive runs under the sanitizers in the other tool tests.
    ctest --test-dir "$san_dir" --output-on-failure --parallel "$(nproc)" -E 'KilledAtAnyRename'
    echo "check: sanitizers: libocc's tests pass under ASan + UBSan"
fi
