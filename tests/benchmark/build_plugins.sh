#!/usr/bin/env bash
# The plugin tests' fixture: installs the built OccNL into OUT/prefix, then builds the example
# leaderboard plugin (benchmark/leaderboard/plugin-example) and the sandbox test's hostile plugin
# (tests/benchmark/escape-plugin) against that installed package, as a submitter would.
#   build_plugins.sh BUILD_DIR OUT_DIR SOURCE_DIR
set -euo pipefail
build=$1 out=$2 src=$3
rm -rf "$out"
mkdir -p "$out"
cmake --install "$build" --prefix "$out/prefix" > "$out/install.log"
for p in "$src/benchmark/leaderboard/plugin-example" "$src/tests/benchmark/escape-plugin"; do
    name=$(basename "$p")
    cmake -S "$p" -B "$out/build-$name" -G Ninja -DCMAKE_PREFIX_PATH="$out/prefix" \
        -DCMAKE_BUILD_TYPE=Release > "$out/$name.log" 2>&1 || { cat "$out/$name.log"; exit 1; }
    cmake --build "$out/build-$name" >> "$out/$name.log" 2>&1 || { cat "$out/$name.log"; exit 1; }
done
cp "$out/build-plugin-example/gce.so" "$out/build-escape-plugin/escape.so" "$out/"
echo "plugins: $out/gce.so $out/escape.so (built against $out/prefix)"
