// The options of `bake`, shared by `batch` (every bake option applies to a
// batch too). Parsed flags are turned into BakeOptions by resolveBakeFlags.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "bake/pipeline.h"

namespace toonbake {

struct BakeFlags {
  BakeOptions options;
  std::string toonConfig;
  bool noToonMaterials = false;
  bool noBatching = false, noMaterialFamilies = false, noInstancing = false, noMerge = false, noAtlases = false;
  bool noLod = false;
  bool noQuantize = false;
};

void addBakeFlags(CLI::App* command, BakeFlags& flags);

// Reads the --config file. Throws ConfigError (exit 2).
BakeOptions resolveBakeFlags(const BakeFlags& flags);

}  // namespace toonbake
