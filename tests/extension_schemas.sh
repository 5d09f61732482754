#!/usr/bin/env bash
# Bake the VR level fixture (GLB and .gltf, and for GPU-driven frames) and, where ../shared/assets has them, a VRM 0.x
# and an MToon 1.0 asset, then validate every TOONBAKE_* extension object in the outputs
# against docs/extensions/*.schema.json (tests/validate_extensions.mjs, ajv). The fixture's
# bake has every extension the writer emits, so --expect-all also fails if one goes missing.
#   extension_schemas.sh TOONBAKE_CLI NODE WORK_DIR ASSETS_DIR
set -euo pipefail
cli=$1 node=$2 work=$3 assets=$4
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work" && mkdir -p "$work"
"$cli" fixture vr-level -o "$work/level.glb"
"$cli" bake "$work/level.glb" -o "$work/level_baked.glb" -q
"$cli" bake "$work/level.glb" -o "$work/level_baked.gltf" -q
"$cli" bake "$work/level.glb" -o "$work/level_gpu_driven.glb" --target gpu-driven -q
outputs=("$work/level_baked.glb" "$work/level_baked.gltf" "$work/level_gpu_driven.glb")
vrm0="$assets/godot-vrm/vrm_samples/Godette_vrm_v4.vrm"
mtoon1="$assets/three-vrm/packages/three-vrm-materials-mtoon/examples/models/cube.gltf"
for input in "$vrm0" "$mtoon1"; do
  if [ -f "$input" ]; then
    name=$(basename "${input%.*}")
    "$cli" bake "$input" -o "$work/${name}_baked.glb" -q
    outputs+=("$work/${name}_baked.glb")
  else
    echo "extension_schemas.sh: $input absent (../shared/assets): not baked"
  fi
done
"$node" "$here/validate_extensions.mjs" --expect-all "${outputs[@]}"
