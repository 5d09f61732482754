#!/usr/bin/env bash
# bake_speed_bench.sh — how the whole bake's time and memory grow with the scene, beside gltfpack,
# in one run.
#
#   bash tests/bench/bake_speed_bench.sh TOONBAKE_BIN [RUNS=5] [--inputs "scale:1 scale:3 FILE.glb"]
#                                         [--threads N] [--json PATH]
#
# Per input (scale:K is `toonbake fixture vr-level --scale K`; anything else a glTF file, copied
# with nothing else: use self-contained GLBs), RUNS rounds, interleaved (A B C A B C ...) after
# one unrecorded warm-up round:
#   A  toonbake bake IN -o tb.glb -q              (every default pass)
#   B  toonbake bake IN -o tb_nolod.glb -q --no-lod
#   C  gltfpack -i IN -o gp.glb -mm -mi           (tests/node_modules/.bin: the WebAssembly build)
# Wall time from EPOCHREALTIME around the whole process, peak RSS from GNU time (%M), CPU seconds
# (user + system) from GNU time. Then one `toonbake bake --report` of the default bake for its
# per-step milliseconds. Prints a markdown table per input with the ratios to gltfpack;
# --json PATH writes every run. Exit 1 if a run failed.
set -u -o pipefail
export LC_ALL=C

usage() {
  [ $# -gt 0 ] && echo "bake_speed_bench.sh: $*" >&2
  echo "usage: bash tests/bench/bake_speed_bench.sh TOONBAKE_BIN [RUNS=5] [--inputs LIST] [--threads N] [--json PATH]" >&2
  exit 2
}
JSON_OUT="" INPUTS="scale:1 scale:3 scale:10 scale:30" THREADS=""
POS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --json) [ $# -ge 2 ] || usage "--json needs a path"; JSON_OUT="$2"; shift 2 ;;
    --inputs) [ $# -ge 2 ] || usage "--inputs needs a list"; INPUTS="$2"; shift 2 ;;
    --threads) [ $# -ge 2 ] || usage "--threads needs N"; THREADS="$2"; shift 2 ;;
    -h|--help) usage ;;
    -*) usage "unknown option $1" ;;
    *) POS+=("$1"); shift ;;
  esac
done
[ ${#POS[@]} -ge 1 ] && [ ${#POS[@]} -le 2 ] || usage "need TOONBAKE_BIN"
BIN=$(realpath "${POS[0]}") RUNS=${POS[1]:-5}
[ -x "$BIN" ] || usage "$BIN is not executable"
SCRIPT_DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
GLTFPACK="$(dirname "$SCRIPT_DIR")/node_modules/.bin/gltfpack"
[ -x /usr/bin/time ] || usage "GNU time missing (apt-get install time)"
[ -x "$GLTFPACK" ] || usage "run 'npm ci' in tests/ first"
THREAD_FLAG=()
[ -n "$THREADS" ] && THREAD_FLAG=(--threads "$THREADS")
if [ -n "$JSON_OUT" ]; then JSON_OUT="$(cd "$(dirname "$JSON_OUT")" && pwd)/$(basename "$JSON_OUT")"; fi

WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT

run() { # dir name command... ; appends "name wall_s rss_kb cpu_s" to dir/times.txt
  local dir="$1" name="$2"; shift 2
  local t0="$EPOCHREALTIME"
  /usr/bin/time -f "%M %U %S" -o "$dir/time.txt" "$@" >/dev/null 2>"$dir/err.txt" ||
    { echo "$name failed:" >&2; cat "$dir/err.txt" >&2; exit 1; }
  local t1="$EPOCHREALTIME"
  read -r rss user sys < "$dir/time.txt"
  echo "$name $(echo "$t1 - $t0" | bc -l) $rss $(echo "$user + $sys" | bc -l)" >> "$dir/times.txt"
}

i=0
for input in $INPUTS; do
  d="$WORK/in$i"
  mkdir -p "$d"
  case "$input" in
    scale:*) "$BIN" fixture vr-level --scale "${input#scale:}" -o "$d/in.glb" >/dev/null || exit 1 ;;
    *) cp "$(realpath "$input")" "$d/in.glb" || exit 1 ;;
  esac
  echo "$input" > "$d/name"
  round() {
    run "$d" toonbake "$BIN" bake "$d/in.glb" -o "$d/tb.glb" -q "${THREAD_FLAG[@]}"
    run "$d" toonbake-no-lod "$BIN" bake "$d/in.glb" -o "$d/tb_nolod.glb" -q --no-lod "${THREAD_FLAG[@]}"
    run "$d" gltfpack "$GLTFPACK" -i "$d/in.glb" -o "$d/gp.glb" -mm -mi
  }
  round; : > "$d/times.txt"
  for _ in $(seq "$RUNS"); do round; done
  "$BIN" bake "$d/in.glb" -o "$d/tb.glb" -q --report "$d/report.json" "${THREAD_FLAG[@]}" || exit 1
  "$BIN" inspect --json "$d/in.glb" > "$d/inspect.json" || exit 1
  i=$((i + 1))
