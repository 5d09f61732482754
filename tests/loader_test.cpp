// Loader behaviour on hand-made documents (hostile ones above all) and on
// the compressed third-party assets, with exact expected values.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "scene/error.h"
#include "scene/file_access.h"
#include "scene/inspect.h"
#include "scene/loader.h"
#include "tests/test_util.h"

namespace toonbake {
namespace {

namespace fs = std::filesystem;

// Parses a .gltf text in `dir` and returns the error message ("" when it loads).
std::string loadError(const fs::path& dir, const std::string& gltf, const std::string& name = "asset.gltf") {
  test::writeText(dir / name, gltf);
  try {
    loadAsset(dir / name);
    return "";
  } catch (const AssetError& e) {
    return e.what();
  }
}

std::string base64(const std::vector<uint8_t>& b) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < b.size(); i += 3) {
    uint32_t v = uint32_t(b[i]) << 16;
    if (i + 1 < b.size()) v |= uint32_t(b[i + 1]) << 8;
    if (i + 2 < b.size()) v |= b[i + 2];
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += i + 1 < b.size() ? k[(v >> 6) & 63] : '=';
    out += i + 2 < b.size() ? k[v & 63] : '=';
  }
  return out;
}

template <typename T>
void append(std::vector<uint8_t>& out, std::initializer_list<T> values) {
  for (T v : values) {
    uint8_t b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    out.insert(out.end(), b, b + sizeof(T));
  }
}

// One triangle, positions as floats, optional extra JSON spliced into the root.
std::string triangleDoc(const std::string& bufferUri, const std::string& extraAccessorFields = "") {
  return R"({"asset":{"version":"2.0"},"buffers":[{"uri":")" + bufferUri + R"(","byteLength":36}],
    "bufferViews":[{"buffer":0,"byteLength":36}],
    "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0])" +
         extraAccessorFields + R"(}],
    "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
    "nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0})";
}

std::vector<uint8_t> trianglePositions() {
  std::vector<uint8_t> b;
  append<float>(b, {0, 0, 0, 1, 0, 0, 0, 1, 0});
  return b;
}

TEST(LoaderPaths, RefusesUrisThatLeaveTheAssetDirectory) {
  const fs::path root = test::freshDir("loader_paths");
  fs::create_directories(root / "asset");
  test::writeBytes(root / "secret.bin", trianglePositions());
  test::writeBytes(root / "asset" / "ok.bin", trianglePositions());
  const fs::path dir = root / "asset";
  EXPECT_EQ(loadError(dir, triangleDoc("ok.bin")), "");
  EXPECT_EQ(loadError(dir, triangleDoc("../secret.bin")),
            "asset.gltf: /buffers/0/uri: URI leaves the asset's directory ('..'): ../secret.bin");
  EXPECT_EQ(loadError(dir, triangleDoc("sub/%2e%2e/../secret.bin")),
            "asset.gltf: /buffers/0/uri: URI leaves the asset's directory ('..'): sub/%2e%2e/../secret.bin");
  EXPECT_EQ(loadError(dir, triangleDoc("%2E%2E/secret.bin")),
            "asset.gltf: /buffers/0/uri: URI leaves the asset's directory ('..'): %2E%2E/secret.bin");
  EXPECT_EQ(loadError(dir, triangleDoc((root / "secret.bin").string())),
            "asset.gltf: /buffers/0/uri: absolute URI paths are not allowed");
  EXPECT_EQ(
      loadError(dir, triangleDoc("file:///etc/passwd")),
      "asset.gltf: /buffers/0/uri: URI scheme not allowed (only relative paths and data URIs): file:///etc/passwd");
  EXPECT_EQ(loadError(dir, triangleDoc("C:secret.bin")),
            "asset.gltf: /buffers/0/uri: URI scheme not allowed (only relative paths and data URIs): C:secret.bin");
  // A symlink inside the directory that points outside it.
  fs::create_symlink(root / "secret.bin", dir / "link.bin");
  EXPECT_EQ(loadError(dir, triangleDoc("link.bin")),
            "asset.gltf: /buffers/0/uri: URI resolves outside the asset's directory: link.bin");
}

