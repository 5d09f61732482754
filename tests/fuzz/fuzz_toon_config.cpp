// fuzz_toon_config: the --config reader, parseToonConfig(path)
// (material/toon_config.cpp; docs/fuzzing.md).
//
// The input is the config file: written to "toon.json" in a private
// directory (reused, overwritten each run) and read through the path entry
// point, as `toonbake bake --config` does.
// Expected: toonbake::ConfigError (documented: unreadable file, bad JSON,
// unknown key, wrong type, value out of range).
#include <cstddef>
#include <cstdint>

#include "material/toon_materials.h"
#include "scene/error.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto& dir = toonbake::fuzz::processDir("fuzz-toon-config");
  const std::filesystem::path file = dir.path() / "toon.json";
  toonbake::fuzz::writeFile(file, data, size);
  try {
    const toonbake::ToonOptions options = toonbake::parseToonConfig(file);
    (void)options;
  } catch (const toonbake::ConfigError&) {
  } catch (const std::exception& e) {
    toonbake::fuzz::unexpected(e);
  }
  return 0;
}
