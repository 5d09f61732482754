// fuzz_batch_manifest: the `toonbake batch` manifest reader and the per-asset
// option overrides (bake/batch_inputs.h, bake/bake_options_json.h;
// docs/fuzzing.md).
//
// The input is one JSON text, used twice:
//   1. as a manifest file: written to "manifest.json" in a private directory
//      and read by collectBatchInputs({that path}, {}); every item's options
//      then go through applyOptionOverrides(BakeOptions{}, options, input),
//      as `toonbake batch` does;
//   2. parsed with nlohmann::json (parse errors are not interesting here):
//      when it is an object, it and its "options" member (when an object)
//      are fed to applyOptionOverrides directly as overrides objects.
// A "config" option names a toon config file that applyOptionOverrides
// reads; so that the fuzzer cannot make it read /dev/zero or files outside
// the harness, a string value "toon.json" is mapped to a valid config in the
// private directory and every other string to a file that does not exist.
// Expected: toonbake::BatchUsageError (manifest / option problems) and
// toonbake::ConfigError (the config file an override names).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "bake/bake_options_json.h"
#include "bake/batch_inputs.h"
#include "scene/error.h"
#include "tests/fuzz/fuzz_util.h"

namespace {

// The private directory, with the one valid toon config in it.
const toonbake::fuzz::TempDir& harnessDir() {
  const toonbake::fuzz::TempDir& dir = toonbake::fuzz::processDir("fuzz-batch-manifest");
  static const bool written = [&dir] {
    const std::string config = R"({"defaults": {"bands": 4, "rim": {"strength": 0.5}},
                                   "materials": [{"match": "Glass*", "outline": {"mode": "none"}}]})";
    toonbake::fuzz::writeFile(dir.path() / "toon.json", reinterpret_cast<const uint8_t*>(config.data()), config.size());
    return true;
  }();
  (void)written;
  return dir;
}

toonbake::Json confineConfig(toonbake::Json options) {
  if (options.is_object()) {
    auto it = options.find("config");
    if (it != options.end() && it->is_string())
      *it = (harnessDir().path() / (it->get<std::string>() == "toon.json" ? "toon.json" : "missing.json")).string();
  }
  return options;
}

void overrides(const toonbake::Json& options, const std::string& where) {
  try {
    (void)toonbake::applyOptionOverrides(toonbake::BakeOptions{}, confineConfig(options), where);
  } catch (const toonbake::BatchUsageError&) {
  } catch (const toonbake::ConfigError&) {
  } catch (const std::exception& e) {
    toonbake::fuzz::unexpected(e);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const toonbake::fuzz::TempDir& dir = harnessDir();
  const std::filesystem::path manifest = dir.path() / "manifest.json";
  toonbake::fuzz::writeFile(manifest, data, size);

  // 1. The manifest file, then each item's options.
  std::vector<toonbake::BatchItem> items;
  try {
    items = toonbake::collectBatchInputs({manifest.string()}, {});
  } catch (const toonbake::BatchUsageError&) {
  } catch (const std::exception& e) {
    toonbake::fuzz::unexpected(e);
  }
  for (const toonbake::BatchItem& item : items) overrides(item.options, item.input.string());

  // 2. The same text as an overrides object.
  const toonbake::Json doc = toonbake::Json::parse(data, data + size, nullptr, /*allow_exceptions=*/false);
  if (doc.is_object()) {
    overrides(doc, "fuzz");
    auto options = doc.find("options");
    if (options != doc.end() && options->is_object()) overrides(*options, "fuzz");
  }
  return 0;
}
