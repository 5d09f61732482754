#!/usr/bin/env bash
# lod_bench.sh — cel-LOD chain on a >= 1M-triangle mesh beside gltfpack -si and
# gltf-transform simplify at the same triangle counts, every output scored by
# our own metric; then meshoptimizer against OpenMesh's Decimater.
#
#   bash tests/bench/lod_bench.sh BUILD_DIR [OUT_JSON]
#
# One run of each (the brief: a benchmark run once): wall time and peak RSS from
# GNU time -v. Input: the outline benchmark's generated torus (1,016,064
# triangles, UV seams every 16th ring/segment), no normals. toonbake bakes with
# --view-range 0.3,100 (a 3-level chain on this mesh) and measures its own
# levels; each peer runs once per level with the ratio that level reached
# (triangles / LOD0 triangles), error bound lifted (gltfpack -se 1,
# gltf-transform --error 1) so the ratio decides, no quantization (-noq);
# once as they default (borders free) and once with borders locked as the
# bake locks them (gltfpack -slb, gltf-transform --lock-border true).
# lod_bench measure scores every output against the input (symmetric sampled
# Hausdorff, mesh/hausdorff.h).
set -u -o pipefail
export LC_ALL=C
BUILD=${1:?usage: lod_bench.sh BUILD_DIR [OUT_JSON]}
HERE=$(cd "$(dirname "$0")" && pwd)
OUT=${2:-$HERE/results/lod_bench.json}
ASSETS="$HERE/../../../shared/assets"
TOONBAKE="$BUILD/cli/toonbake"
BENCH="$BUILD/tests/lod_bench"
GLTFPACK="$HERE/../node_modules/.bin/gltfpack"
GLTFT="$HERE/../node_modules/.bin/gltf-transform"
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
"$BUILD/tests/outline_bench" torus 1000000 "$TMP/torus.glb"

timed() {  # timed NAME CMD...: one run; prints {"tool","wallS","peakRssMiB"}
  local name=$1; shift
  /usr/bin/time -v "$@" >/dev/null 2>"$TMP/time.txt" || { echo "FAILED: $*" >&2; cat "$TMP/time.txt" >&2; }
  local wall rss cpu
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {n=split($2,a,":"); s=0; for(i=1;i<=n;i++) s=s*60+a[i]; print s}' "$TMP/time.txt")
  rss=$(awk -F': ' '/Maximum resident set size/ {printf "%.1f", $2/1024}' "$TMP/time.txt")
  cpu=$(awk -F': ' '/User time|System time/ {s+=$2} END {printf "%.2f", s}' "$TMP/time.txt")
  echo "{\"tool\":\"$name\",\"wallS\":$wall,\"cpuS\":$cpu,\"peakRssMiB\":$rss}"
}

{
  echo "{\"machine\":\"$(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), load $(cut -d' ' -f1 /proc/loadavg)\",\"date\":\"$(date -u +%FT%TZ)\"}"
  timed "toonbake bake (3 levels + their measurement)" "$TOONBAKE" bake "$TMP/torus.glb" -o "$TMP/tb.glb" -q \
    --no-toon-materials --outline-normals none --view-range 0.3,100 --report "$TMP/report.json"
  levels=$(node -e '
    const r = require(process.argv[1]);
    const p = r.passes.find(p => p.pass === "cel-lod");
    const c = p.details.chains[0];
    console.log(c.levels.slice(1).map(l => l.triangles / c.levels[0].triangles).join(" "));' "$TMP/report.json")
  echo "{\"celLodPassMs\":$(node -e 'const r=require(process.argv[1]);console.log(r.passes.find(p=>p.pass==="cel-lod").milliseconds)' "$TMP/report.json")}"
  k=0
  for ratio in $levels; do
    k=$((k + 1))
    "$BENCH" measure "$TMP/torus.glb" "$TMP/tb.glb" --level $k | sed "s/^{/{\"tool\":\"toonbake\",\"ratio\":$ratio,/"
    timed "gltfpack -si $ratio" node "$GLTFPACK" -noq -si "$ratio" -se 1 -i "$TMP/torus.glb" -o "$TMP/gp$k.glb"
    "$BENCH" measure "$TMP/torus.glb" "$TMP/gp$k.glb" | sed "s/^{/{\"tool\":\"gltfpack\",\"ratio\":$ratio,/"
    timed "gltf-transform simplify --ratio $ratio" node "$GLTFT" simplify "$TMP/torus.glb" "$TMP/gt$k.glb" --ratio "$ratio" --error 1
    "$BENCH" measure "$TMP/torus.glb" "$TMP/gt$k.glb" | sed "s/^{/{\"tool\":\"gltf-transform\",\"ratio\":$ratio,/"
    # The same job as the bake's: border vertices locked (the torus's seams are open borders
    # in float: sin(2 pi) != 0, so the u = 0 / u = 1 copies are not bit-identical).
    timed "gltfpack -si $ratio -slb" node "$GLTFPACK" -noq -si "$ratio" -se 1 -slb -i "$TMP/torus.glb" -o "$TMP/gpl$k.glb"
    "$BENCH" measure "$TMP/torus.glb" "$TMP/gpl$k.glb" | sed "s/^{/{\"tool\":\"gltfpack -slb\",\"ratio\":$ratio,/"
    timed "gltf-transform simplify --ratio $ratio --lock-border true" node "$GLTFT" simplify "$TMP/torus.glb" "$TMP/gtl$k.glb" --ratio "$ratio" --error 1 --lock-border true
    "$BENCH" measure "$TMP/torus.glb" "$TMP/gtl$k.glb" | sed "s/^{/{\"tool\":\"gltf-transform --lock-border\",\"ratio\":$ratio,/"
  done
  # Simplifier comparison, same meshes, same triangle ratios (positions only for OpenMesh).
  "$BENCH" compare "$ASSETS/google-draco/testdata/CesiumMan/glTF/CesiumMan.gltf" 0.5 0.25 0.1
  "$BENCH" compare "$ASSETS/assimp/test/models/glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb" 0.5 0.25
  "$BENCH" compare "$ASSETS/godot-demo-projects/3d/global_illumination/zdm2.glb" 0.5 0.25
  "$BENCH" compare "$TMP/torus.glb" 0.02 0.006
} | tee "$TMP/lines.txt"
mkdir -p "$(dirname "$OUT")"
node -e 'const fs=require("fs");const l=fs.readFileSync(process.argv[1],"utf8").trim().split("\n").map(JSON.parse);fs.writeFileSync(process.argv[2],JSON.stringify(l,null,1)+"\n")' "$TMP/lines.txt" "$OUT"
echo "wrote $OUT"
