#!/usr/bin/env bash
# render_bench.sh — frame cost of the VR level fixture on the Vulkan runtime, before and after
# `toonbake bake`, mono and stereo, in one run.
#
#   bash tests/bench/render_bench.sh TOONBAKE_BIN [FRAMES=20] [--scale K] [--size WxH] [--json PATH]
#
# Makes `toonbake fixture vr-level --scale K` (default 1), bakes it with the default passes,
# then runs `toonbake compare LEVEL BAKED --json --frames FRAMES --warmup 3` twice (mono, then
# --stereo). compare renders "before" as the original with the default toon conversion applied
# in memory (one draw per primitive) and "after" as the baked file, from the same default camera
# (the whole level in view). Per side it reports the median cpuMs (culling, sorting, recording)
# and gpuMs (timestamp queries around the frame) of FRAMES frames after 3 warm-up frames (and
# the minimum, less disturbed by other load on shared cores), plus
# drawCalls, pipelineBinds, descriptorBinds, pipelines and trianglesSubmitted of the frame.
# No peer renders these files, so the comparison is before/after baking on the same renderer.
#
# Prints a markdown table; with --json PATH writes the figures (conventionally
# tests/bench/results/render_bench.json). Exit: 0 ok, 1 a run failed, 2 usage.
set -u -o pipefail
export LC_ALL=C

usage() {
  [ $# -gt 0 ] && echo "render_bench.sh: $*" >&2
  echo "usage: bash tests/bench/render_bench.sh TOONBAKE_BIN [FRAMES=20] [--scale K] [--size WxH] [--json PATH]" >&2
  exit 2
}
JSON_OUT="" SCALE=1 SIZE=1024x1024
POS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --json) [ $# -ge 2 ] || usage "--json needs a path"; JSON_OUT="$2"; shift 2 ;;
    --scale) [ $# -ge 2 ] || usage "--scale needs K"; SCALE="$2"; shift 2 ;;
    --size) [ $# -ge 2 ] || usage "--size needs WxH"; SIZE="$2"; shift 2 ;;
    -h|--help) usage ;;
    -*) usage "unknown option $1" ;;
    *) POS+=("$1"); shift ;;
  esac
done
[ ${#POS[@]} -ge 1 ] && [ ${#POS[@]} -le 2 ] || usage "need TOONBAKE_BIN"
BIN=$(realpath "${POS[0]}") FRAMES=${POS[1]:-20}
[ -x "$BIN" ] || usage "$BIN is not executable"
W=${SIZE%x*} H=${SIZE#*x}
command -v python3 >/dev/null || usage "python3 is needed to read the JSON"

WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
"$BIN" fixture vr-level --scale "$SCALE" -o "$WORK/level.glb" || exit 1
"$BIN" bake "$WORK/level.glb" -o "$WORK/level_baked.glb" -q || exit 1
for mode in mono stereo; do
  flag=""; [ $mode = stereo ] && flag="--stereo"
  "$BIN" compare "$WORK/level.glb" "$WORK/level_baked.glb" --json --frames "$FRAMES" --warmup 3 \
    --width "$W" --height "$H" $flag > "$WORK/$mode.json" || exit 1
done

python3 - "$WORK" "$FRAMES" "$SCALE" "$W" "$H" "$JSON_OUT" "$("$BIN" --version)" <<'PY'
import json, os, platform, subprocess, sys
work, frames, scale, w, h, out, version = sys.argv[1:8]
keys = ["cpuMs", "gpuMs", "drawCalls", "pipelineBinds", "descriptorBinds", "trianglesSubmitted"]
rows, result = [], {"tool": version, "fixture": f"vr-level --scale {scale}", "frames": int(frames), "warmup": 3,
                    "size": [int(w), int(h)], "runs": {}}
try:
    cpu = [l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")][0]
except Exception:
    cpu = platform.processor()
result["machine"] = {"cpu": cpu, "cores": os.cpu_count()}
for mode in ["mono", "stereo"]:
    j = json.load(open(f"{work}/{mode}.json"))
    result["device"] = j["baked"]["stats"][0]["device"]
    for side in ["original", "baked"]:
        s = j[side]["stats"][0]
        fig = {k: s[k] for k in keys}
        fig["pipelines"] = len(s["pipelines"])
        fig["cpuMsAll"], fig["gpuMsAll"] = s.get("cpuMsAll"), s.get("gpuMsAll")
        result["runs"][f"{mode}/{side}"] = fig
        rows.append((mode, "before bake" if side == "original" else "after bake", fig))
    result["runs"][f"{mode}/difference"] = j["difference"]
print(f"VR level fixture (scale {scale}), {w}x{h} per eye, median of {frames} frames after 3 warm-up, {result['device']}")
print("| view | file | cpuMs median (min) | gpuMs median (min) | drawCalls | pipelineBinds | descriptorBinds | pipelines | triangles |")
print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
for mode, side, f in rows:
    cmin = min(f["cpuMsAll"]) if f.get("cpuMsAll") else f["cpuMs"]
    gmin = min(f["gpuMsAll"]) if f.get("gpuMsAll") else f["gpuMs"]
    print(f"| {mode} | {side} | {f['cpuMs']:.2f} ({cmin:.2f}) | {f['gpuMs']:.1f} ({gmin:.1f}) | {f['drawCalls']} | "
          f"{f['pipelineBinds']} | {f['descriptorBinds']} | {f['pipelines']} | {f['trianglesSubmitted']} |")
if out:
    with open(out, "w") as fp:
        json.dump(result, fp, indent=2)
        fp.write("\n")
PY