// resolveAssetUri checks a path; readResolvedAssetFile opens exactly that
// path without following a symlink on the way, so a directory or file swapped
// for a link after the check (a race) is refused, not followed outside.
TEST(LoaderHostile, LinkSwappedInAfterTheCheckIsNotFollowed) {
  const fs::path root = test::freshDir("loader_swap");
  const fs::path dir = root / "asset", outside = root / "outside";
  fs::create_directories(dir / "sub");
  fs::create_directories(outside);
  test::writeBytes(dir / "sub" / "a.bin", {1, 2, 3});
  test::writeBytes(outside / "a.bin", {9, 9, 9, 9});
  const fs::path checked = toonbake::resolveAssetUri(dir, "sub/a.bin", "asset.gltf", "/buffers/0/uri");
  EXPECT_EQ(toonbake::readResolvedAssetFile(checked, "asset.gltf", "/buffers/0/uri").size(), 3u);
  auto error = [&](const fs::path& p) {
    try {
      toonbake::readResolvedAssetFile(p, "asset.gltf", "/buffers/0/uri");
    } catch (const toonbake::AssetError& e) {
      return std::string(e.what());
    }
    return std::string("read");
  };
  // The directory becomes a link to outside.
  fs::rename(dir / "sub", root / "sub_moved");
  fs::create_directory_symlink(outside, dir / "sub");
  EXPECT_EQ(error(checked), "asset.gltf: /buffers/0/uri: a symlink appeared in " + checked.string());
  // The file itself becomes a link to outside.
  fs::remove(dir / "sub");
  fs::rename(root / "sub_moved", dir / "sub");
  fs::remove(dir / "sub" / "a.bin");
  fs::create_symlink(outside / "a.bin", dir / "sub" / "a.bin");
  EXPECT_EQ(error(checked), "asset.gltf: /buffers/0/uri: a symlink appeared in " + checked.string());
}

TEST(LoaderHostile, HugeAccessorCountIsRefusedBeforeAllocating) {
  const fs::path dir = test::freshDir("loader_hostile_count");
  test::writeBytes(dir / "b.bin", trianglePositions());
  std::string doc = triangleDoc("b.bin");
  doc.replace(doc.find("\"count\":3"), 9, "\"count\":2147483648");
  EXPECT_EQ(loadError(dir, doc),
            "asset.gltf: /accessors/0/count: count 2147483648 is larger than toonbake accepts (2^28)");
  // Below the cap the bounds check (done in 64 bits) still catches it.
  doc = triangleDoc("b.bin");
  doc.replace(doc.find("\"count\":3"), 9, "\"count\":268435456");
  EXPECT_EQ(loadError(dir, doc), "asset.gltf: /accessors/0: reads 3221225436 bytes past the end of bufferView 0");
}

// Keys that differ only after a NUL must not let an unchecked index through,
// and an accessor with no bytes behind it cannot claim gigabytes of zeros.
TEST(LoaderHostile, NulInAttributeNamesAndHugeZeroAccessors) {
  const fs::path dir = test::freshDir("loader_hostile_nul");
  test::writeBytes(dir / "b.bin", trianglePositions());
  std::string doc = triangleDoc("b.bin");
  const std::string plain = R"("attributes":{"POSITION":0})";
  doc.replace(doc.find(plain), plain.size(), R"("attributes":{"_X":0,"_X\u0000":99999999})");
  EXPECT_EQ(loadError(dir, doc),
            "asset.gltf: /meshes/0/primitives/0/attributes: attribute name contains a NUL character");
  EXPECT_EQ(
      loadError(dir,
                R"({"asset":{"version":"2.0"},"accessors":[{"componentType":5126,"count":268435455,"type":"MAT4"}]})"),
      "asset.gltf: /accessors/0/count: an accessor without a bufferView would decode to 17179869120 bytes (limit 256 "
      "MiB)");
}

// A meshopt view may promise no more bytes than its compressed data can hold
// (64:1 for the codecs Debian's meshoptimizer decodes): 16 bytes cannot make
// the loader allocate a gigabyte.
TEST(LoaderHostile, MeshoptViewLargerThanItsCompressedBytesCanHoldIsRefused) {
  const fs::path dir = test::freshDir("loader_hostile_meshopt");
  std::vector<uint8_t> compressed(16, 0);
  compressed[0] = 0xA0;  // vertex codec, version 0
  test::writeBytes(dir / "c.bin", compressed);
  const std::string doc = R"({"asset":{"version":"2.0"},"extensionsUsed":["EXT_meshopt_compression"],
    "buffers":[{"byteLength":16,"uri":"c.bin"},
               {"byteLength":1073741824,"extensions":{"EXT_meshopt_compression":{"fallback":true}}}],
    "bufferViews":[{"buffer":1,"byteLength":1073741824,"extensions":{"EXT_meshopt_compression":
      {"buffer":0,"byteLength":16,"byteStride":4,"count":268435456,"mode":"ATTRIBUTES"}}}]})";
  EXPECT_EQ(loadError(dir, doc),
            "asset.gltf: /bufferViews/0/extensions/EXT_meshopt_compression: 1073741824 decoded bytes (count x "
            "byteStride) cannot come from 16 compressed bytes");
}

