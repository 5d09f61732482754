// `toonbake batch`: bake many assets in one run, for CI. One pool of worker
// threads for the whole run; a memory budget keeps several huge assets from
// loading at once; a bad asset is reported and skipped, never stopping or
// corrupting the others; outputs are atomic and do not depend on the number
// of jobs (each asset is baked exactly as `toonbake bake` would).
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "bake/batch_inputs.h"
#include "bake/pipeline.h"

namespace toonbake {

struct BatchOptions {
  std::vector<std::string> inputs;
  std::filesystem::path outDir;
  int jobs = 0;  // 0: the number of cores
  std::optional<std::filesystem::path> cacheDir;
  int shardIndex = 1, shardCount = 1;
  uint64_t maxMemoryBytes = 0;  // 0: no budget
  BakeOptions bake;
};

enum class AssetStatus { Baked, Cached, Failed, NotRun };
const char* statusName(AssetStatus s);

struct BatchAssetResult {
  BatchItem item;
  std::filesystem::path output;
  AssetStatus status = AssetStatus::NotRun;
  double milliseconds = 0;
  std::string error;  // one line, for Failed
  Json report;        // bake report (figures, timings) for Baked and Cached
  bool cacheWasCorrupt = false;
};

struct BatchProgress {
  size_t done = 0, total = 0, failed = 0;
  std::string current;                         // the asset just started, or ""
  const BatchAssetResult* finished = nullptr;  // the asset just finished, or null
  double elapsedSeconds = 0;
};

struct BatchResult {
  std::vector<BatchAssetResult> assets;  // in input order
  double seconds = 0;
  int jobs = 1;
  size_t baked = 0, cached = 0, failed = 0, notRun = 0;
  // The process, for soak tests and CI dashboards: open file descriptors when
  // the run started and ended (equal unless something leaks), peak RSS.
  size_t openFilesAtStart = 0, openFilesAtEnd = 0;
  uint64_t peakResidentBytes = 0;
};

// Throws BatchUsageError for command-line or manifest problems (exit 2).
// `progress` is called under a lock, from worker threads. Setting `stop`
// lets running assets finish and starts no new ones.
BatchResult runBatch(const BatchOptions& options, const std::function<void(const BatchProgress&)>& progress,
                     const std::atomic<bool>* stop);

// The JSON report and the JUnit XML of a run.
Json batchReportToJson(const BatchResult& result);
std::string batchReportToJUnit(const BatchResult& result);

// "512M", "2G", "1048576" → bytes; throws BatchUsageError.
uint64_t parseByteSize(const std::string& text);

}  // namespace toonbake
