// `toonbake batch`: the command-line side (flags, progress display, signals,
// report files). The work itself is bake/batch.h.
#pragma once

#include <CLI/CLI.hpp>

#include "bake/batch.h"
#include "cli/bake_flags.h"

namespace toonbake {

struct BatchCommand {
  BatchOptions options;
  BakeFlags bake;
  std::string shard = "1/1";
  std::string maxMemory;
  std::string reportPath;
  std::string junitPath;
  bool quiet = false;
};

CLI::App* addBatchCommand(CLI::App& app, BatchCommand& command);

// Runs it; returns the exit code (0 all good, 1 an asset failed or the run
// was stopped, 2 usage). Throws BatchUsageError for usage problems.
int runBatchCommand(BatchCommand& command);

}  // namespace toonbake