TEST(LoaderHostile, GlbChunkLengthPastTheEndOfFile) {
  const fs::path dir = test::freshDir("loader_hostile_glb");
  std::vector<uint8_t> glb = test::makeGlb(R"({"asset":{"version":"2.0"}})", {1, 2, 3, 4});
  // Chunk 1 (BIN) claims 2^31 bytes.
  const size_t binHeader = 12 + 8 + 28;
  const uint32_t huge = 0x80000000u;
  std::memcpy(glb.data() + binHeader, &huge, 4);
  test::writeBytes(dir / "a.glb", glb);
  try {
    loadAsset(dir / "a.glb");
    FAIL() << "loaded";
  } catch (const AssetError& e) {
    EXPECT_STREQ(e.what(), "a.glb: GLB: chunk 1 length 2147483648 runs past the end of the file");
  }
  // The header's total length larger than the file.
  glb = test::makeGlb(R"({"asset":{"version":"2.0"}})", {});
  const uint32_t total = 1u << 30;
  std::memcpy(glb.data() + 8, &total, 4);
  test::writeBytes(dir / "b.glb", glb);
  EXPECT_THROW(loadAsset(dir / "b.glb"), AssetError);
}

TEST(LoaderGraph, RefusesCyclesAndSecondParents) {
  const fs::path dir = test::freshDir("loader_graph");
  EXPECT_EQ(loadError(dir, R"({"asset":{"version":"2.0"},"nodes":[{"children":[1]},{"children":[0]}]})"),
            "asset.gltf: /nodes/0: node is part of a cycle in the node graph");
  EXPECT_EQ(loadError(dir, R"({"asset":{"version":"2.0"},"nodes":[{"children":[2]},{"children":[2]},{}]})"),
            "asset.gltf: /nodes/1/children/0: node 2 already has parent 0 (the node graph must be a forest)");
  EXPECT_EQ(loadError(dir, R"({"asset":{"version":"2.0"},"nodes":[{"children":[0]}]})"),
            "asset.gltf: /nodes/0/children/0: a node cannot be its own child");
  EXPECT_EQ(loadError(dir, R"({"asset":{"version":"2.0"},"nodes":[{"children":[1]},{}],"scenes":[{"nodes":[1]}]})"),
            "asset.gltf: /scenes/0/nodes/0: node 1 is not a root node");
  EXPECT_EQ(loadError(dir, R"({"asset":{"version":"2.0"},"nodes":[{"mesh":3}]})"),
            "asset.gltf: /nodes/0/mesh: refers to mesh 3, but there are 0");
}

