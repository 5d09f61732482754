// Every document of the Khronos glTF-Validator test suite goes through our
// loader. A document whose expected report has an error in a structure the
// loader must be able to trust has to be refused with a clear message; a
// document with no errors has to load; nothing may crash.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <set>

#include "scene/error.h"
#include "scene/loader.h"
#include "tests/test_util.h"

namespace toonbake {
namespace {

namespace fs = std::filesystem;

// Validator codes that mean the bytes, the JSON or the references cannot be
// trusted: GLB container, JSON, buffers, views, accessors, URIs, the node
// graph, scenes and mesh primitives.
bool isTrustCode(const std::string& code) {
  static const std::set<std::string> kCodes = {
      "INVALID_JSON",
      "INVALID_URI",
      "IO_ERROR",
      "TYPE_MISMATCH",
      "ARRAY_TYPE_MISMATCH",
      "UNRESOLVED_REFERENCE",
      "UNKNOWN_ASSET_MAJOR_VERSION",
      "ASSET_MIN_VERSION_GREATER_THAN_VERSION",
      "BUFFER_BYTE_LENGTH_MISMATCH",
      "BUFFER_DATA_URI_MIME_TYPE_INVALID",
      "BUFFER_MISSING_GLB_DATA",
      "BUFFER_VIEW_TOO_LONG",
      "BUFFER_VIEW_INVALID_BYTE_STRIDE",
      "BUFFER_VIEW_TOO_BIG_BYTE_STRIDE",
      "ACCESSOR_TOO_LONG",
      "ACCESSOR_OFFSET_ALIGNMENT",
      "ACCESSOR_TOTAL_OFFSET_ALIGNMENT",
      "ACCESSOR_SMALL_BYTESTRIDE",
      "ACCESSOR_SPARSE_COUNT_OUT_OF_RANGE",
      "ACCESSOR_INDEX_OOB",
      "ACCESSOR_INDEX_PRIMITIVE_RESTART",
      "ACCESSOR_NORMALIZED_INVALID",
      "NODE_LOOP",
      "NODE_PARENT_OVERRIDE",
      "SCENE_NON_ROOT_NODE",
      "MESH_PRIMITIVE_ATTRIBUTES_ACCESSOR_INVALID_FORMAT",
      "MESH_PRIMITIVE_INDICES_ACCESSOR_INVALID_FORMAT",
      "MESH_PRIMITIVE_INDICES_ACCESSOR_WITH_BYTESTRIDE",
      "MESH_PRIMITIVE_UNEQUAL_ACCESSOR_COUNT",
      "MESH_PRIMITIVE_INVALID_ATTRIBUTE",
      "ACCESSOR_INVALID_FLOAT",
  };
  if (kCodes.count(code)) return true;
  return code.rfind("GLB_", 0) == 0;
}

// A missing required property, or a value out of range, counts where it sits
// in a trusted structure.
bool isTrustError(const std::string& code, const std::string& pointer) {
  // Inside an extension the loader keeps verbatim, nothing is read or trusted.
  const size_t ext = pointer.find("/extensions/");
  if (ext != std::string::npos) {
    const std::string name = pointer.substr(ext + 12, pointer.find('/', ext + 12) - (ext + 12));
    if (name != "KHR_draco_mesh_compression" && name != "EXT_meshopt_compression" && name != "KHR_lights_punctual" &&
        name != "EXT_mesh_gpu_instancing")
      return false;
  }
  if (isTrustCode(code)) return true;
  if (code != "UNDEFINED_PROPERTY" && code != "VALUE_NOT_IN_RANGE") return false;
  for (const char* prefix :
       {"/buffers", "/bufferViews", "/accessors", "/nodes", "/scenes", "/scene", "/meshes", "/asset"})
    if (pointer.rfind(prefix, 0) == 0) return true;
  return pointer.empty();
}

struct Expected {
  int errors = 0;
  std::vector<std::string> trustErrors;  // "CODE at POINTER"
};

Expected readExpected(const fs::path& report) {
  std::ifstream f(report);
  const Json j = Json::parse(f);
  Expected e;
  for (const Json& m : j["issues"]["messages"]) {
    if (m["severity"].get<int>() != 0) continue;
    ++e.errors;
    const std::string code = m["code"].get<std::string>();
    const std::string pointer = m.value("pointer", "");
    if (isTrustError(code, pointer)) e.trustErrors.push_back(code + " at " + pointer);
  }
  return e;
}

// Valid documents that toonbake refuses on purpose, with the reason.
const std::map<std::string, std::string> kRefusedByPolicy = {
    {"base/data/buffer/non_relative_uri.gltf", "non-data URI schemes (http:) are refused: assets are untrusted"},
    {"base/data/root/named_objects.gltf", "its meshes read a buffer that has no uri, so the geometry is missing"},
    {"base/data/root/unused_objects.gltf", "its meshes read a buffer that has no uri, so the geometry is missing"},
};

TEST(ValidatorSuite, RefusesUntrustworthyDocumentsAndLoadsValidOnes) {
  const fs::path assets = test::assetsDir();
  if (assets.empty()) GTEST_SKIP() << "../shared/assets is absent: the Khronos validator suite cannot be run";
  const fs::path suite = assets / "khronos-gltf-validator" / "test";
  int documents = 0, refused = 0, loaded = 0, mustRefuse = 0, mustLoad = 0;
  std::vector<std::string> wronglyLoaded, wronglyRefused;
  for (const fs::path& doc : test::findAssets(suite)) {
    fs::path report = doc;
    report += ".report.json";
    if (!fs::exists(report)) continue;
    ++documents;
    const Expected expected = readExpected(report);
    std::string error;
    bool ok = false;
    try {
      loadAsset(doc);
      ok = true;
    } catch (const AssetError& e) {
      error = e.what();
      EXPECT_EQ(error.find('\n'), std::string::npos) << "multi-line error for " << doc;
      EXPECT_EQ(error.rfind(doc.filename().string() + ": ", 0), 0u)
          << "error does not start with the file name: " << error;
    }
    ok ? ++loaded : ++refused;
    const std::string rel = fs::relative(doc, suite).string();
    if (!expected.trustErrors.empty()) {
      ++mustRefuse;
      if (ok) wronglyLoaded.push_back(rel + " (expected " + expected.trustErrors.front() + ")");
    } else if (expected.errors == 0) {
      ++mustLoad;
      if (!ok && !kRefusedByPolicy.count(rel)) wronglyRefused.push_back(rel + ": " + error);
      if (ok && kRefusedByPolicy.count(rel))
        wronglyLoaded.push_back(rel + " (policy: " + kRefusedByPolicy.at(rel) + ")");
    }
  }
  std::printf("validator suite: %d documents, %d loaded, %d refused; %d must be refused, %d must load\n", documents,
              loaded, refused, mustRefuse, mustLoad);
  for (const auto& s : wronglyLoaded) ADD_FAILURE() << "loaded but must be refused: " << s;
  for (const auto& s : wronglyRefused) ADD_FAILURE() << "refused but valid: " << s;
  EXPECT_EQ(documents, 372);
}

}  // namespace
}  // namespace toonbake
