// fuzz_gltf: the scene loader on a JSON .gltf with a virtual set of side
// files (docs/fuzzing.md). The input format is in tests/fuzz/virtual_files.h:
// chunk 0 is the JSON, later chunks are "name\0bytes" side files.
//
// Per run, the side files are written into a fresh temporary directory
// (removed afterwards) and the JSON is parsed by toonbake::parseAsset as
// "fuzz.gltf" with that directory as the asset directory, so buffer and image
// URIs, Draco (KHR_draco_mesh_compression) and meshopt
// (EXT_meshopt_compression) payloads in bufferViews all come from the input.
// Expected: toonbake::AssetError (the loader's one documented error).
#include <cstddef>
#include <cstdint>
#include <span>
#include <system_error>

#include "scene/error.h"
#include "scene/loader.h"
#include "tests/fuzz/fuzz_util.h"
#include "tests/fuzz/virtual_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const toonbake::fuzz::VirtualFiles input = toonbake::fuzz::splitVirtualFiles(data, size);
  const toonbake::fuzz::TempDir dir("fuzz-gltf");
  for (const toonbake::fuzz::SideFile& f : input.files) {
    const std::filesystem::path path = dir.path() / f.name;
    std::error_code ec;
    std::filesystem::create_directories(path.parent_path(), ec);
    // A name that is also a directory ("a" and "a/b"): the file is skipped.
    if (ec || std::filesystem::is_directory(path, ec)) continue;
    toonbake::fuzz::writeFile(path, f.data, f.size);
  }
  toonbake::LoadOptions options;
  options.allowMissingImages = true;  // go on past a missing external image: more of the file is read
  try {
    toonbake::LoadReport report;
    toonbake::Scene scene = toonbake::parseAsset(std::span<const uint8_t>(input.json, input.jsonSize), "fuzz.gltf",
                                                 dir.path(), &report, options);
    (void)scene;
  } catch (const toonbake::AssetError&) {
  } catch (const std::exception& e) {
    toonbake::fuzz::unexpected(e);
  }
  return 0;
}
