// Round trip over every document under ../shared/assets that the loader
// accepts: write it, read it back, and require the same scene: geometry
// bit-for-bit (we write dequantized floats), transforms, skins, animation
// data, materials and images. The written files and a manifest go to the
// build tree, where the next test (RoundTripValidator) runs the Khronos
// validator on them. A Draco pass does the same within quantization error.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <map>

#include "scene/error.h"
#include "scene/inspect.h"
#include "scene/loader.h"
#include "scene/writer.h"
#include "tests/test_util.h"

namespace toonbake {
namespace {

namespace fs = std::filesystem;

std::string compareAttributes(const std::vector<Attribute>& a, const std::vector<Attribute>& b,
                              const std::string& where) {
  if (a.size() != b.size())
    return where + ": attribute count " + std::to_string(a.size()) + " vs " + std::to_string(b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    const Attribute* other = nullptr;
    for (const Attribute& x : b)
      if (x.semantic == a[i].semantic) other = &x;
    if (!other) return where + ": attribute " + a[i].semantic + " missing";
    if (other->components != a[i].components) return where + "/" + a[i].semantic + ": components differ";
    if (other->data != a[i].data) return where + "/" + a[i].semantic + ": values differ";
  }
  return "";
}

// "" when equal, else the first difference.
std::string compareScenes(const Scene& a, const Scene& b) {
  if (a.meshes.size() != b.meshes.size()) return "mesh count";
  for (size_t m = 0; m < a.meshes.size(); ++m) {
    const Mesh& ma = a.meshes[m];
    const Mesh& mb = b.meshes[m];
    if (ma.primitives.size() != mb.primitives.size()) return "mesh " + std::to_string(m) + " primitive count";
    if (ma.weights != mb.weights) return "mesh " + std::to_string(m) + " weights";
    for (size_t p = 0; p < ma.primitives.size(); ++p) {
      const Primitive& pa = ma.primitives[p];
      const Primitive& pb = mb.primitives[p];
      const std::string where = "/meshes/" + std::to_string(m) + "/primitives/" + std::to_string(p);
      if (pa.mode != pb.mode) return where + ": mode";
      if (pa.hasIndices != pb.hasIndices || pa.indices != pb.indices) return where + ": indices";
      if (pa.material != pb.material) return where + ": material";
      if (auto d = compareAttributes(pa.attributes, pb.attributes, where); !d.empty()) return d;
      if (pa.targets.size() != pb.targets.size()) return where + ": target count";
      for (size_t t = 0; t < pa.targets.size(); ++t)
        if (auto d = compareAttributes(pa.targets[t].attributes, pb.targets[t].attributes,
                                       where + "/targets/" + std::to_string(t));
            !d.empty())
          return d;
    }
  }
  if (a.nodes.size() != b.nodes.size()) return "node count";
  for (size_t n = 0; n < a.nodes.size(); ++n) {
    const Node& x = a.nodes[n];
    const Node& y = b.nodes[n];
    if (x.children != y.children || x.mesh != y.mesh || x.skin != y.skin || x.camera != y.camera || x.light != y.light)
      return "/nodes/" + std::to_string(n) + ": references";
    for (size_t k = 0; k < 16; ++k)
      if (std::fabs(x.world[k] - y.world[k]) > 1e-12 * (1 + std::fabs(x.world[k])))
        return "/nodes/" + std::to_string(n) + ": world transform";
    if (compareAttributes(x.instanceAttributes, y.instanceAttributes, "").size())
      return "/nodes/" + std::to_string(n) + ": instances";
  }
  if (a.skins.size() != b.skins.size()) return "skin count";
  for (size_t s = 0; s < a.skins.size(); ++s)
    if (a.skins[s].joints != b.skins[s].joints || a.skins[s].inverseBindMatrices != b.skins[s].inverseBindMatrices)
      return "/skins/" + std::to_string(s);
  if (a.animations.size() != b.animations.size()) return "animation count";
  for (size_t i = 0; i < a.animations.size(); ++i) {
    const Animation& x = a.animations[i];
    const Animation& y = b.animations[i];
    if (x.samplers.size() != y.samplers.size() || x.channels.size() != y.channels.size())
      return "/animations/" + std::to_string(i);
    for (size_t k = 0; k < x.samplers.size(); ++k)
      if (x.samplers[k].input != y.samplers[k].input || x.samplers[k].output.data != y.samplers[k].output.data ||
          x.samplers[k].interpolation != y.samplers[k].interpolation)
        return "/animations/" + std::to_string(i) + "/samplers/" + std::to_string(k);
    for (size_t k = 0; k < x.channels.size(); ++k)
      if (x.channels[k].node != y.channels[k].node || x.channels[k].path != y.channels[k].path)
        return "/animations/" + std::to_string(i) + "/channels/" + std::to_string(k);
  }
  if (a.materials.size() != b.materials.size() || a.textures.size() != b.textures.size() ||
      a.images.size() != b.images.size() || a.samplers.size() != b.samplers.size() ||
      a.cameras.size() != b.cameras.size() || a.lights.size() != b.lights.size() ||
      a.scenes.size() != b.scenes.size() || a.defaultScene != b.defaultScene)
    return "object counts";
  for (size_t i = 0; i < a.images.size(); ++i)
    if (a.images[i].data != b.images[i].data) return "/images/" + std::to_string(i) + ": bytes";
  for (size_t i = 0; i < a.materials.size(); ++i)
    if (a.materials[i].baseColorFactor != b.materials[i].baseColorFactor ||
        a.materials[i].baseColorTexture.texture != b.materials[i].baseColorTexture.texture ||
        a.materials[i].extensions != b.materials[i].extensions || a.materials[i].alphaMode != b.materials[i].alphaMode)
      return "/materials/" + std::to_string(i);
  if (a.extras != b.extras || a.extensions != b.extensions) return "root extras/extensions";
  return "";
}

// Documents that load but cannot be written, with the reason.
const std::map<std::string, std::string> kUnwritable = {
    {"khronos-gltf-validator/test/base/data/image/unrecognized_format.gltf",
     "its image bytes are no known image format, so no valid mimeType can be written for them"},
};

struct Loaded {
  fs::path path;
  std::string rel;
};

std::vector<Loaded> loadableAssets(const fs::path& assets) {
  std::vector<Loaded> out;
  for (const fs::path& p : test::findAssets(assets)) {
    if (kUnwritable.count(fs::relative(p, assets).string())) continue;
    try {
      loadAsset(p);
      out.push_back({p, fs::relative(p, assets).string()});
    } catch (const AssetError&) {}
  }
  return out;
}

std::string outputName(const std::string& rel, const char* suffix) {
  std::string s = rel;
  for (char& ch : s)
    if (ch == '/' || ch == ' ') ch = '_';
  return s + suffix;
}

// Writes `scene` to `path` and loads it back; a failure is recorded and
// yields false.
bool writeAndReload(const Scene& scene, const fs::path& path, const WriteOptions& options, Scene& again) {
  try {
    writeAsset(scene, path, options);
  } catch (const AssetError& e) {
    ADD_FAILURE() << "write failed: " << e.what();
    return false;
  }
  try {
    again = loadAsset(path);
  } catch (const AssetError& e) {
    ADD_FAILURE() << "reload failed: " << e.what();
    return false;
  }
  return true;
}

TEST(RoundTrip, EveryLoadableAssetWritesAndReloadsIdentically) {
  const fs::path assets = test::assetsDir();
  if (assets.empty()) GTEST_SKIP() << "../shared/assets is absent";
  const fs::path out = test::freshDir("roundtrip");
  std::ofstream manifest(out / "manifest.tsv");
  size_t checked = 0;
  for (const Loaded& l : loadableAssets(assets)) {
    SCOPED_TRACE(l.rel);
    const Scene original = loadAsset(l.path);
    const fs::path glb = out / outputName(l.rel, ".glb");
    Scene again;
    if (!writeAndReload(original, glb, WriteOptions{}, again)) continue;
    EXPECT_EQ(compareScenes(original, again), "");
    manifest << l.path.string() << "\t" << glb.string() << "\n";
    ++checked;
  }
  std::printf("round trip: %zu assets written and re-loaded\n", checked);
  EXPECT_GT(checked, 300u);
}

// min xyz, max xyz of the vertices the primitive's elements reference.
std::array<float, 6> referencedBounds(const Primitive& prim) {
  std::array<float, 6> b = {INFINITY, INFINITY, INFINITY, -INFINITY, -INFINITY, -INFINITY};
  const Attribute& pos = *prim.find("POSITION");
  auto add = [&](size_t v) {
    for (size_t k = 0; k < 3; ++k) {
      b[k] = std::min(b[k], pos.data[v * 3 + k]);
      b[3 + k] = std::max(b[3 + k], pos.data[v * 3 + k]);
    }
  };
  if (prim.hasIndices)
    for (uint32_t i : prim.indices) add(i);
  else
    for (size_t v = 0; v < pos.count(); ++v) add(v);
  return b;
}

// Draco output: same counts and bounds within the quantization error, and
// the written files go to the validator like the plain ones.
TEST(RoundTrip, DracoOutputDecodesWithinQuantizationError) {
  const fs::path assets = test::assetsDir();
  if (assets.empty()) GTEST_SKIP() << "../shared/assets is absent";
  const fs::path out = test::freshDir("roundtrip_draco");
  std::ofstream manifest(out / "manifest.tsv");
  WriteOptions options;
  options.draco = true;
  size_t checked = 0;
  for (const Loaded& l : loadableAssets(assets)) {
    SCOPED_TRACE(l.rel);
    const Scene original = loadAsset(l.path);
    const InspectFigures before = inspectScene(original);
    if (before.vertices > 300000) continue;  // keeps the suite's run time in bounds
    const fs::path glb = out / outputName(l.rel, ".draco.glb");
    Scene again;
    if (!writeAndReload(original, glb, options, again)) continue;
    const InspectFigures after = inspectScene(again);
    EXPECT_EQ(after.drawCalls, before.drawCalls);
    // Draco's edgebreaker may split vertices and drops degenerate faces, so
    // vertex counts can change; triangles can only go down.
    EXPECT_LE(after.triangles, before.triangles);
    ASSERT_EQ(again.meshes.size(), original.meshes.size());
    for (size_t m = 0; m < original.meshes.size(); ++m)
      for (size_t p = 0; p < original.meshes[m].primitives.size(); ++p) {
        const Primitive& pa = original.meshes[m].primitives[p];
        const Primitive& pb = again.meshes[m].primitives[p];
        if (!pa.find("POSITION")) continue;
        ASSERT_NE(pb.find("POSITION"), nullptr);
        // Draco keeps only the vertices the triangles use: compare the bounds
        // of referenced vertices, with 14-bit quantization over the largest
        // extent of all the vertices written (the encoder's quantization range).
        const auto a = referencedBounds(pa), b = referencedBounds(pb);
        Primitive unindexed = pa;
        unindexed.hasIndices = false;
        const auto all = referencedBounds(unindexed);
        float extent = 0;
        for (int k = 0; k < 3; ++k) extent = std::max(extent, all[size_t(3 + k)] - all[size_t(k)]);
        for (int k = 0; k < 6; ++k)
          EXPECT_NEAR(b[size_t(k)], a[size_t(k)], extent / 16383.0f + 1e-6f * std::fabs(a[size_t(k)]))
              << "mesh " << m << " prim " << p << " bound " << k;
      }
    manifest << l.path.string() << "\t" << glb.string() << "\n";
    ++checked;
  }
  std::printf("draco round trip: %zu assets written and re-loaded\n", checked);
  EXPECT_GT(checked, 250u);
}

}  // namespace
}  // namespace toonbake