done

python3 - "$WORK" "$i" "$RUNS" "$JSON_OUT" "$(nproc)" "$("$BIN" --version)" "${THREADS:-all}" <<'PY'
import json, os, statistics, sys
work, n, runs, out, cores, version, threads = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], sys.argv[5], sys.argv[6], sys.argv[7]
result = {"toonbake": version, "runs": runs, "cores": cores, "threads": threads, "inputs": []}
print(f"median of {runs} runs, interleaved, {cores} cores, toonbake --threads {threads}\n")
print("| input | triangles | tool | wall s | vs gltfpack | CPU s | peak RSS MiB | RSS vs gltfpack |")
print("|---|---:|---|---:|---:|---:|---:|---:|")
for k in range(n):
    d = os.path.join(work, f"in{k}")
    name = open(os.path.join(d, "name")).read().strip()
    rows = {}
    for line in open(os.path.join(d, "times.txt")):
        tool, wall, rss, cpu = line.split()
        r = rows.setdefault(tool, {"wall": [], "rssKiB": [], "cpu": []})
        r["wall"].append(float(wall)); r["rssKiB"].append(int(rss)); r["cpu"].append(float(cpu))
    inspect = json.load(open(os.path.join(d, "inspect.json")))
    report = json.load(open(os.path.join(d, "report.json")))
    steps = {t["step"]: t["milliseconds"] for t in report["timings"]}
    gp = statistics.median(rows["gltfpack"]["wall"]); gprss = statistics.median(rows["gltfpack"]["rssKiB"])
    entry = {"input": name, "bytes": os.path.getsize(os.path.join(d, "in.glb")), "triangles": inspect["triangles"],
             "drawCalls": inspect["drawCalls"], "stepsMs": steps, "tools": {}}
    for tool in ("toonbake", "toonbake-no-lod", "gltfpack"):
        r = rows[tool]
        wall = statistics.median(r["wall"]); rss = statistics.median(r["rssKiB"]); cpu = statistics.median(r["cpu"])
        entry["tools"][tool] = {"wallSeconds": wall, "wallRuns": r["wall"], "cpuSeconds": cpu,
                                "peakRssMiB": rss / 1024, "wallVsGltfpack": wall / gp, "rssVsGltfpack": rss / gprss}
        print(f"| {name} | {inspect['triangles']} | {tool} | {wall:.3f} | {wall / gp:.2f}x | {cpu:.2f} | {rss / 1024:.0f} | {rss / gprss:.2f}x |")
    result["inputs"].append(entry)
print("\nsteps of one default bake (--report), ms:")
for e in result["inputs"]:
    print(f"  {e['input']}: " + ", ".join(f"{k} {v:.0f}" for k, v in e["stepsMs"].items()))
scales = {e["input"]: e for e in result["inputs"]}
if "scale:10" in scales and "scale:30" in scales:
    for tool in ("toonbake", "toonbake-no-lod", "gltfpack"):
        g = scales["scale:30"]["tools"][tool]["wallSeconds"] / scales["scale:10"]["tools"][tool]["wallSeconds"]
        result.setdefault("growth10to30", {})[tool] = g
        print(f"scale 10 -> 30, {tool}: time x{g:.2f}")
if out:
    with open(out, "w") as f:
        json.dump(result, f, indent=1); f.write("\n")
PY
