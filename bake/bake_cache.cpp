#include "bake/bake_cache.h"

#include <fstream>
#include <random>

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>

#include "scene/atomic_file.h"
#include "scene/error.h"
#include "scene/file_access.h"
#include "scene/glb_container.h"
#include "scene/referenced_files.h"
#include "scene/sha256.h"
#include "scene/version.h"

namespace toonbake {

namespace fs = std::filesystem;

namespace {

void hashFile(Sha256& h, const std::string& label, std::span<const uint8_t> bytes) {
  h.update(label);
  h.update(std::string_view("\0", 1));
  h.update(std::to_string(bytes.size()));
  h.update(std::string_view("\0", 1));
  h.update(bytes);
}

}  // namespace

CacheKey computeCacheKey(const fs::path& input, const std::string& outputName, const Json& options) {
  const std::string display = input.filename().string();
  const ByteVector bytes = readWholeFile(input, display, "");
  Sha256 h;
  // The revision names what a bake writes for the same input and options: it
  // moves whenever that changes (2: family rims in the palette and the 1/32 UV
  // budget, 2026-12-22), so a cache filled by an older build is not served.
  h.update("toonbake-cache-2\n" TOONBAKE_VERSION "\n");
  h.update(options.dump());
  h.update("\n" + outputName + "\n");
  hashFile(h, "input", bytes);
  CacheKey key;

  std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  if (looksLikeGlb(bytes)) text = parseGlb(bytes, display).json;
  const Json doc = Json::parse(text.begin(), text.end(), nullptr, false);
  fs::path dir = input.parent_path();
  if (dir.empty()) dir = ".";
  forEachReferencedFile(doc, dir, display, [&](const ReferencedFile& file) { hashFile(h, file.uri, file.bytes); });
  key.hex = h.hexDigest();
  return key;
}

BakeCache::BakeCache(fs::path dir) : dir_(std::move(dir)) {}

fs::path BakeCache::entryDir(const CacheKey& key) const { return dir_ / key.hex.substr(0, 2) / key.hex; }

BakeCache::Lookup BakeCache::restore(const CacheKey& key, const fs::path& outputDir, Json& report) const {
  const fs::path entry = entryDir(key);
  std::error_code ec;
  if (!fs::exists(entry / "meta.json", ec)) return Lookup::Miss;
  std::vector<std::pair<std::string, ByteVector>> contents;
  Json meta;
  try {
    std::ifstream f(entry / "meta.json");
    meta = Json::parse(f);
    const Json& files = meta.at("files");
    if (!files.is_array() || files.empty()) throw std::runtime_error("file list");
    for (const Json& file : files) {
      const std::string name = file.at("name").get<std::string>();
      if (name.empty() || name.find('/') != std::string::npos || name[0] == '.') throw std::runtime_error("file name");
      ByteVector bytes = readWholeFile(entry / name, name, "");
      if (bytes.size() != file.at("bytes").get<uint64_t>() || sha256Hex(bytes) != file.at("sha256").get<std::string>())
        throw std::runtime_error("checksum");
      contents.emplace_back(name, std::move(bytes));
    }
  } catch (const std::exception&) {
    // Unreadable, truncated or altered: remove it so the bake stores a new one.
    fs::remove_all(entry, ec);
    return Lookup::Corrupt;
  }
  try {
    // Same order as a bake writes them: a .gltf's .bin (stored last) before the .gltf.
    for (size_t i = contents.size(); i-- > 0;)
      writeFileAtomically(outputDir / contents[i].first, contents[i].second.data(), contents[i].second.size());
  } catch (const AssetError&) {
    // The entry is fine but the output could not be written: keep the entry
    // and let the caller bake, which reports the write error.
    return Lookup::Miss;
  }
  report = meta.value("report", Json::object());
  return Lookup::Hit;
}

bool BakeCache::store(const CacheKey& key, const std::vector<fs::path>& outputs, const std::vector<std::string>& sha256,
                      const Json& report) const {
  // Only the bytes the bake wrote: a file replaced or left over since (a
  // stale .bin, another run writing the same output) is never stored.
  if (sha256.size() != outputs.size()) return false;
  std::error_code ec;
  const fs::path final = entryDir(key);
  if (fs::exists(final, ec)) return true;
  fs::create_directories(dir_ / "tmp", ec);
  fs::create_directories(final.parent_path(), ec);
  std::random_device rd;
  const fs::path temp = dir_ / "tmp" / (key.hex + "." + std::to_string(::getpid()) + "." + std::to_string(rd()));
  try {
    fs::create_directories(temp);
    Json files = Json::array();
    for (size_t i = 0; i < outputs.size(); ++i) {
      const fs::path& out = outputs[i];
      const ByteVector bytes = readWholeFile(out, out.filename().string(), "");
      if (sha256Hex(bytes) != sha256[i]) throw std::runtime_error("changed since the bake wrote it");
      writeFileAtomically(temp / out.filename(), bytes.data(), bytes.size());
      files.push_back({{"name", out.filename().string()}, {"bytes", bytes.size()}, {"sha256", sha256Hex(bytes)}});
    }
    const std::string meta = Json{{"toonbake", TOONBAKE_VERSION}, {"files", files}, {"report", report}}.dump(1) + "\n";
    writeFileAtomically(temp / "meta.json", meta.data(), meta.size());
    fs::rename(temp, final, ec);  // another job may have stored the same entry: then ours is dropped
    if (ec) fs::remove_all(temp, ec);
    return true;
  } catch (const std::exception&) {
    fs::remove_all(temp, ec);
    return false;
  }
}

void BakeCache::removeStaleTemporaries() const {
  // tmp/<hex>.<pid>.<random>: remove those whose process is gone.
  std::error_code ec;
  for (fs::directory_iterator it(dir_ / "tmp", ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const size_t a = name.find('.'), b = name.rfind('.');
    if (a == std::string::npos || b == a) continue;
    const long pid = std::strtol(name.substr(a + 1, b - a - 1).c_str(), nullptr, 10);
    if (pid > 0 && ::kill(pid_t(pid), 0) != 0 && errno == ESRCH) {
      std::error_code rm;
      fs::remove_all(it->path(), rm);
    }
  }
  toonbake::removeStaleTemporaries(dir_);  // half-written files inside a dead run's temporary entries
}

}  // namespace toonbake
