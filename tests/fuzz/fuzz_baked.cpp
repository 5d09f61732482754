// fuzz_baked: the runtime's loader for baked files (docs/fuzzing.md).
//
// loadBakedFile() takes a path only, so the input is written to "fuzz.glb" in
// a private, otherwise empty directory (reused, overwritten each run): a GLB
// when it starts with "glTF", else JSON; buffer URIs resolve to nothing.
// Images are decoded (stb_image) but capped at 2^20 pixels to keep runs cheap.
// A scene that loads then goes through applyAnimation (animation 0),
// worldMatrices, drawnNodes and nodeLocalBounds, as the renderer would.
// Expected: toonbake::rt::LoadError (the runtime loader's one documented error).
#include <cstddef>
#include <cstdint>

#include "tests/fuzz/fuzz_util.h"
#include "toonbake/baked_scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto& dir = toonbake::fuzz::processDir("fuzz-baked");
  const std::filesystem::path file = dir.path() / "fuzz.glb";
  toonbake::fuzz::writeFile(file, data, size);
  toonbake::rt::LoadOptions options;
  options.maxImagePixels = 1u << 20;
  try {
    toonbake::rt::BakedScene scene = toonbake::rt::loadBakedFile(file, options);
    // The loader promises the renderer can use whatever loads: run the scene
    // helpers the renderer calls right after loading.
    if (!scene.animations.empty()) toonbake::rt::applyAnimation(scene, 0, 0.5f);
    (void)toonbake::rt::worldMatrices(scene);
    for (int node : toonbake::rt::drawnNodes(scene)) {
      toonbake::rt::Vec3 lo, hi;
      (void)toonbake::rt::nodeLocalBounds(scene, node, lo, hi);
    }
  } catch (const toonbake::rt::LoadError&) {
  } catch (const std::exception& e) {
    toonbake::fuzz::unexpected(e);
  }
  return 0;
}
