#include "bake/batch.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <new>
#include <thread>

#include <fmt/format.h>

#include "bake/bake_cache.h"
#include "bake/bake_options_json.h"
#include "bake/memory_estimate.h"
#include "scene/atomic_file.h"
#include "scene/error.h"
#include "scene/parallel_for.h"
#include "scene/version.h"

namespace toonbake {

namespace fs = std::filesystem;

const char* statusName(AssetStatus s) {
  switch (s) {
    case AssetStatus::Baked: return "baked";
    case AssetStatus::Cached: return "cached";
    case AssetStatus::Failed: return "failed";
    case AssetStatus::NotRun: return "not-run";
  }
  return "?";
}

namespace {

double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// Bytes reserved while an asset is loaded and baked. Waits while others hold
// the budget; an asset larger than the whole budget runs alone.
class MemoryBudget {
 public:
  explicit MemoryBudget(uint64_t limit) : limit_(limit) {}
  void acquire(uint64_t bytes) {
    if (!limit_) return;
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [&] { return inUse_ == 0 || inUse_ + bytes <= limit_; });
    inUse_ += bytes;
  }
  void release(uint64_t bytes) {
    if (!limit_) return;
    {
      std::lock_guard lock(mutex_);
      inUse_ -= bytes;
    }
    changed_.notify_all();
  }

 private:
  uint64_t limit_;
  uint64_t inUse_ = 0;
  std::mutex mutex_;
  std::condition_variable changed_;
};

std::string oneLine(std::string s) {
  for (char& ch : s)
    if (ch == '\n' || ch == '\r') ch = ' ';
  return s;
}

// This process's open file descriptors (the entries of /proc/self/fd, less the
// one the listing itself holds): a leak shows as growth over a run.
size_t openFileDescriptors() {
  size_t n = 0;
  std::error_code ec;
  for (fs::directory_iterator it("/proc/self/fd", ec), end; !ec && it != end; it.increment(ec)) ++n;
  return n > 0 ? n - 1 : 0;
}

uint64_t peakResidentBytes() {
  rusage usage{};
  return ::getrusage(RUSAGE_SELF, &usage) == 0 ? uint64_t(usage.ru_maxrss) * 1024 : 0;
}
}  // namespace

