// fuzz_glb: the scene loader on GLB bytes (docs/fuzzing.md).
//
// The input is the whole .glb file. It goes to toonbake::parseAsset with the
// display name "fuzz.glb" (so it is always read as a GLB container) and an
// empty asset directory, so every external URI resolves to nothing.
// Expected: toonbake::AssetError (the loader's one documented error).
#include <cstddef>
#include <cstdint>
#include <span>

#include "scene/error.h"
#include "scene/loader.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto& dir = toonbake::fuzz::processDir("fuzz-glb");
  toonbake::LoadOptions options;
  options.allowMissingImages = true;  // go on past a missing external image: more of the file is read
  try {
    toonbake::LoadReport report;
    toonbake::Scene scene =
        toonbake::parseAsset(std::span<const uint8_t>(data, size), "fuzz.glb", dir.path(), &report, options);
    (void)scene;
  } catch (const toonbake::AssetError&) {
  } catch (const std::exception& e) {
    toonbake::fuzz::unexpected(e);
  }
  return 0;
}
