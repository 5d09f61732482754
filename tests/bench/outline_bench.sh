#!/usr/bin/env bash
# outline_bench.sh — outline-normal throughput and memory, beside gltfpack's normal generation.
#
#   bash tests/bench/outline_bench.sh BUILD_DIR [RUNS=5]
#
# Inputs (in a temporary directory): a generated torus of >= 1M triangles (outline_bench torus)
# and ../shared/assets/godot-demo-projects/3d/global_illumination/zdm2.glb, both without NORMAL
# (gltfpack -gn only generates normals when they are absent).
# Prints JSON lines: the pass in-process (outline_bench run) with 1 thread and all cores; peak RSS
# of the pass (GNU time, run minus --load-only) per vertex; end to end `toonbake bake
# --outline-normals object --no-toon-materials` and `gltfpack -noq -gn 180`, median wall time;
# a weld-tolerance sweep on zdm2.
set -u -o pipefail
export LC_ALL=C
BUILD=${1:?usage: outline_bench.sh BUILD_DIR [RUNS]}
RUNS=${2:-5}
HERE=$(cd "$(dirname "$0")" && pwd)
ASSETS="$HERE/../../../shared/assets"
BENCH="$BUILD/tests/outline_bench"
TOONBAKE="$BUILD/cli/toonbake"
GLTFPACK="$HERE/../node_modules/.bin/gltfpack"
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
"$BENCH" torus 1000000 "$TMP/torus.glb"
"$BENCH" strip "$ASSETS/godot-demo-projects/3d/global_illumination/zdm2.glb" "$TMP/zdm2.glb"
median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
wall() {  # median wall seconds of "$@" over RUNS runs after one warm-up
  "$@" >/dev/null 2>&1
  for _ in $(seq "$RUNS"); do
    local t0=$EPOCHREALTIME
    "$@" >/dev/null 2>&1 || echo FAILED >&2
    echo "$EPOCHREALTIME - $t0" | bc -l
  done | median
}
rss() { /usr/bin/time -f %M "$@" 2>&1 >/dev/null | tail -1; }
for input in torus zdm2; do
  f="$TMP/$input.glb"
  "$BENCH" run "$f" --threads 1 --repeat "$RUNS"
  "$BENCH" run "$f" --threads 0 --repeat "$RUNS"
  base=$(rss "$BENCH" run "$f" --load-only)
  full=$(rss "$BENCH" run "$f" --repeat 1)
  verts=$("$BENCH" run "$f" --repeat 1 | sed 's/.*"vertices":\([0-9]*\).*/\1/')
  echo "{\"input\":\"$input\",\"passPeakKiB\":$((full - base)),\"bytesPerVertex\":$(echo "($full - $base) * 1024 / $verts" | bc)}"
  tb=$(wall "$TOONBAKE" bake "$f" -o "$TMP/out_tb.glb" --outline-normals object --no-toon-materials -q)
  gp=$(wall node "$GLTFPACK" -noq -gn 180 -i "$f" -o "$TMP/out_gp.glb")
  echo "{\"input\":\"$input\",\"toonbakeBakeS\":$tb,\"gltfpackGn180S\":$gp}"
done
for tol in 0 5.96e-8 9.54e-7 1.53e-5 2.44e-4 1e-3; do
  "$BENCH" run "$TMP/zdm2.glb" --threads 1 --repeat "$RUNS" --tolerance "$tol"
done
