#!/usr/bin/env bash
# bytes_bench.sh — baked file size and bake time beside gltfpack and glTF-Transform, one run.
#
#   bash tests/bench/bytes_bench.sh TOONBAKE_BIN [SCALES="1 10"] [RUNS=5] [--json PATH]
#
# For each fixture scale (toonbake fixture vr-level --scale S) times RUNS times each command,
# interleaved after one unrecorded warm-up round, wall time from EPOCHREALTIME:
#   toonbake            toonbake bake IN -o OUT -q                   (every default pass, quantized)
#   toonbake-noquant    toonbake bake IN -o OUT -q --no-quantize
#   toonbake-compress   toonbake bake IN -o OUT -q --compress        (EXT_meshopt_compression)
#   toonbake-gpu        toonbake bake IN -o OUT -q --target gpu-driven   (no static batching)
#   toonbake-gpu-compress  the same with --compress
#   gltfpack            gltfpack -i IN -o OUT -mm -mi
#   gltfpack-cc         gltfpack -i IN -o OUT -mm -mi -cc
#   gltf-transform      gltf-transform optimize IN OUT --compress false --texture-compress false
# Then bytes on disk, `toonbake inspect --json --camera-path 32` draws per frame, and for the
# toonbake outputs and the toon-converted unbaked level (bake --no-batching --no-lod --no-quantize)
# `toonbake render --stats` resident GPU memory (vertex + index, textures) on the path
# `render --path auto` picks (gpu-driven for the --target gpu-driven bakes).
# Prints a markdown table per scale; --json PATH writes every figure.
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
[ ${#POS[@]} -ge 1 ] || { echo "usage: bytes_bench.sh TOONBAKE_BIN [SCALES] [RUNS=5] [--json PATH]" >&2; exit 2; }
TOONBAKE="$(cd "$(dirname "${POS[0]}")" && pwd)/$(basename "${POS[0]}")"
SCALES="${POS[1]:-1 10}"
RUNS="${POS[2]:-5}"
SCRIPT_DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
NODE_BIN="$(dirname "$SCRIPT_DIR")/node_modules/.bin"
[ -x "$NODE_BIN/gltfpack" ] || { echo "bytes_bench.sh: run 'npm ci' in tests/ first" >&2; exit 2; }
if [ -n "$JSON_OUT" ]; then JSON_OUT="$(cd "$(dirname "$JSON_OUT")" && pwd)/$(basename "$JSON_OUT")"; fi

WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"

NAMES=(toonbake toonbake-noquant toonbake-compress toonbake-gpu toonbake-gpu-compress gltfpack gltfpack-cc gltf-transform)
run_one() {  # run_one NAME IN OUT
  case "$1" in
    toonbake) "$TOONBAKE" bake "$2" -o "$3" -q ;;
    toonbake-noquant) "$TOONBAKE" bake "$2" -o "$3" -q --no-quantize ;;
    toonbake-compress) "$TOONBAKE" bake "$2" -o "$3" -q --compress ;;
    toonbake-gpu) "$TOONBAKE" bake "$2" -o "$3" -q --target gpu-driven ;;
    toonbake-gpu-compress) "$TOONBAKE" bake "$2" -o "$3" -q --target gpu-driven --compress ;;
    gltfpack) "$NODE_BIN/gltfpack" -i "$2" -o "$3" -mm -mi >/dev/null ;;
    gltfpack-cc) "$NODE_BIN/gltfpack" -i "$2" -o "$3" -mm -mi -cc >/dev/null ;;
    gltf-transform) "$NODE_BIN/gltf-transform" optimize "$2" "$3" --compress false --texture-compress false >/dev/null ;;
  esac
}
median() { sort -g | awk '{a[NR]=$1} END {if (NR % 2) print a[(NR+1)/2]; else print (a[NR/2]+a[NR/2+1])/2}'; }

