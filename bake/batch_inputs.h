// What `toonbake batch` works on: files, directories (recursive: .gltf, .glb,
// .vrm) and JSON manifests, expanded into a sorted list of assets, each with
// the relative path its output takes under the output directory (the output
// tree mirrors the input tree), and split deterministically into shards.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "scene/scene.h"

namespace toonbake {

struct BatchItem {
  std::filesystem::path input;
  std::string relative;  // output path under OUT_DIR, '/'-separated; also the asset's name in reports
  Json options;          // per-asset overrides from a manifest (object), or null
};

// A problem with the command line or a manifest (exit code 2), not with an asset.
class BatchUsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Manifest format (a file ending in .json):
//   {"root": "../art", "options": {...defaults...},
//    "assets": ["a.glb", {"input": "b.gltf", "options": {"draco": true}}]}
// Paths are relative to `root` (itself relative to the manifest; default:
// the manifest's directory) and must stay inside it; outputs mirror them.
// `exclude` lists directories never scanned (the output and cache folders).
std::vector<BatchItem> collectBatchInputs(const std::vector<std::string>& inputs,
                                          const std::vector<std::filesystem::path>& exclude);

// Shard k of n (1-based): every item lands in exactly one shard, decided by a
// hash of its relative path, so adding an asset never moves the others.
std::vector<BatchItem> selectShard(const std::vector<BatchItem>& items, int k, int n);

// "K/N" → {k, n}; throws BatchUsageError.
std::pair<int, int> parseShard(const std::string& text);

}  // namespace toonbake