BatchResult runBatch(const BatchOptions& options, const std::function<void(const BatchProgress&)>& progress,
                     const std::atomic<bool>* stop) {
  const auto start = std::chrono::steady_clock::now();
  const size_t openFilesAtStart = openFileDescriptors();
  std::vector<fs::path> exclude = {options.outDir};
  if (options.cacheDir) exclude.push_back(*options.cacheDir);
  std::vector<BatchItem> items = collectBatchInputs(options.inputs, exclude);
  items = selectShard(items, options.shardIndex, options.shardCount);

  // Every manifest override is checked before any work starts.
  std::vector<BakeOptions> perItem;
  for (const BatchItem& item : items)
    perItem.push_back(applyOptionOverrides(options.bake, item.options, item.input.string()));

  std::error_code ec;
  fs::create_directories(options.outDir, ec);
  if (ec) throw BatchUsageError(options.outDir.string() + ": cannot create the output directory: " + ec.message());
  removeStaleTemporaries(options.outDir);
  std::optional<BakeCache> cache;
  if (options.cacheDir) {
    fs::create_directories(*options.cacheDir, ec);
    if (ec) throw BatchUsageError(options.cacheDir->string() + ": cannot create the cache directory: " + ec.message());
    cache.emplace(*options.cacheDir);
    cache->removeStaleTemporaries();
  }

  const int cores = hardwareThreads();
  int jobs = options.jobs > 0 ? std::min(options.jobs, cores) : cores;
  jobs = int(std::max<size_t>(1, std::min<size_t>(size_t(jobs), items.size())));
  // One pool for the run: with one job the passes may use every core inside
  // an asset; with several, each asset's passes run on its worker alone, so
  // there are never more threads than cores. Outputs do not depend on it.
  for (BakeOptions& o : perItem) {
    const int inside = jobs == 1 ? std::min(cores, options.jobs > 0 ? options.jobs : cores) : 1;
    o.threads = inside;
  }

  BatchResult result;
  result.jobs = jobs;
  result.assets.resize(items.size());
  MemoryBudget budget(options.maxMemoryBytes);
  std::mutex progressMutex;
  BatchProgress state;
  state.total = items.size();
  std::vector<fs::path> emptyDirsToRemove;  // made for failed assets; removed once every worker is done

  auto process = [&](size_t i) {
    BatchAssetResult& r = result.assets[i];
    r.item = items[i];
    r.output = options.outDir / fs::path(items[i].relative);
    {
      std::lock_guard lock(progressMutex);
      state.current = items[i].relative;
      state.finished = nullptr;
      state.elapsedSeconds = secondsSince(start);
      if (progress) progress(state);
    }
    const auto t0 = std::chrono::steady_clock::now();
    // Folders made for an asset that then fails are removed again, so a bad
    // asset leaves nothing behind.
    std::vector<fs::path> madeDirs;
    std::error_code existsError;
    for (fs::path d = r.output.parent_path(); !d.empty() && d != options.outDir && !fs::exists(d, existsError);
         d = d.parent_path())
      madeDirs.push_back(d);
    try {
      fs::create_directories(r.output.parent_path());
      std::optional<CacheKey> key;
      if (cache) {
        try {
          key = computeCacheKey(r.item.input, r.output.filename().string(), bakeOptionsToJson(perItem[i]));
        } catch (const AssetError&) {
          // Unreadable input or reference: the bake below reports it.
        }
      }
      BakeCache::Lookup lookup = BakeCache::Lookup::Miss;
      if (key) lookup = cache->restore(*key, r.output.parent_path(), r.report);
      if (lookup == BakeCache::Lookup::Hit) {
        r.status = AssetStatus::Cached;
      } else {
        r.cacheWasCorrupt = lookup == BakeCache::Lookup::Corrupt;
        const uint64_t reserve = options.maxMemoryBytes ? estimateBakeMemory(r.item.input, perItem[i].threads) : 0;
        BakeReport baked;
        budget.acquire(reserve);
        try {
          BakeOptions itemOptions = perItem[i];
          itemOptions.write.hashFiles = key.has_value();  // the cache records what was written
          baked = bakeFile(r.item.input, r.output, itemOptions);
          budget.release(reserve);
          r.report = bakeReportToJson(baked, r.item.relative, r.item.relative);
        } catch (...) {
          budget.release(reserve);
          throw;
        }
        r.status = AssetStatus::Baked;
        if (key) cache->store(*key, baked.files, baked.fileSha256, r.report);
      }
    } catch (const AssetError& e) {
      r.status = AssetStatus::Failed;
      r.error = oneLine(e.what());
    } catch (const std::bad_alloc&) {
      r.status = AssetStatus::Failed;
      r.error = r.item.input.filename().string() + ": out of memory";
    } catch (const std::exception& e) {
      r.status = AssetStatus::Failed;
      r.error = r.item.input.filename().string() + ": " + oneLine(e.what());
    }
    if (r.status == AssetStatus::Failed) {
      std::lock_guard lock(progressMutex);
      emptyDirsToRemove.insert(emptyDirsToRemove.end(), madeDirs.begin(), madeDirs.end());
    }
    r.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::lock_guard lock(progressMutex);
    ++state.done;
    if (r.status == AssetStatus::Failed) ++state.failed;
    state.current.clear();
    state.finished = &r;
    state.elapsedSeconds = secondsSince(start);
    if (progress) progress(state);
  };

  parallelFor(items.size(), jobs, [&](size_t i) {
    if (stop && stop->load()) return;
    process(i);
  });
  // Deepest first; removing only succeeds while a folder is empty, so one
  // that a good asset shares stays.
  std::sort(emptyDirsToRemove.begin(), emptyDirsToRemove.end(),
            [](const fs::path& a, const fs::path& b) { return a.string().size() > b.string().size(); });
  for (const fs::path& d : emptyDirsToRemove) {
    std::error_code rm;
    fs::remove(d, rm);
  }

  for (size_t i = 0; i < result.assets.size(); ++i) {
    BatchAssetResult& r = result.assets[i];
    if (r.item.relative.empty()) {  // never started (stopped)
      r.item = items[i];
      r.output = options.outDir / fs::path(items[i].relative);
    }
    switch (r.status) {
      case AssetStatus::Baked: ++result.baked; break;
      case AssetStatus::Cached: ++result.cached; break;
      case AssetStatus::Failed: ++result.failed; break;
      case AssetStatus::NotRun: ++result.notRun; break;
    }
  }
  result.seconds = secondsSince(start);
  result.openFilesAtStart = openFilesAtStart;
  result.openFilesAtEnd = openFileDescriptors();
  result.peakResidentBytes = peakResidentBytes();
  return result;
}

