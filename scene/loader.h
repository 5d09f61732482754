// glTF 2.0 / GLB → Scene. Everything a pass relies on is checked here, with
// errors that name the file and the JSON pointer of the offending element;
// a document that loads is safe for every later pass.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "scene/scene.h"

namespace toonbake {

struct LoadOptions {
  // An external image file that does not exist becomes an image with no data
  // and a warning (the material pass then puts a placeholder in), instead of
  // an error. URIs that leave the asset's directory are refused regardless.
  bool allowMissingImages = false;
  // Threads that read meshes (parallel_for.h's convention); the Scene, its
  // warnings and the error reported are the same for any count.
  int threads = 1;
};

struct LoadReport {
  std::vector<std::string> warnings;  // e.g. extensions dropped because they reference binary layout
  bool usedDraco = false;
  bool usedMeshopt = false;
  bool usedQuantization = false;
};

// Reads `path` and the files it references (inside its own directory only).
Scene loadAsset(const std::filesystem::path& path, LoadReport* report = nullptr, const LoadOptions& options = {});

// The same from bytes already in memory; `displayName` appears in errors and
// external URIs resolve inside `assetDir`.
Scene parseAsset(std::span<const uint8_t> bytes, const std::string& displayName, const std::filesystem::path& assetDir,
                 LoadReport* report = nullptr, const LoadOptions& options = {});

// Extensions a document may list in extensionsRequired.
bool isSupportedRequiredExtension(const std::string& name);

}  // namespace toonbake
