#include "bake/batch_inputs.h"

#include <algorithm>
#include <fstream>
#include <map>

#include "scene/fnv1a.h"

namespace toonbake {

namespace fs = std::filesystem;

namespace {

bool isAssetFile(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext == ".gltf" || ext == ".glb" || ext == ".vrm";
}

bool isInside(const fs::path& root, const fs::path& p) {
  auto r = root.begin();
  auto q = p.begin();
  for (; r != root.end(); ++r, ++q)
    if (q == p.end() || *q != *r) return false;
  return true;
}

fs::path canonicalOrSelf(const fs::path& p) {
  std::error_code ec;
  const fs::path c = fs::weakly_canonical(p, ec);
  return ec ? p : c;
}

void addDirectory(const fs::path& dir, const std::vector<fs::path>& exclude, std::vector<BatchItem>& out) {
  std::vector<BatchItem> found;
  std::error_code ec;
  fs::recursive_directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec), end;
  if (ec) throw BatchUsageError(dir.string() + ": cannot read directory: " + ec.message());
  for (; it != end; it.increment(ec)) {
    if (ec) throw BatchUsageError(dir.string() + ": cannot read directory: " + ec.message());
    const fs::path p = it->path();
    if (it->is_directory()) {
      const fs::path c = canonicalOrSelf(p);
      if (std::any_of(exclude.begin(), exclude.end(), [&](const fs::path& x) { return c == x; }))
        it.disable_recursion_pending();
      continue;
    }
    if (!it->is_regular_file() || !isAssetFile(p)) continue;
    // Relative to the folder as listed, not through symlinks: a link to a
    // file elsewhere must still land inside the output directory.
    const std::string rel = p.lexically_relative(dir).generic_string();
    if (rel.empty() || rel.rfind("..", 0) == 0) throw BatchUsageError(p.string() + ": not inside " + dir.string());
    found.push_back({p, rel, Json()});
  }
  std::sort(found.begin(), found.end(), [](const BatchItem& a, const BatchItem& b) { return a.relative < b.relative; });
  out.insert(out.end(), found.begin(), found.end());
}

void addManifest(const fs::path& manifest, std::vector<BatchItem>& out) {
  const std::string name = manifest.string();
  std::ifstream f(manifest);
  if (!f) throw BatchUsageError(name + ": cannot open manifest");
  Json doc;
  try {
    doc = Json::parse(f);
  } catch (const Json::exception& e) {
    throw BatchUsageError(name + ": invalid JSON: " + e.what());
  }
  if (!doc.is_object()) throw BatchUsageError(name + ": /: the manifest must be a JSON object");
  for (auto it = doc.begin(); it != doc.end(); ++it)
    if (it.key() != "assets" && it.key() != "options" && it.key() != "root")
      throw BatchUsageError(name + ": /" + it.key() + ": unknown key (expected assets, options, root)");
  const Json defaults = doc.value("options", Json::object());
  if (!defaults.is_object()) throw BatchUsageError(name + ": /options: must be an object");
  auto assets = doc.find("assets");
  if (assets == doc.end() || !assets->is_array()) throw BatchUsageError(name + ": /assets: must be an array");
  fs::path base = canonicalOrSelf(manifest.parent_path().empty() ? fs::path(".") : manifest.parent_path());
  if (doc.contains("root")) {
    if (!doc["root"].is_string()) throw BatchUsageError(name + ": /root: must be a string (a directory)");
    base = canonicalOrSelf(base / doc["root"].get<std::string>());
  }
  for (size_t i = 0; i < assets->size(); ++i) {
    const Json& a = (*assets)[i];
    const std::string p = "/assets/" + std::to_string(i);
    std::string input;
    Json options = defaults;
    if (a.is_string()) {
      input = a.get<std::string>();
    } else if (a.is_object()) {
      for (auto it = a.begin(); it != a.end(); ++it)
        if (it.key() != "input" && it.key() != "options")
          throw BatchUsageError(name + ": " + p + "/" + it.key() + ": unknown key (expected input, options)");
      if (!a.contains("input") || !a["input"].is_string())
        throw BatchUsageError(name + ": " + p + "/input: must be a string");
      input = a["input"].get<std::string>();
      if (a.contains("options")) {
        if (!a["options"].is_object()) throw BatchUsageError(name + ": " + p + "/options: must be an object");
        for (auto it = a["options"].begin(); it != a["options"].end(); ++it) options[it.key()] = it.value();
      }
    } else {
      throw BatchUsageError(name + ": " + p + ": must be a path or an object with 'input'");
    }
    const fs::path path = canonicalOrSelf(base / input);
    if (!isInside(base, path))
      throw BatchUsageError(name + ": " + p + "/input: '" + input + "' is outside the manifest's root directory");
    // lexically: path and base are normalised and path is inside base; fs::relative would stat the
    // path and throw on a name too long for the file system.
    out.push_back({path, path.lexically_relative(base).generic_string(), options.empty() ? Json() : options});
  }
}

// Stable across machines and runs (std::hash is not). The seed is not FNV's
// offset basis (a digit short of it since shards were first assigned); kept,
// so that every input stays in the shard it was in.
uint64_t stableHash(const std::string& s) { return fnv1a64(s.data(), s.size(), 1469598103934665603ull); }

}  // namespace

std::vector<BatchItem> collectBatchInputs(const std::vector<std::string>& inputs,
                                          const std::vector<fs::path>& exclude) {
  std::vector<fs::path> excluded;
  for (const fs::path& x : exclude) excluded.push_back(canonicalOrSelf(x));
  std::vector<BatchItem> items;
  for (const std::string& in : inputs) {
    const fs::path p(in);
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      addDirectory(p, excluded, items);
    } else if (p.extension() == ".json") {
      addManifest(p, items);
    } else if (fs::exists(p, ec)) {
      items.push_back({p, p.filename().string(), Json()});
    } else {
      throw BatchUsageError(in + ": no such file or directory");
    }
  }
  // Two inputs must not write the same output.
  std::map<std::string, std::string> seen;
  for (const BatchItem& item : items) {
    auto [it, inserted] = seen.emplace(item.relative, item.input.string());
    if (!inserted)
      throw BatchUsageError("both " + it->second + " and " + item.input.string() + " would write " + item.relative);
  }
  return items;
}

std::vector<BatchItem> selectShard(const std::vector<BatchItem>& items, int k, int n) {
  std::vector<BatchItem> out;
  for (const BatchItem& item : items)
    if (int(stableHash(item.relative) % uint64_t(n)) == k - 1) out.push_back(item);
  return out;
}

std::pair<int, int> parseShard(const std::string& text) {
  const size_t slash = text.find('/');
  int k = 0, n = 0;
  try {
    if (slash == std::string::npos) throw std::invalid_argument("");
    size_t used = 0;
    k = std::stoi(text.substr(0, slash), &used);
    if (used != slash) throw std::invalid_argument("");
    n = std::stoi(text.substr(slash + 1), &used);
    if (used != text.size() - slash - 1) throw std::invalid_argument("");
  } catch (const std::exception&) {
    throw BatchUsageError("--shard: '" + text + "' is not K/N");
  }
  if (n < 1 || k < 1 || k > n) throw BatchUsageError("--shard: " + text + " needs 1 <= K <= N");
  return {k, n};
}

}  // namespace toonbake