Json batchReportToJson(const BatchResult& result) {
  Json j = Json::object();
  j["toonbake"] = TOONBAKE_VERSION;
  j["assets"] = result.assets.size();
  j["baked"] = result.baked;
  j["cached"] = result.cached;
  j["failed"] = result.failed;
  j["notRun"] = result.notRun;
  j["jobs"] = result.jobs;
  j["seconds"] = result.seconds;
  j["process"] = {{"openFilesAtStart", result.openFilesAtStart},
                  {"openFilesAtEnd", result.openFilesAtEnd},
                  {"peakResidentBytes", result.peakResidentBytes}};
  Json list = Json::array();
  for (const BatchAssetResult& r : result.assets) {
    Json a = Json::object();
    a["asset"] = r.item.relative;
    a["input"] = r.item.input.string();
    a["output"] = r.output.string();
    a["status"] = statusName(r.status);
    a["milliseconds"] = r.milliseconds;
    if (r.status == AssetStatus::Failed) a["error"] = r.error;
    if (r.cacheWasCorrupt) a["cacheEntryWasCorrupt"] = true;
    if (!r.report.is_null()) {
      a["inputFigures"] = r.report.value("input", Json::object()).value("figures", Json::object());
      a["outputFigures"] = r.report.value("output", Json::object()).value("figures", Json::object());
      a["timings"] = r.report.value("timings", Json::array());
    }
    list.push_back(std::move(a));
  }
  j["results"] = std::move(list);
  return j;
}

namespace {
std::string xmlEscape(const std::string& s) {
  std::string out;
  for (unsigned char ch : s) {
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default:
        if (ch < 0x20 && ch != '\t' && ch != '\n') out += ' ';  // not allowed in XML 1.0
        else out += char(ch);
    }
  }
  return out;
}
}  // namespace

std::string batchReportToJUnit(const BatchResult& result) {
  const std::string counts = fmt::format("tests=\"{}\" failures=\"{}\" errors=\"0\" skipped=\"{}\" time=\"{:.3f}\"",
                                         result.assets.size(), result.failed, result.notRun, result.seconds);
  std::string x = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  x += "<testsuites name=\"toonbake batch\" " + counts + ">\n";
  x += "  <testsuite name=\"toonbake batch\" " + counts + ">\n";
  for (const BatchAssetResult& r : result.assets) {
    x += fmt::format("    <testcase classname=\"toonbake.bake\" name=\"{}\" time=\"{:.3f}\"",
                     xmlEscape(r.item.relative), r.milliseconds / 1000.0);
    if (r.status == AssetStatus::Failed) {
      x += ">\n      <failure type=\"AssetError\" message=\"" + xmlEscape(r.error) + "\">" + xmlEscape(r.error) +
           "</failure>\n    </testcase>\n";
    } else if (r.status == AssetStatus::NotRun) {
      x += ">\n      <skipped message=\"batch stopped before this asset\"/>\n    </testcase>\n";
    } else if (r.status == AssetStatus::Cached) {
      x += ">\n      <system-out>restored from the cache</system-out>\n    </testcase>\n";
    } else {
      x += "/>\n";
    }
  }
  x += "  </testsuite>\n</testsuites>\n";
  return x;
}

uint64_t parseByteSize(const std::string& text) {
  size_t used = 0;
  uint64_t value = 0;
  try {
    value = std::stoull(text, &used);
  } catch (const std::exception&) {
    throw BatchUsageError("--max-memory: '" + text + "' is not a size (e.g. 512M, 2G)");
  }
  const std::string unit = text.substr(used);
  uint64_t scale = 1;
  if (unit == "K" || unit == "k" || unit == "KiB") scale = uint64_t(1) << 10;
  else if (unit == "M" || unit == "MiB") scale = uint64_t(1) << 20;
  else if (unit == "G" || unit == "GiB") scale = uint64_t(1) << 30;
  else if (!unit.empty()) throw BatchUsageError("--max-memory: unknown unit '" + unit + "' (K, M, G)");
  return value * scale;
}

}  // namespace toonbake