TEST(LoaderGeometry, IndicesPastTheVertexCountAreRefused) {
  const fs::path dir = test::freshDir("loader_indices");
  std::vector<uint8_t> b = trianglePositions();
  append<uint16_t>(b, {0, 1, 3, 0});
  const std::string doc = R"({"asset":{"version":"2.0"},"buffers":[{"uri":"data:application/octet-stream;base64,)" +
                          base64(b) +
                          R"(","byteLength":44}],
    "bufferViews":[{"buffer":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":6}],
    "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
                 {"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}],
    "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}]})";
  EXPECT_EQ(loadError(dir, doc), "asset.gltf: /meshes/0/primitives/0/indices: index 2 is 3, past the 3 vertices");
}

// 30 meshes over one triangle; every fifth carries an extension that names an
// accessor (dropped with a warning), and `bad` meshes hold an index past the
// vertex count. Meshes are read in parallel: the Scene, the warnings and the
// reported error must be those of reading them in order.
std::string manyMeshesDoc(const std::vector<int>& bad) {
  std::vector<uint8_t> b = trianglePositions();
  append<uint16_t>(b, {0, 1, 2, 0, 1, 3});
  std::string meshes;
  for (int m = 0; m < 30; ++m) {
    const bool isBad = std::find(bad.begin(), bad.end(), m) != bad.end();
    meshes += std::string(m ? "," : "") + R"({"name":"m)" + std::to_string(m) +
              R"(","primitives":[{"attributes":{"POSITION":0},"indices":)" + (isBad ? "2" : "1") + "}]" +
              (m % 5 == 0 ? R"(,"extensions":{"EXT_vendor_ref":{"accessor":0}})" : "") + "}";
  }
  return R"({"asset":{"version":"2.0"},"extensionsUsed":["EXT_vendor_ref"],
    "buffers":[{"uri":"data:application/octet-stream;base64,)" +
         base64(b) + R"(","byteLength":48}],
    "bufferViews":[{"buffer":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":12}],
    "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
                 {"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"},
                 {"bufferView":1,"byteOffset":6,"componentType":5123,"count":3,"type":"SCALAR"}],
    "meshes":[)" +
         meshes + "]}";
}

TEST(LoaderMeshes, ReadInParallelAsInDocumentOrder) {
  const fs::path dir = test::freshDir("loader_parallel_meshes");
  test::writeText(dir / "good.gltf", manyMeshesDoc({}));
  test::writeText(dir / "bad.gltf", manyMeshesDoc({23, 11, 17}));
  for (int threads : {1, 2, 4, 0}) {
    LoadOptions options;
    options.threads = threads;
    LoadReport report;
    const Scene s = loadAsset(dir / "good.gltf", &report, options);
    ASSERT_EQ(s.meshes.size(), 30u) << threads;
    for (size_t m = 0; m < 30; ++m) {
      EXPECT_EQ(s.meshes[m].name, "m" + std::to_string(m)) << threads;
      EXPECT_EQ(s.meshes[m].primitives[0].indices, (std::vector<uint32_t>{0, 1, 2})) << threads;
    }
    const std::vector<std::string> expected = {
        "/meshes/0/extensions/EXT_vendor_ref: dropped (it references accessors or buffer views)",
        "/meshes/5/extensions/EXT_vendor_ref: dropped (it references accessors or buffer views)",
        "/meshes/10/extensions/EXT_vendor_ref: dropped (it references accessors or buffer views)",
        "/meshes/15/extensions/EXT_vendor_ref: dropped (it references accessors or buffer views)",
        "/meshes/20/extensions/EXT_vendor_ref: dropped (it references accessors or buffer views)",
        "/meshes/25/extensions/EXT_vendor_ref: dropped (it references accessors or buffer views)"};
    EXPECT_EQ(report.warnings, expected) << threads;
    try {
      loadAsset(dir / "bad.gltf", nullptr, options);
      FAIL() << "expected AssetError";
    } catch (const AssetError& e) {
      EXPECT_STREQ(e.what(), "bad.gltf: /meshes/11/primitives/0/indices: index 2 is 3, past the 3 vertices") << threads;
    }
  }
}

TEST(LoaderGeometry, NanPositionsAreRefused) {
  const fs::path dir = test::freshDir("loader_nan");
  std::vector<uint8_t> b;
  append<float>(b, {0, 0, 0, 1, 0, 0, 0, std::nanf(""), 0});
  test::writeBytes(dir / "b.bin", b);
  EXPECT_EQ(loadError(dir, triangleDoc("b.bin")), "asset.gltf: /accessors/0: element 2 holds a NaN or infinite value");
}

TEST(LoaderGeometry, StripsAndFansBecomeListsWithConsistentWinding) {
  const fs::path dir = test::freshDir("loader_strips");
  std::vector<uint8_t> b;
  append<float>(b, {0, 0, 0, 0, 1, 0, 1, 0, 0, 1, 1, 0, 2, 0, 0});
  for (int mode : {5, 6}) {
    const std::string doc = R"({"asset":{"version":"2.0"},"buffers":[{"uri":"data:application/octet-stream;base64,)" +
                            base64(b) + R"(","byteLength":60}],"bufferViews":[{"buffer":0,"byteLength":60}],
      "accessors":[{"bufferView":0,"componentType":5126,"count":5,"type":"VEC3","min":[0,0,0],"max":[2,1,0]}],
      "meshes":[{"primitives":[{"attributes":{"POSITION":0},"mode":)" +
                            std::to_string(mode) + "}]}]}";
    test::writeText(dir / "s.gltf", doc);
    const Scene s = loadAsset(dir / "s.gltf");
    const Primitive& p = s.meshes[0].primitives[0];
    EXPECT_EQ(p.mode, PrimitiveMode::Triangles);
    EXPECT_TRUE(p.hasIndices);
    if (mode == 5) EXPECT_EQ(p.indices, (std::vector<uint32_t>{0, 1, 2, 2, 1, 3, 2, 3, 4}));
    else EXPECT_EQ(p.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 0, 3, 4}));
  }
}

