// Tests for scene/encoded_accessor, scene/byte_arena and the writer's parallel
// encoding: exact bytes of each encoding, the arena's guarantees, the same
// file for any thread count (streams repeated across primitives included),
// errors in document order, and a file written from many pieces.
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "scene/atomic_file.h"
#include "scene/byte_arena.h"
#include "scene/encoded_accessor.h"
#include "scene/error.h"
#include "scene/writer.h"

namespace toonbake {
namespace {

namespace fs = std::filesystem;

Attribute makeAttribute(std::string semantic, int components, std::vector<float> data,
                        ComponentType encoding = ComponentType::Float, bool normalized = false) {
  Attribute a;
  a.semantic = std::move(semantic);
  a.components = components;
  a.data = std::move(data);
  a.encoding = encoding;
  a.encodingNormalized = normalized;
  return a;
}

std::vector<uint8_t> bytesOf(const EncodedAccessor& e) { return {e.bytes.begin(), e.bytes.end()}; }

TEST(ByteArena, HandsOutZeroedAlignedDistinctBytesThatAMoveKeeps) {
  ByteArena arena;
  arena.reserve(100);
  std::vector<std::span<uint8_t>> spans;
  for (size_t n : {size_t(3), size_t(17), size_t(0), size_t(3) << 20, size_t(5)}) spans.push_back(arena.allocate(n));
  for (size_t i = 0; i < spans.size(); ++i) {
    EXPECT_EQ(reinterpret_cast<uintptr_t>(spans[i].data()) % 16, 0u) << i;
    for (uint8_t b : spans[i]) ASSERT_EQ(b, 0) << i;
    std::memset(spans[i].data(), int(i + 1), spans[i].size());
  }
  EXPECT_EQ(spans[3].size(), size_t(3) << 20);  // larger than any mapping so far: a mapping of its own
  ByteArena moved = std::move(arena);
  for (size_t i = 0; i < spans.size(); ++i)
    for (uint8_t b : spans[i]) ASSERT_EQ(b, i + 1) << i;
  const std::span<uint8_t> after = moved.allocate(8);
  for (uint8_t b : after) EXPECT_EQ(b, 0);
}

TEST(EncodedAccessor, NormalizedShortPositionsArePaddedToFourBytesWithIntegerBounds) {
  ByteArena arena;
  const Attribute a =
      makeAttribute("POSITION", 3, {1.0f, -1.0f, 0.5f, 0.0f, 16384.0f / 32767.0f, -0.25f}, ComponentType::Short, true);
  const EncodedAccessor e = encodeIntegerAttribute(a, arena, "/p");
  // 32767, -32767, round(16383.5) = 16384; 0, 16384, round(-8191.75) = -8192; 2 padding bytes each.
  const std::vector<uint8_t> expected = {0xFF, 0x7F, 0x01, 0x80, 0x00, 0x40, 0, 0,
                                         0x00, 0x00, 0x00, 0x40, 0x00, 0xE0, 0, 0};
  EXPECT_EQ(bytesOf(e), expected);
  EXPECT_EQ(e.byteStride, 8u);
  EXPECT_EQ(e.target, kArrayBuffer);
  EXPECT_TRUE(e.shared);
  EXPECT_TRUE(e.needsQuantization);
  EXPECT_EQ(e.accessor.dump(),
            R"({"componentType":5122,"normalized":true,"count":2,"type":"VEC3","max":[32767,16384,16384],)"
            R"("min":[0,-32767,-8192]})");
  ASSERT_NE(e.codec.mode, nullptr);
  EXPECT_STREQ(e.codec.mode, "ATTRIBUTES");
  EXPECT_EQ(e.codec.count, 2u);
  EXPECT_EQ(e.codec.stride, 8u);
  EXPECT_EQ(encodedArenaBytes(a), 16u);
}

TEST(EncodedAccessor, CoreEncodingsNeedNoQuantizationExtension) {
  ByteArena arena;
  const EncodedAccessor uv =
      encodeVertexAttribute(makeAttribute("TEXCOORD_0", 2, {0, 1}, ComponentType::UnsignedShort, true), arena, "/t");
  EXPECT_FALSE(uv.needsQuantization);
  EXPECT_EQ(bytesOf(uv), (std::vector<uint8_t>{0, 0, 0xFF, 0xFF}));
  const EncodedAccessor normal =
      encodeVertexAttribute(makeAttribute("NORMAL", 3, {0, 0, 1}, ComponentType::Byte, true), arena, "/n");
  EXPECT_TRUE(normal.needsQuantization);
  EXPECT_EQ(bytesOf(normal), (std::vector<uint8_t>{0, 0, 127, 0}));
}

TEST(EncodedAccessor, FloatsPointIntoTheSceneAndZerosGetNoView) {
  const std::vector<float> data = {1, 2, 3, 4, 5, 6};
  const EncodedAccessor e = encodeFloatAccessor(data, 3, kArrayBuffer, true, "/f");
  EXPECT_EQ(e.bytes.data(), reinterpret_cast<const uint8_t*>(data.data()));
  EXPECT_EQ(e.bytes.size(), 24u);
  EXPECT_TRUE(e.shared);
  EXPECT_EQ(e.accessor["max"].dump(), "[4.0,5.0,6.0]");
  const std::vector<float> copy = data;
  const EncodedAccessor same = encodeFloatAccessor(copy, 3, kArrayBuffer, true, "/g");
  EXPECT_EQ(same.hash, e.hash);
  const EncodedAccessor zeros = encodeFloatAccessor(std::vector<float>(6, 0.0f), 3, kArrayBuffer, false, "/z");
  EXPECT_TRUE(zeros.bytes.empty());
  EXPECT_FALSE(zeros.shared);
  const EncodedAccessor instances = encodeFloatAccessor(data, 3, 0, false, "/i");
  EXPECT_FALSE(instances.shared);  // only vertex streams are shared
  EXPECT_EQ(instances.codec.mode, nullptr);
}

TEST(EncodedAccessor, IndicesAreShortsBelowTheRestartValue) {
  ByteArena arena;
  const std::vector<uint32_t> small = {0, 1, 65534};
  const EncodedAccessor s = encodeIndices(small, true, arena, "/i");
  EXPECT_EQ(bytesOf(s), (std::vector<uint8_t>{0, 0, 1, 0, 0xFE, 0xFF}));
  EXPECT_STREQ(s.codec.mode, "TRIANGLES");
  EXPECT_EQ(s.codec.stride, 2u);
  const std::vector<uint32_t> large = {0, 1, 65535, 2};
  const EncodedAccessor l = encodeIndices(large, true, arena, "/i");
  EXPECT_EQ(l.bytes.data(), reinterpret_cast<const uint8_t*>(large.data()));  // UNSIGNED_INT: the scene's own
  EXPECT_EQ(l.accessor["componentType"], 5125);
  EXPECT_STREQ(l.codec.mode, "INDICES");  // 4 indices are not whole triangles
  EXPECT_THROW(encodeIndices({}, true, arena, "/i"), AssetError);
}

TEST(EncodedAccessor, JointsAreBytesOrShortsAndOutOfRangeIsAnError) {
  ByteArena arena;
  const EncodedAccessor bytes = encodeJoints(makeAttribute("JOINTS_0", 4, {1, 2, 3, 255}), arena, "/j");
  EXPECT_EQ(bytesOf(bytes), (std::vector<uint8_t>{1, 2, 3, 255}));
  EXPECT_FALSE(bytes.shared);
  const EncodedAccessor shorts = encodeJoints(makeAttribute("JOINTS_0", 3, {256, 0, 1}), arena, "/j");
  EXPECT_EQ(bytesOf(shorts), (std::vector<uint8_t>{0, 1, 0, 0, 1, 0, 0, 0}));
  EXPECT_EQ(shorts.byteStride, 8u);
  EXPECT_THROW(encodeJoints(makeAttribute("JOINTS_0", 4, {70000, 0, 0, 0}), arena, "/j"), AssetError);
}

// A scene whose meshes repeat streams (as LOD levels and duplicated meshes
// do), with equal bytes under another semantic, and all-zero and 32-bit cases.
Scene repeatingScene() {
  Scene s;
  std::vector<float> positions, normals;
  for (int i = 0; i < 300; ++i) {
    positions.insert(positions.end(), {float(i % 17) / 17.0f, float(i % 5) / 5.0f, float(i) / 300.0f});
    normals.insert(normals.end(), {0.0f, 1.0f, 0.0f});
  }
  for (int m = 0; m < 40; ++m) {
    Mesh mesh;
    for (int p = 0; p < 3; ++p) {
      Primitive prim;
      const bool quantized = (m + p) % 2 == 0;
      prim.attributes.push_back(
          makeAttribute("POSITION", 3, positions, quantized ? ComponentType::Short : ComponentType::Float, quantized));
      prim.attributes.push_back(makeAttribute("NORMAL", 3, normals, ComponentType::Byte, true));
      prim.attributes.push_back(makeAttribute("_OUTLINE_NORMAL", 3, normals, ComponentType::Byte, true));
      prim.attributes.push_back(makeAttribute("_ZERO", 1, std::vector<float>(300, 0.0f)));
      prim.hasIndices = true;
      for (uint32_t t = 0; t + 2 < 300; ++t) prim.indices.insert(prim.indices.end(), {t, t + 1, t + 2});
      if (m == 5 && p == 1) prim.indices.insert(prim.indices.end(), {0, 1, 70000});  // 32-bit indices
      mesh.primitives.push_back(std::move(prim));
    }
    s.meshes.push_back(std::move(mesh));
    if (m % 7 == 3) positions[0] += 1.0f / 32767.0f;  // the next meshes' positions differ from these
  }
  return s;
}

TEST(WriterEncoding, SameFileForEveryThreadCountAndRepeatedStreamsStoredOnce) {
  const Scene s = repeatingScene();
  WriteOptions one;
  one.threads = 1;
  const EncodedAsset reference = encodeAsset(s, OutputFormat::Gltf, "r.bin", one);
  for (int threads : {2, 4, 0}) {
    WriteOptions options;
    options.threads = threads;
    const EncodedAsset out = encodeAsset(s, OutputFormat::Gltf, "r.bin", options);
    EXPECT_EQ(out.document, reference.document) << threads;
    EXPECT_EQ(out.bin, reference.bin) << threads;
  }
  const Json doc = Json::parse(reference.document);
  // Per primitive 4 vertex accessors and 1 index list, 120 primitives; the
  // shared ones are: POSITION as float and as short for each of the 7
  // position streams (14), NORMAL = _OUTLINE_NORMAL (1: placing compares the
  // bytes, whatever the semantic); every _ZERO and index list has its own.
  std::set<int> positions, normals;
  size_t zeros = 0;
  for (const Json& mesh : doc["meshes"])
    for (const Json& prim : mesh["primitives"]) {
      positions.insert(prim["attributes"]["POSITION"].get<int>());
      normals.insert(prim["attributes"]["NORMAL"].get<int>());
      EXPECT_EQ(prim["attributes"]["NORMAL"], prim["attributes"]["_OUTLINE_NORMAL"]);
      EXPECT_FALSE(doc["accessors"][prim["attributes"]["_ZERO"].get<size_t>()].contains("bufferView"));
      ++zeros;
    }
  EXPECT_EQ(positions.size(), 14u);
  EXPECT_EQ(normals.size(), 1u);
  EXPECT_EQ(zeros, 120u);
  EXPECT_EQ(doc["accessors"].size(), 14u + 1u + 120u + 120u);
  EXPECT_EQ(doc["accessors"][doc["meshes"][5]["primitives"][1]["indices"].get<size_t>()]["componentType"], 5125);
}

TEST(WriterEncoding, TheFirstBadStreamInDocumentOrderIsReported) {
  for (int threads : {1, 2, 4}) {
    Scene s = repeatingScene();
    s.meshes[30].primitives[2].attributes[1].components = 5;  // no accessor type
    s.meshes[9].primitives[0].attributes[2].components = 5;   // the first one in document order
    s.meshes[20].primitives[1].indices.clear();               // empty index list
    WriteOptions options;
    options.threads = threads;
    try {
      encodeAsset(s, OutputFormat::Glb, "", options);
      FAIL() << "expected AssetError";
    } catch (const AssetError& e) {
      EXPECT_EQ(e.pointer(), "/meshes/9/primitives/0/attributes/_OUTLINE_NORMAL") << threads;
    }
  }
}

TEST(StagedFile, WritesManyPiecesInOrder) {
  const fs::path dir = fs::temp_directory_path() / ("toonbake_pieces_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::vector<std::vector<uint8_t>> storage;
  std::vector<std::span<const uint8_t>> pieces;
  std::vector<uint8_t> expected;
  for (int i = 0; i < 1000; ++i) {  // more than one writev batch
    storage.emplace_back(size_t(i % 13), uint8_t(i));
  }
  for (const auto& piece : storage) {
    pieces.emplace_back(piece);
    expected.insert(expected.end(), piece.begin(), piece.end());
  }
  {
    StagedFile file(dir / "out.bin", pieces);
    file.commit();
  }
  std::ifstream in(dir / "out.bin", std::ios::binary);
  const std::vector<uint8_t> written((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(written, expected);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace toonbake
