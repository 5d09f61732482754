#!/usr/bin/env bash
# `cmake --install` into a fresh prefix, then configure and build a consumer
# project against it with find_package(toonbake) and run it on a baked file.
#   install_test.sh BUILD_DIR SOURCE_DIR WORK_DIR TOONBAKE_CLI
set -euo pipefail
build=$1 src=$2 work=$3 cli=$4
rm -rf "$work" && mkdir -p "$work"
cmake --install "$build" --prefix "$work/prefix" >/dev/null
test -f "$work/prefix/include/toonbake/renderer.h"
test -f "$work/prefix/lib/cmake/toonbake/toonbakeConfig.cmake"
cmake -S "$src/tests/install_consumer" -B "$work/consumer" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/consumer" >/dev/null
"$cli" fixture vr-level -o "$work/level.glb"
"$cli" bake "$work/level.glb" -o "$work/level_baked.glb" -q
out=$("$work/consumer/consumer" "$work/level_baked.glb")
# Expected: inspect's meshes, and its static draw calls + the screen-outline pass (all in view).
expected=$("$cli" inspect --json "$work/level_baked.glb" |
  python3 -c 'import json,sys; f=json.load(sys.stdin); print("meshes %d drawCalls %d" % (f["meshes"], f["drawCalls"] + 1))')
echo "consumer: $out; expected: $expected"
[ "$out" = "$expected" ]
