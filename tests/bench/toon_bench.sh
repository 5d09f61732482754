#!/usr/bin/env bash
# toon_bench.sh — toon material + texture pass against gltf-transform resize, one run.
#
#   bash tests/bench/toon_bench.sh TOONBAKE_BIN INPUT.gltf [RUNS=5]
#
# Interleaved RUNS times after one unrecorded warm-up, in a fresh temporary directory:
#   A  TOONBAKE_BIN bake INPUT -o a.glb --max-texture-size 256 --no-batching --no-lod -q
#      (load, materials pass, outline normals pass, write: the job resize does, plus the toon
#      conversion; batching and cel LOD are left out so both tools do the same work; the
#      report's "materials" step is printed separately)
#   B  gltf-transform resize INPUT b.glb --width 256 --height 256   (tests/node_modules/.bin)
# Median / min / max wall seconds (bash EPOCHREALTIME) and median peak RSS (GNU time %M).
set -u -o pipefail
export LC_ALL=C
[ $# -ge 2 ] || { echo "usage: bash tests/bench/toon_bench.sh TOONBAKE_BIN INPUT [RUNS=5]" >&2; exit 2; }
TB="$1"; IN="$2"; RUNS="${3:-5}"
GT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/node_modules/.bin/gltf-transform"
[ -x "$GT" ] || { echo "toon_bench.sh: $GT missing (npm ci in tests/)" >&2; exit 2; }
[ -x /usr/bin/time ] || { echo "toon_bench.sh: GNU time missing" >&2; exit 2; }
T="$(mktemp -d)"; trap 'rm -rf "$T"' EXIT
run() { # name cmd...
  local s e; s=$EPOCHREALTIME
  /usr/bin/time -f "%M" -o "$T/rss" "${@:2}" >/dev/null 2>"$T/err" || { cat "$T/err" >&2; exit 1; }
  e=$EPOCHREALTIME
  echo "$1 $(echo "$e - $s" | bc -l) $(cat "$T/rss")" >> "$T/times"
}
A=("$TB" bake "$IN" -o "$T/a.glb" --max-texture-size 256 --no-batching --no-lod -q --report "$T/report.json")
B=("$GT" resize "$IN" "$T/b.glb" --width 256 --height 256)
run warm "${A[@]}"; run warm "${B[@]}"; : > "$T/times"
for i in $(seq "$RUNS"); do
  run toonbake "${A[@]}"
  python3 -c "import json;d=json.load(open('$T/report.json'));print(next(t['milliseconds'] for t in d['timings'] if t['step']=='materials'))" >> "$T/pass"
  run gltf-transform "${B[@]}"
done
python3 - "$T/times" "$T/pass" "$T/a.glb" "$T/b.glb" <<'PY'
import sys, statistics as st, os
rows = {}
for line in open(sys.argv[1]):
    n, w, r = line.split(); rows.setdefault(n, []).append((float(w), int(r)))
passes = [float(x) for x in open(sys.argv[2])]
print("| tool | median wall s | min s | max s | median peak RSS MiB | output MiB |")
print("|---|---:|---:|---:|---:|---:|")
for n, f in (("toonbake", sys.argv[3]), ("gltf-transform", sys.argv[4])):
    w = [x[0] for x in rows[n]]; r = [x[1] for x in rows[n]]
    print(f"| {n} | {st.median(w):.3f} | {min(w):.3f} | {max(w):.3f} | {st.median(r)/1024:.1f} | {os.path.getsize(f)/2**20:.2f} |")
print(f"\ntoonbake materials pass alone: median {st.median(passes):.0f} ms over {len(passes)} runs")
PY
