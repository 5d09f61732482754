#include "cli/batch_command.h"

#include <csignal>
#include <cstdio>
#include <cstdlib>

#include <unistd.h>

#include <fmt/format.h>

#include "scene/atomic_file.h"

namespace toonbake {

namespace {

std::atomic<bool> gStop{false};
volatile std::sig_atomic_t gSignal = 0;

extern "C" void onStopSignal(int signal) {
  gSignal = signal;
  gStop.store(true);
}

// The live line on a terminal, or one line per asset otherwise.
class ProgressPrinter {
 public:
  explicit ProgressPrinter(bool quiet)
      : live_(!quiet && ::isatty(STDERR_FILENO)), color_(live_ && std::getenv("NO_COLOR") == nullptr) {}

  void operator()(const BatchProgress& p) {
    if (p.finished) printFinished(*p.finished);
    if (!live_) return;
    const double eta = p.done ? p.elapsedSeconds / double(p.done) * double(p.total - p.done) : 0;
    std::string line = fmt::format("[{}/{}] {} failed  {:.1f}s  ETA {}", p.done, p.total, p.failed, p.elapsedSeconds,
                                   p.done ? fmt::format("{:.1f}s", eta) : std::string("?"));
    if (!p.current.empty()) line += "  " + p.current;
    std::fprintf(stderr, "\r\033[K%s", line.c_str());
    std::fflush(stderr);
    dirty_ = true;
  }

  void finish() {
    if (dirty_) std::fprintf(stderr, "\r\033[K");
  }

 private:
  void printFinished(const BatchAssetResult& r) {
    if (live_ && r.status != AssetStatus::Failed) return;  // the live line shows the rest
    if (dirty_) std::fprintf(stderr, "\r\033[K");
    dirty_ = false;
    if (r.status == AssetStatus::Failed) {
      std::fprintf(stderr, "%sFAILED%s %s: %s\n", color_ ? "\033[31m" : "", color_ ? "\033[0m" : "",
                   r.item.relative.c_str(), r.error.c_str());
    } else {
      std::fprintf(stderr, "%s %s (%.0f ms)\n", statusName(r.status), r.item.relative.c_str(), r.milliseconds);
    }
  }

  bool live_;
  bool color_;
  bool dirty_ = false;
};

void writeText(const std::string& path, const std::string& text) {
  writeFileAtomically(path, text.data(), text.size());
}

}  // namespace

CLI::App* addBatchCommand(CLI::App& app, BatchCommand& c) {
  CLI::App* batch = app.add_subcommand("batch", "Bake many assets: files, directories (recursive) or JSON manifests");
  batch->add_option("INPUT", c.options.inputs, "files, directories (.gltf/.glb/.vrm, recursive) or manifest .json")
      ->required();
  batch->add_option("-o,--output", c.options.outDir, "output directory (mirrors the input tree)")->required();
  batch->add_option("-j,--jobs", c.options.jobs, "worker threads (default: the number of cores; never more)")
      ->check(CLI::Range(1, 4096));
  batch->add_option("--cache", c.options.cacheDir, "content-addressed cache directory");
  batch->add_option("--shard", c.shard, "K/N: bake only shard K of N (deterministic split)")->capture_default_str();
  batch->add_option("--max-memory", c.maxMemory, "memory budget for assets loaded at once (e.g. 2G)");
  batch->add_option("--report", c.reportPath, "write a JSON report (per asset: status, timings, figures, error)");
  batch->add_option("--junit", c.junitPath, "write JUnit XML (one testcase per asset)");
  batch->add_flag("-q,--quiet", c.quiet, "one plain line per asset, no live progress line");
  addBakeFlags(batch, c.bake);
  return batch;
}

int runBatchCommand(BatchCommand& c) {
  std::tie(c.options.shardIndex, c.options.shardCount) = parseShard(c.shard);
  c.options.bake = resolveBakeFlags(c.bake);
  if (!c.maxMemory.empty()) c.options.maxMemoryBytes = parseByteSize(c.maxMemory);

  std::signal(SIGTERM, onStopSignal);
  std::signal(SIGINT, onStopSignal);
  ProgressPrinter printer(c.quiet);
  const BatchResult result = runBatch(c.options, std::ref(printer), &gStop);
  printer.finish();

  if (!c.reportPath.empty()) writeText(c.reportPath, batchReportToJson(result).dump(2) + "\n");
  if (!c.junitPath.empty()) writeText(c.junitPath, batchReportToJUnit(result));
  std::fprintf(stderr, "batch: %zu assets: %zu baked, %zu cached, %zu failed%s in %.2f s (%d jobs)\n",
               result.assets.size(), result.baked, result.cached, result.failed,
               result.notRun ? fmt::format(", {} not run (stopped)", result.notRun).c_str() : "", result.seconds,
               result.jobs);
  if (gSignal) return 128 + int(gSignal);
  return result.failed || result.notRun ? 1 : 0;
}

}  // namespace toonbake
