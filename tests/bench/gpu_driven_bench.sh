#!/usr/bin/env bash
# gpu_driven_bench.sh — today's merged bake on the CPU-culled path against the GPU-driven path,
# side by side in one run, mono and stereo.
#
#   bash tests/bench/gpu_driven_bench.sh TOONBAKE_BIN [FRAMES=5] [--inputs "scale:1 scale:10 FILE.glb"]
#                                         [--views N] [--size WxH] [--json PATH]
#
# Per input (scale:K is `toonbake fixture vr-level --scale K`; anything else a glTF file):
#   merged      toonbake bake IN                       (static batching in the file, the default)
#   gpu-driven  toonbake bake IN --target gpu-driven   (no static batching, TOONBAKE_gpu_driven)
# and per file and path (cpu: culling, LOD and a draw per primitive on the CPU; gpu-driven:
# compute culling and LOD, one indirect draw per pipeline) and view mode (mono, multiview
# stereo), `toonbake render FILE --camera-path N --frames FRAMES --warmup 2 --stats` along the
# eye-height camera path. Per run: means over the N views of draw commands, pipeline binds,
# descriptor binds and triangles drawn; the mean over views of each view's median cpuMs (CPU:
# culling, sorting and recording, up to the submit) and gpuMs (timestamps around the frame);
# file bytes and resident GPU memory (vertex + index, textures). The gpu-driven bake on the CPU
# path is per-object culling of the unbatched scene: the reference for triangles drawn.
# `toonbake compare IN FILE --camera-path N` gives each file's image difference to the original
# on the path it runs (merged: cpu; gpu-driven: gpu-driven).
#
# Prints a markdown table per input; --json PATH writes every figure. Exit 1 if a run failed.
set -u -o pipefail
export LC_ALL=C

usage() {
  [ $# -gt 0 ] && echo "gpu_driven_bench.sh: $*" >&2
  echo "usage: bash tests/bench/gpu_driven_bench.sh TOONBAKE_BIN [FRAMES=5] [--inputs LIST] [--views N] [--size WxH] [--json PATH]" >&2
  exit 2
}
JSON_OUT="" INPUTS="scale:1 scale:10" VIEWS=8 SIZE=512x512
POS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --json) [ $# -ge 2 ] || usage "--json needs a path"; JSON_OUT="$2"; shift 2 ;;
    --inputs) [ $# -ge 2 ] || usage "--inputs needs a list"; INPUTS="$2"; shift 2 ;;
    --views) [ $# -ge 2 ] || usage "--views needs N"; VIEWS="$2"; shift 2 ;;
    --size) [ $# -ge 2 ] || usage "--size needs WxH"; SIZE="$2"; shift 2 ;;
    -h|--help) usage ;;
    -*) usage "unknown option $1" ;;
    *) POS+=("$1"); shift ;;
  esac
