#!/usr/bin/env bash
# batch_bench.sh — `toonbake batch` over a set of assets, cold and warm cache,
# --jobs 1 and 2, beside a shell loop running `gltf-transform copy` per file,
# in one run. A benchmark, not a test.
#
#   bash tests/bench/batch_bench.sh TOONBAKE_BIN MANIFEST.json [RUNS=3] [LOOP_RUNS=1]
#
# MANIFEST.json is a batch manifest ({"root": DIR, "assets": [...]}); make one
# of every valid document under ../shared/assets with:
#   toonbake batch ../shared/assets -o /tmp/all -q --report /tmp/all.json
#   node -e 'const r=require("/tmp/all.json");require("fs").writeFileSync("/tmp/valid.json",
#     JSON.stringify({root:"'"$(realpath ../shared/assets)"'",assets:r.results.filter(a=>a.status==="baked").map(a=>a.asset)}))'
# Prints a markdown table of median wall times.
set -u -o pipefail
export LC_ALL=C
[ $# -ge 2 ] || { echo "usage: bash tests/bench/batch_bench.sh TOONBAKE_BIN MANIFEST.json [RUNS=3] [LOOP_RUNS=1]" >&2; exit 2; }
TOONBAKE="$(realpath "$1")"; MANIFEST="$(realpath "$2")"; RUNS="${3:-3}"; LOOP_RUNS="${4:-1}"
GT="$(cd "$(dirname "$0")/.." && pwd)/node_modules/.bin/gltf-transform"
[ -x "$GT" ] || { echo "batch_bench.sh: run 'npm ci' in tests/ first" >&2; exit 2; }
WORK="$(mktemp -d "${TMPDIR:-/tmp}/batch_bench.XXXXXX")"; trap 'rm -rf "$WORK"' EXIT
COUNT="$(node -e "console.log(require('$MANIFEST').assets.length)")"
ROOT="$(node -e "console.log(require('$MANIFEST').root)")"

declare -A TIMES
run() {  # name, command...
  local name="$1"; shift
  local t0=$EPOCHREALTIME
  "$@" >/dev/null 2>&1
  local rc=$?
  local t1=$EPOCHREALTIME
  [ $rc -eq 0 ] || echo "batch_bench.sh: $name exited $rc" >&2
  TIMES[$name]+="$(awk -v a="$t0" -v b="$t1" 'BEGIN {printf "%.4f", b - a}') "
}

for ((r = 1; r <= RUNS; r++)); do
  echo "batch_bench: run $r/$RUNS" >&2
  for j in 1 2; do
    rm -rf "$WORK/cache$j" "$WORK/out"
    run "cold -j $j" "$TOONBAKE" batch "$MANIFEST" -o "$WORK/out" --cache "$WORK/cache$j" -q -j "$j"
    rm -rf "$WORK/out"
    run "warm -j $j" "$TOONBAKE" batch "$MANIFEST" -o "$WORK/out" --cache "$WORK/cache$j" -q -j "$j"
  done
done
loop() {
  local i=0
  node -e "for (const a of require('$MANIFEST').assets) console.log(a)" | while IFS= read -r rel; do
    i=$((i + 1))
    "$GT" copy "$ROOT/$rel" "$WORK/loop/$i.glb" >/dev/null 2>&1 || echo "gltf-transform copy failed: $rel" >&2
  done
}
for ((r = 1; r <= LOOP_RUNS; r++)); do
  echo "batch_bench: gltf-transform loop $r/$LOOP_RUNS ($COUNT files)" >&2
  rm -rf "$WORK/loop"; mkdir -p "$WORK/loop"
  run "gltf-transform copy loop" loop
done

median() { tr ' ' '\n' | grep -v '^$' | sort -g | awk '{a[NR]=$1} END {if (NR%2) print a[(NR+1)/2]; else print (a[NR/2]+a[NR/2+1])/2}'; }
LOOP="$(echo "${TIMES[gltf-transform copy loop]}" | median)"
echo "Assets: $COUNT documents from $MANIFEST; toonbake runs: $RUNS each, gltf-transform loop: $LOOP_RUNS; $(nproc) cores."
echo
echo "| run | median s | assets/s | vs gltf-transform loop |"
echo "|---|---:|---:|---:|"
for name in "cold -j 1" "cold -j 2" "warm -j 1" "warm -j 2" "gltf-transform copy loop"; do
  m="$(echo "${TIMES[$name]}" | median)"
  printf '| %s | %.3f | %.1f | %s |\n' "$name" "$m" "$(awk -v c="$COUNT" -v m="$m" 'BEGIN {print c / m}')" \
    "$( [ "$name" = "gltf-transform copy loop" ] && echo 1.0× || awk -v l="$LOOP" -v m="$m" 'BEGIN {printf "%.1f× faster", l / m}')"
done