TEST(LoaderGeometry, SparseAndNormalizedAccessorsDequantizeExactly) {
  const fs::path dir = test::freshDir("loader_sparse");
  std::vector<uint8_t> b;
  append<int16_t>(b, {-32768, 0, 32767, 16384, 0, 0, 0, 0});  // 4 x VEC2 normalized short (view 0, 16 bytes)
  append<uint8_t>(b, {2, 0, 0, 0});                           // sparse index (view 1)
  append<int16_t>(b, {-16384, 32767});                        // sparse value (view 2)
  const std::string doc = R"({"asset":{"version":"2.0"},"buffers":[{"uri":"data:application/octet-stream;base64,)" +
                          base64(b) + R"(","byteLength":24}],
    "bufferViews":[{"buffer":0,"byteLength":16},{"buffer":0,"byteOffset":16,"byteLength":1},{"buffer":0,"byteOffset":20,"byteLength":4}],
    "accessors":[{"bufferView":0,"componentType":5122,"normalized":true,"count":4,"type":"VEC2",
      "sparse":{"count":1,"indices":{"bufferView":1,"componentType":5121},"values":{"bufferView":2}}}],
    "extensionsUsed":["KHR_mesh_quantization"],
    "meshes":[{"primitives":[{"attributes":{"TEXCOORD_0":0},"mode":0}]}]})";
  test::writeText(dir / "q.gltf", doc);
  const Scene s = loadAsset(dir / "q.gltf");
  const Attribute* uv = s.meshes[0].primitives[0].find("TEXCOORD_0");
  ASSERT_NE(uv, nullptr);
  EXPECT_EQ(uv->data,
            (std::vector<float>{-1.0f, 0.0f, 1.0f, 16384.0f / 32767.0f, -16384.0f / 32767.0f, 1.0f, 0.0f, 0.0f}));
  EXPECT_EQ(uv->sourceType, ComponentType::Short);
  EXPECT_TRUE(uv->sourceNormalized);
}

TEST(LoaderExtensions, UnsupportedRequiredExtensionIsAnError) {
  const fs::path dir = test::freshDir("loader_required");
  EXPECT_EQ(loadError(dir, R"({"asset":{"version":"2.0"},"extensionsUsed":["KHR_materials_unlit","EXT_unknown_x"],
      "extensionsRequired":["KHR_materials_unlit","EXT_unknown_x"]})"),
            "asset.gltf: /extensionsRequired/1: required extension EXT_unknown_x is not supported");
}

TEST(LoaderExtensions, UnknownExtensionsAndExtrasAreKeptVerbatim) {
  const fs::path dir = test::freshDir("loader_verbatim");
  test::writeText(dir / "v.gltf", R"({"asset":{"version":"2.0","extras":{"b":1,"a":[true,null]}},
    "extensionsUsed":["EXT_vendor_thing"],
    "materials":[{"name":"m","extensions":{"EXT_vendor_thing":{"z":1,"y":{"x":"s"}}},"extras":"note"}],
    "nodes":[{"extensions":{"EXT_vendor_thing":{"ref":"nodes/0"}}}]})");
  const Scene s = loadAsset(dir / "v.gltf");
  EXPECT_EQ(s.asset.extras.dump(), R"({"b":1,"a":[true,null]})");
  EXPECT_EQ(s.materials[0].extensions.dump(), R"({"EXT_vendor_thing":{"z":1,"y":{"x":"s"}}})");
  EXPECT_EQ(s.materials[0].extras.dump(), R"("note")");
  EXPECT_EQ(s.nodes[0].extensions.dump(), R"({"EXT_vendor_thing":{"ref":"nodes/0"}})");
}

