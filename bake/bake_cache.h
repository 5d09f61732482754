// The content-addressed bake cache of `toonbake batch --cache DIR`.
//
// Key: SHA-256 over the toonbake version, the canonical bake options, the
// output file name, the input file and every file it references (buffers,
// images), so any change to any of them misses. An entry is a directory
// DIR/<2 hex>/<64 hex>/ with the output files and meta.json (their sizes and
// SHA-256 and the bake report). Entries are built in DIR/tmp/ and renamed into
// place, so a killed run leaves no half entry; an entry whose files do not
// match meta.json is treated as corrupt, removed and rebuilt.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "scene/scene.h"

namespace toonbake {

struct CacheKey {
  std::string hex;
};

// Throws AssetError when the input or a referenced file cannot be read or
// resolved (the bake would fail the same way).
CacheKey computeCacheKey(const std::filesystem::path& input, const std::string& outputName, const Json& options);

class BakeCache {
 public:
  explicit BakeCache(std::filesystem::path dir);

  enum class Lookup { Miss, Hit, Corrupt };
  // On a hit, writes the cached files into `outputDir` (atomically each,
  // under the names they were stored with) and returns the stored bake
  // report in `report`.
  Lookup restore(const CacheKey& key, const std::filesystem::path& outputDir, Json& report) const;
  // Stores the files just written at `outputs`. Failures are not errors for
  // the bake (the cache is an optimisation); returns false then.
  // sha256: of each output as the bake wrote it (WrittenAsset::sha256); an
  // output whose bytes differ now is not stored (false).
  bool store(const CacheKey& key, const std::vector<std::filesystem::path>& outputs,
             const std::vector<std::string>& sha256, const Json& report) const;
  // Removes temporaries a killed run left behind.
  void removeStaleTemporaries() const;

 private:
  std::filesystem::path entryDir(const CacheKey& key) const;
  std::filesystem::path dir_;
};

}  // namespace toonbake