echo "{" > figures.json
first_scale=1
for S in $SCALES; do
  "$TOONBAKE" fixture vr-level --scale "$S" -o "in_$S.glb" || exit 1
  "$TOONBAKE" bake "in_$S.glb" -o "toon_$S.glb" -q --no-batching --no-lod --no-quantize || exit 1
  for n in "${NAMES[@]}"; do : > "times_${S}_$n"; done
  for round in $(seq 0 "$RUNS"); do
    for n in "${NAMES[@]}"; do
      t0=$EPOCHREALTIME
      run_one "$n" "in_$S.glb" "out_${S}_$n.glb" || { echo "bytes_bench.sh: $n failed" >&2; exit 1; }
      t1=$EPOCHREALTIME
      [ "$round" -gt 0 ] && awk -v a="$t0" -v b="$t1" 'BEGIN {printf "%.4f\n", b - a}' >> "times_${S}_$n"
    done
  done
  in_bytes=$(stat -c %s "in_$S.glb")
  gp_bytes=$(stat -c %s "out_${S}_gltfpack.glb")
  gpcc_bytes=$(stat -c %s "out_${S}_gltfpack-cc.glb")
  gpu() {  # gpu FILE: vertex+index bytes, texture bytes
    "$TOONBAKE" render "$1" -o "$1.png" --stats "$1.stats.json" --width 64 --height 64 >/dev/null 2>&1 &&
      node -e 'const s=require(process.argv[1]); console.log(s.gpuMemory.vertexAndIndexBytes, s.gpuMemory.textureBytes)' "$PWD/$1.stats.json"
  }
  read -r toon_vi toon_tex <<< "$(gpu "toon_$S.glb")"
  echo
  echo "### fixture --scale $S (input $in_bytes bytes; toon-converted unbaked: GPU vertex+index $toon_vi, textures $toon_tex)"
  echo
  echo "| command | bytes | × input | × gltfpack -mm -mi | × gltfpack -cc | median s (min–max) | draws/frame | GPU vertex+index |"
  echo "|---|---:|---:|---:|---:|---:|---:|---:|"
  [ "$first_scale" = 1 ] || echo "," >> figures.json
  first_scale=0
  echo "\"scale$S\": {\"inputBytes\": $in_bytes, \"toonUnbakedGpuVertexIndexBytes\": $toon_vi, \"rows\": [" >> figures.json
  sep=""
  for n in "${NAMES[@]}"; do
    out="out_${S}_$n.glb"
    bytes=$(stat -c %s "$out")
    med=$(median < "times_${S}_$n")
    lo=$(sort -g "times_${S}_$n" | head -1)
    hi=$(sort -g "times_${S}_$n" | tail -1)
    draws=$("$TOONBAKE" inspect "$out" --json --camera-path 32 2>/dev/null |
      node -e 'let s="";process.stdin.on("data",d=>s+=d).on("end",()=>{try{console.log(JSON.parse(s).cameraPath.meanDrawCalls.toFixed(1))}catch(e){console.log("-")}})')
    vi="-"
    case "$n" in toonbake*) read -r vi _ <<< "$(gpu "$out")" ;; esac
    printf '| %s | %d | %.2f | %.2f | %.2f | %s (%s–%s) | %s | %s |\n' "$n" "$bytes" \
      "$(awk -v a="$bytes" -v b="$in_bytes" 'BEGIN {print a / b}')" \
      "$(awk -v a="$bytes" -v b="$gp_bytes" 'BEGIN {print a / b}')" \
      "$(awk -v a="$bytes" -v b="$gpcc_bytes" 'BEGIN {print a / b}')" "$med" "$lo" "$hi" "$draws" "$vi"
    echo "$sep{\"command\": \"$n\", \"bytes\": $bytes, \"medianSeconds\": $med, \"drawsPerFrame\": \"$draws\", \"gpuVertexIndexBytes\": \"$vi\", \"seconds\": [$(paste -sd, "times_${S}_$n")]}" >> figures.json
    sep=","
  done
  echo "]}" >> figures.json
done
echo "}" >> figures.json
if [ -n "$JSON_OUT" ]; then
  node -e 'const fs=require("fs"); const j=JSON.parse(fs.readFileSync(process.argv[1])); j.machine=process.argv[3]; j.date=new Date().toISOString(); fs.writeFileSync(process.argv[2], JSON.stringify(j, null, 1) + "\n")' \
    figures.json "$JSON_OUT" "$(nproc) cores, $(uname -m)"
  echo "wrote $JSON_OUT"
fi