done
[ ${#POS[@]} -ge 1 ] && [ ${#POS[@]} -le 2 ] || usage "need TOONBAKE_BIN"
BIN=$(realpath "${POS[0]}") FRAMES=${POS[1]:-5}
[ -x "$BIN" ] || usage "$BIN is not executable"
W=${SIZE%x*} H=${SIZE#*x}
if [ -n "$JSON_OUT" ]; then JSON_OUT="$(cd "$(dirname "$JSON_OUT")" && pwd)/$(basename "$JSON_OUT")"; fi

WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
i=0
for input in $INPUTS; do
  d="$WORK/in$i"
  mkdir -p "$d"
  case "$input" in
    scale:*) "$BIN" fixture vr-level --scale "${input#scale:}" -o "$d/level.glb" || exit 1 ;;
    *) cp "$(realpath "$input")" "$d/level.glb" || exit 1 ;;
  esac
  echo "$input" > "$d/name"
  "$BIN" bake "$d/level.glb" -o "$d/merged.glb" -q || exit 1
  "$BIN" bake "$d/level.glb" -o "$d/gpu-driven.glb" -q --target gpu-driven || exit 1
  for file in merged gpu-driven; do
    for path in cpu gpu-driven; do
      for mode in mono stereo; do
        flag=""; [ $mode = stereo ] && flag="--stereo"
        "$BIN" render "$d/$file.glb" -o "$d/$file.$path.$mode.png" --stats "$d/$file.$path.$mode.json" \
          --camera-path "$VIEWS" --frames "$FRAMES" --warmup 2 --width "$W" --height "$H" --path "$path" $flag \
          >/dev/null || exit 1
      done
    done
  done
  "$BIN" compare "$d/level.glb" "$d/merged.glb" --camera-path "$VIEWS" --width "$W" --height "$H" --path cpu \
    --json > "$d/compare.merged.json" || exit 1
  "$BIN" compare "$d/level.glb" "$d/gpu-driven.glb" --camera-path "$VIEWS" --width "$W" --height "$H" \
    --path gpu-driven --json > "$d/compare.gpu-driven.json" || exit 1
  i=$((i + 1))
done

python3 - "$WORK" "$i" "$FRAMES" "$VIEWS" "$W" "$H" "$JSON_OUT" "$("$BIN" --version)" <<'PY'
import json, os, platform, statistics, sys
work, count, frames, views, w, h, out, version = sys.argv[1:9]
try:
    cpu = [l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")][0]
except Exception:
    cpu = platform.processor()
result = {"tool": version, "frames": int(frames), "warmup": 2, "views": int(views), "size": [int(w), int(h)],
          "machine": {"cpu": cpu, "cores": os.cpu_count()}, "inputs": []}
mean = lambda xs: sum(xs) / len(xs)
for k in range(int(count)):
    d = f"{work}/in{k}"
    name = open(f"{d}/name").read().strip()
    entry = {"input": name, "inputBytes": os.path.getsize(f"{d}/level.glb"), "runs": []}
    for file in ["merged", "gpu-driven"]:
        entry[f"{file}Bytes"] = os.path.getsize(f"{d}/{file}.glb")
        c = json.load(open(f"{d}/compare.{file}.json"))
        entry[f"{file}PixelsBeyond8Percent"] = c["difference"]["pixelsBeyondTolerancePercent"]
        for path in ["cpu", "gpu-driven"]:
            for mode in ["mono", "stereo"]:
                frames_ = json.load(open(f"{d}/{file}.{path}.{mode}.json"))["frames"]
                f0 = frames_[0]
                run = {"file": file, "path": path, "mode": mode, "ranPath": f0["path"],
                       "drawCalls": mean([f["drawCalls"] for f in frames_]),
                       "pipelineBinds": mean([f["pipelineBinds"] for f in frames_]),
                       "descriptorBinds": mean([f["descriptorBinds"] for f in frames_]),
                       "pipelines": len(f0["pipelines"]),
                       "triangles": mean([f["trianglesSubmitted"] for f in frames_]),
                       "cpuMs": mean([f["cpuMs"] for f in frames_]),
                       "gpuMs": mean([f["gpuMs"] for f in frames_]),
                       "gpuVertexIndexBytes": f0["gpuMemory"]["vertexAndIndexBytes"],
                       "gpuTextureBytes": f0["gpuMemory"]["textureBytes"],
                       "trianglesPerView": [f["trianglesSubmitted"] for f in frames_],
                       "validationMessages": sum(f["validationMessages"] for f in frames_)}
                entry["runs"].append(run)
    result["inputs"].append(entry)
    ref = {r["mode"]: r for r in entry["runs"] if r["file"] == "gpu-driven" and r["path"] == "cpu"}
    print(f"\n### {name}: input {entry['inputBytes']:,} bytes; merged bake {entry['mergedBytes']:,} "
          f"({entry['mergedPixelsBeyond8Percent']:.3f} % pixels beyond 8/255 against the original); "
          f"gpu-driven bake {entry['gpu-drivenBytes']:,} ({entry['gpu-drivenPixelsBeyond8Percent']:.3f} %)\n")
    print(f"{views} eye-height views, {w}x{h} per eye, per view the median of {frames} frames after 2 warm-up; means over views. "
          "Triangles against per-object culling of the unbatched scene (the gpu-driven bake on the cpu path).\n")
    print("| file | path | view | draw commands | pipeline binds | descriptor binds | pipelines | CPU ms | GPU ms | triangles | × per-object culling | GPU vertex+index | textures |")
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in entry["runs"]:
        t = r["triangles"] / ref[r["mode"]]["triangles"]
        print(f"| {r['file']} | {r['ranPath']} | {r['mode']} | {r['drawCalls']:.1f} | {r['pipelineBinds']:.1f} | "
              f"{r['descriptorBinds']:.1f} | {r['pipelines']} | {r['cpuMs']:.3f} | {r['gpuMs']:.1f} | {r['triangles']:.0f} | "
              f"{t:.3f} | {r['gpuVertexIndexBytes']:,} | {r['gpuTextureBytes']:,} |")
if out:
    with open(out, "w") as fp:
        json.dump(result, fp, indent=1)
        fp.write("\n")
    print(f"\nwrote {out}")
PY
