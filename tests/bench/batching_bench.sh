#!/usr/bin/env bash
# batching_bench.sh — the whole default bake against the peers' batching, side by side in one run.
#
#   bash tests/bench/batching_bench.sh TOONBAKE_BIN [SCALE=10] [RUNS=5] [--json PATH]
#
# Generates the VR level fixture at --scale SCALE, then times RUNS times each, interleaved
# (A B C A B C ...), after one unrecorded warm-up round:
#   A  toonbake bake IN -o out_tb.glb -q            (every default pass: toon materials, outline
#                                                    normals, batching, and what else is on)
#   B  gltfpack -i IN -o out_gp.glb -mm -mi -noq    (tests/node_modules/.bin)
#   C  gltf-transform optimize IN out_gt.glb --simplify false --compress false --texture-compress false
# Wall time from EPOCHREALTIME, peak RSS from GNU time (%M). Then, for the input and each
# output, `toonbake inspect --json --camera-path 32`: static draw calls and the mean triangles
# and draws per frame over 32 eye-height views with per-node frustum culling (bake/batching/frame_cost.h).
# Prints a markdown table; --json PATH writes the figures (tests/bench/results/batching_bench.json).
set -u -o pipefail
export LC_ALL=C

JSON_OUT=""
POS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --json) JSON_OUT="$2"; shift 2 ;;
    *) POS+=("$1"); shift ;;
  esac
done
[ ${#POS[@]} -ge 1 ] || { echo "usage: batching_bench.sh TOONBAKE_BIN [SCALE=10] [RUNS=5] [--json PATH]" >&2; exit 2; }
TOONBAKE="$(cd "$(dirname "${POS[0]}")" && pwd)/$(basename "${POS[0]}")"
SCALE="${POS[1]:-10}"
RUNS="${POS[2]:-5}"
SCRIPT_DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
NODE_BIN="$(dirname "$SCRIPT_DIR")/node_modules/.bin"
[ -x /usr/bin/time ] || { echo "batching_bench.sh: GNU time missing (apt-get install time)" >&2; exit 2; }
[ -x "$NODE_BIN/gltfpack" ] || { echo "batching_bench.sh: run 'npm ci' in tests/ first" >&2; exit 2; }
if [ -n "$JSON_OUT" ]; then JSON_OUT="$(cd "$(dirname "$JSON_OUT")" && pwd)/$(basename "$JSON_OUT")"; fi

WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"
"$TOONBAKE" fixture vr-level --scale "$SCALE" -o in.glb || exit 1

run() { # name command... ; appends "name wall_s rss_kb" to times.txt
  local name="$1"; shift
  local t0="$EPOCHREALTIME"
  /usr/bin/time -f %M -o rss.txt "$@" >/dev/null 2>err.txt || { echo "$name failed:"; cat err.txt; exit 1; }
  local t1="$EPOCHREALTIME"
  echo "$name $(echo "$t1 - $t0" | bc -l) $(cat rss.txt)" >> times.txt
}
round() {
  run toonbake "$TOONBAKE" bake in.glb -o out_tb.glb -q
  run gltfpack "$NODE_BIN/gltfpack" -i in.glb -o out_gp.glb -mm -mi -noq
  run gltf-transform "$NODE_BIN/gltf-transform" optimize in.glb out_gt.glb --simplify false --compress false --texture-compress false
}
round; : > times.txt
for _ in $(seq "$RUNS"); do round; done
for f in in out_tb out_gp out_gt; do "$TOONBAKE" inspect --json --camera-path 32 "$f.glb" > "$f.json" || exit 1; done

python3 - "$SCALE" "$RUNS" "$JSON_OUT" "$(nproc)" <<'PY'
import json, statistics, sys
scale, runs, out, cores = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
rows = {}
for line in open("times.txt"):
    name, wall, rss = line.split()
    rows.setdefault(name, {"wall": [], "rss": []})
    rows[name]["wall"].append(float(wall)); rows[name]["rss"].append(int(rss))
files = {"toonbake": "out_tb", "gltfpack": "out_gp", "gltf-transform": "out_gt"}
inp = json.load(open("in.json"))
result = {"fixture": f"vr-level --scale {scale}", "runs": runs, "cores": cores,
          "input": {"drawCalls": inp["drawCalls"], "meanTrianglesPerFrame": inp["cameraPath"]["meanTriangles"],
                    "meanDrawsPerFrame": inp["cameraPath"]["meanDrawCalls"]}, "tools": {}}
tb = statistics.median(rows["toonbake"]["wall"])
print(f"VR level --scale {scale}, median of {runs}; input: {inp['drawCalls']} draw calls, "
      f"{inp['cameraPath']['meanTriangles']:.0f} triangles/frame\n")
print("| tool | wall (s) | vs toonbake | peak RSS (MiB) | draw calls | triangles/frame | vs unbatched | draws/frame |")
print("|---|---:|---:|---:|---:|---:|---:|---:|")
for name, f in files.items():
    j = json.load(open(f + ".json"))
    wall = statistics.median(rows[name]["wall"]); rss = statistics.median(rows[name]["rss"]) / 1024
    tri = j["cameraPath"]["meanTriangles"]; ratio = tri / inp["cameraPath"]["meanTriangles"]
    result["tools"][name] = {"wallSeconds": wall, "wallRuns": rows[name]["wall"], "peakRssMiB": rss,
                             "drawCalls": j["drawCalls"], "meanTrianglesPerFrame": tri, "trianglesVsUnbatched": ratio,
                             "meanDrawsPerFrame": j["cameraPath"]["meanDrawCalls"], "materials": j["materials"]}
    print(f"| {name} | {wall:.3f} | {wall / tb:.2f}x | {rss:.0f} | {j['drawCalls']} | {tri:.0f} | {ratio - 1:+.1%} | {j['cameraPath']['meanDrawCalls']:.1f} |")
if out:
    json.dump(result, open(out, "w"), indent=1); open(out, "a").write("\n")
PY
