#!/usr/bin/env bash
# Builds the seed corpora of the fuzz targets (docs/fuzzing.md) into
# BUILD_DIR/fuzz-seeds/<target>/ from the shared third-party assets (read in
# place, never copied into the repository) and the committed hand-written
# seeds in tests/fuzz/seeds/<target>/.
#
#   tests/fuzz/seed_corpus.sh BUILD_DIR [ASSETS_DIR]
#
#   fuzz_glb             every .glb / .vrm of ASSETS_DIR up to MAX_LEN bytes
#   fuzz_gltf            every .gltf with its buffers and (cut) images, packed
#                        by pack_gltf.py into the fuzz_gltf input format
#   fuzz_baked           baked outputs (up to MAX_LEN_BAKED bytes) of a few
#                        small assets made with the toonbake CLI, plus the
#                        small raw GLBs; the bakes are skipped when there is no
#                        CLI ($TOONBAKE, else BUILD_DIR/cli/toonbake)
#   fuzz_toon_config     tests/fuzz/seeds/fuzz_toon_config/
#   fuzz_batch_manifest  tests/fuzz/seeds/fuzz_batch_manifest/
#
# Files are named by their SHA-1 (libFuzzer's convention), so re-running adds
# nothing twice. ASSETS_DIR defaults to ../shared/assets beside the repository.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
BUILD_DIR="$(cd "${1:?usage: seed_corpus.sh BUILD_DIR [ASSETS_DIR]}" && pwd)"
ASSETS="${2:-$root/../shared/assets}"
MAX_LEN="${MAX_LEN:-262144}"               # the runner's -max_len for fuzz_glb and fuzz_gltf
MAX_LEN_BAKED="${MAX_LEN_BAKED:-1048576}"  # and for fuzz_baked (baked files are bigger)
out="$BUILD_DIR/fuzz-seeds"

add() {  # add TARGET FILE: copies FILE into the target's corpus under its SHA-1
  local sum
  sum=$(sha1sum "$2" | cut -d' ' -f1)
  cp "$2" "$out/$1/$sum"
}

for t in fuzz_glb fuzz_gltf fuzz_baked fuzz_toon_config fuzz_batch_manifest; do
  mkdir -p "$out/$t"
  if [ -d "$here/seeds/$t" ]; then
    for f in "$here/seeds/$t"/*; do [ -f "$f" ] && add "$t" "$f"; done
  fi
done

if [ ! -d "$ASSETS" ]; then
  echo "seed_corpus: no assets at $ASSETS: only the committed seeds" >&2
else
  # fuzz_glb: binary containers.
  while IFS= read -r -d '' f; do
    add fuzz_glb "$f"
  done < <(find "$ASSETS" -type f \( -iname '*.glb' -o -iname '*.vrm' \) -size -"$((MAX_LEN + 1))"c -print0)

  # fuzz_gltf: JSON documents with their side files.
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  skipped=0
  while IFS= read -r -d '' f; do
    if python3 "$here/pack_gltf.py" --max-total-bytes "$MAX_LEN" "$f" "$tmp/packed"; then
      add fuzz_gltf "$tmp/packed"
    else
      skipped=$((skipped + 1))
    fi
  done < <(find "$ASSETS" -type f -iname '*.gltf' -print0)
  ((skipped == 0)) || echo "seed_corpus: fuzz_gltf: $skipped .gltf files over $MAX_LEN bytes skipped" >&2

  # fuzz_baked: what `toonbake bake` writes, plus small raw GLBs (the runtime
  # refuses many of them, early: cheap, and they cover the container code).
  while IFS= read -r -d '' f; do
    add fuzz_baked "$f"
  done < <(find "$ASSETS" -type f \( -iname '*.glb' -o -iname '*.vrm' \) -size -65537c -print0)
  cli="${TOONBAKE:-$BUILD_DIR/cli/toonbake}"
  if [ -x "$cli" ]; then
    # A sanitizer build of the CLI reports its leaks at exit; that is not what
    # these bakes are for.
    export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=0}"
    bake() {  # bake NAME ARGS...: one baked seed (skipped when it fails or is too big)
      local name=$1 size
      shift
      if ! timeout 300 "$cli" bake "$@" -o "$tmp/$name.glb" -q --max-texture-size 16 >"$tmp/log" 2>&1; then
        echo "seed_corpus: fuzz_baked: $name skipped: $(tail -n1 "$tmp/log")" >&2
      elif size=$(stat -c %s "$tmp/$name.glb") && ((size > MAX_LEN_BAKED)); then
        echo "seed_corpus: fuzz_baked: $name skipped: $size bytes > $MAX_LEN_BAKED" >&2
      else
        add fuzz_baked "$tmp/$name.glb"
        echo "seed_corpus: fuzz_baked: baked $name ($size bytes)"
      fi
    }
    i=0
    for rel in \
      google-draco/testdata/Box/glTF/Box.gltf \
      google-draco/testdata/CesiumMan/glTF_Binary/CesiumMan.glb \
      google-draco/testdata/InterpolationTest/glTF/InterpolationTest.gltf \
      google-draco/testdata/VertexColorTest/glTF/VertexColorTest.gltf \
      assimp/test/models/glTF2/MorphStressTest/glTF/MorphStressTest.gltf \
      bevy/assets/models/AlienCake/alien.glb \
      bevy/assets/models/AlienCake/cakeBirthday.glb \
      gltf-transform/packages/extensions/test/in/BoxMeshopt.glb \
      gltf-transform/packages/functions/test/in/many-cubes.gltf \
      vrm-specification/samples/VRMC_materials_mtoon_UV_Animation_Test/vrm/VRMC_materials_mtoon_UV_Animation_Test.vrm \
      three-vrm/packages/three-vrm-materials-mtoon/examples/models/cube.gltf \
      godot-vrm/vrm_samples/Godette_vrm_v4.vrm; do
      i=$((i + 1))
      if [ -f "$ASSETS/$rel" ]; then bake "asset$i" "$ASSETS/$rel"; fi
    done
    # The runtime's EXT_meshopt_compression decoder (--compress): two small ones.
    for rel in google-draco/testdata/Box/glTF/Box.gltf bevy/assets/models/AlienCake/alien.glb; do
      i=$((i + 1))
      if [ -f "$ASSETS/$rel" ]; then bake "asset$i" "$ASSETS/$rel" --compress; fi
    done
    # (The vr-level fixture bakes to ~3.5 MB: too big for a seed.)
  else
    echo "seed_corpus: fuzz_baked: no toonbake CLI at $cli (set TOONBAKE=...): no baked seeds" >&2
  fi
fi

for t in fuzz_glb fuzz_gltf fuzz_baked fuzz_toon_config fuzz_batch_manifest; do
  echo "seed_corpus: $t: $(find "$out/$t" -type f | wc -l) seeds, $(du -sh "$out/$t" | cut -f1) in $out/$t"
done