TEST(LoaderAssets, DracoDecodesToTheSameGeometryAsTheUncompressedTwin) {
  const fs::path assets = test::assetsDir();
  if (assets.empty()) GTEST_SKIP() << "../shared/assets is absent";
  LoadReport report;
  const Scene draco = loadAsset(assets / "assimp/test/models/glTF2/draco/2CylinderEngine.gltf", &report);
  const Scene plain = loadAsset(assets / "assimp/test/models/glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb");
  EXPECT_TRUE(report.usedDraco);
  const InspectFigures a = inspectScene(draco), b = inspectScene(plain);
  // gltfpack -v on the plain file: "115 draw calls (115 instances, 121496 triangles)".
  EXPECT_EQ(b.drawCalls, 115u);
  EXPECT_EQ(b.triangles, 121496u);
  EXPECT_EQ(a.drawCalls, 115u);
  // The Draco encoder dropped degenerate faces: gltf-validator counts 65311
  // mesh triangles in the Draco file against 75730 in the plain one.
  auto meshTriangles = [](const Scene& s) {
    size_t n = 0;
    for (const Mesh& m : s.meshes)
      for (const Primitive& p : m.primitives) n += p.elementCount() / 3;
    return n;
  };
  EXPECT_EQ(meshTriangles(draco), 65311u);
  EXPECT_EQ(meshTriangles(plain), 75730u);
  EXPECT_EQ(a.triangles, 110336u);
  // Draco quantizes positions: compare each mesh's bounds within 0.5% of its extent.
  ASSERT_EQ(draco.meshes.size(), plain.meshes.size());
  for (size_t m = 0; m < draco.meshes.size(); ++m)
    for (size_t p = 0; p < draco.meshes[m].primitives.size(); ++p) {
      const Attribute* pa = draco.meshes[m].primitives[p].find("POSITION");
      const Attribute* pb = plain.meshes[m].primitives[p].find("POSITION");
      ASSERT_TRUE(pa && pb);
      for (int k = 0; k < 3; ++k) {
        float lo[2] = {1e30f, 1e30f}, hi[2] = {-1e30f, -1e30f};
        const Attribute* both[2] = {pa, pb};
        for (int w = 0; w < 2; ++w)
          for (size_t v = 0; v < both[w]->count(); ++v) {
            lo[w] = std::min(lo[w], both[w]->data[v * 3 + size_t(k)]);
            hi[w] = std::max(hi[w], both[w]->data[v * 3 + size_t(k)]);
          }
        const float extent = std::max(hi[1] - lo[1], 1e-6f);
        EXPECT_NEAR(lo[0], lo[1], 0.005f * extent + 1e-4f) << "mesh " << m << " axis " << k;
        EXPECT_NEAR(hi[0], hi[1], 0.005f * extent + 1e-4f) << "mesh " << m << " axis " << k;
      }
    }
}

TEST(LoaderAssets, MeshoptDecodesTheBox) {
  const fs::path assets = test::assetsDir();
  if (assets.empty()) GTEST_SKIP() << "../shared/assets is absent";
  for (const char* name : {"BoxMeshopt.glb", "BoxMeshopt.gltf"}) {
    LoadReport report;
    const Scene s = loadAsset(assets / "gltf-transform/packages/extensions/test/in" / name, &report);
    EXPECT_TRUE(report.usedMeshopt) << name;
    const InspectFigures f = inspectScene(s);
    EXPECT_EQ(f.triangles, 12u) << name;
    EXPECT_EQ(f.vertices, 24u) << name;
    // The two files quantize differently (normalized shorts under a 0.5
    // scale, unsigned shorts 0..16383 under a 2^-14 scale); in world space
    // both are the unit box centred on the origin.
    const Attribute* pos = s.meshes[0].primitives[0].find("POSITION");
    ASSERT_NE(pos, nullptr);
    const Node* meshNode = nullptr;
    for (const Node& n : s.nodes)
      if (n.mesh == 0) meshNode = &n;
    ASSERT_NE(meshNode, nullptr);
    const Mat4& w = meshNode->world;
    for (size_t v = 0; v < pos->count(); ++v)
      for (int row = 0; row < 3; ++row) {
        const double x = w[size_t(row)] * pos->data[v * 3] + w[size_t(4 + row)] * pos->data[v * 3 + 1] +
                         w[size_t(8 + row)] * pos->data[v * 3 + 2] + w[size_t(12 + row)];
        EXPECT_NEAR(std::fabs(x), 0.5, 1e-4) << name << " vertex " << v;
      }
  }
}

}  // namespace
}  // namespace toonbake
