// The quantize pass (mesh/quantize_streams.h) on hand-built hard cases, and the
// writer storing what it chose (KHR_mesh_quantization, read back by our loader).
#include <cmath>

#include <gtest/gtest.h>

#include "mesh/quantize_streams.h"
#include "scene/loader.h"
#include "scene/math.h"
#include "scene/scene_ops.h"
#include "scene/writer.h"
#include "tests/test_util.h"

namespace toonbake {
namespace {

using glm::dvec3;

Attribute stream(const std::string& semantic, int components, std::vector<float> data) {
  Attribute a;
  a.semantic = semantic;
  a.components = components;
  a.data = std::move(data);
  return a;
}

// One triangle primitive with the given positions (and unit +z normals).
Mesh triangleMesh(std::vector<float> positions) {
  Primitive p;
  const size_t n = positions.size() / 3;
  p.attributes.push_back(stream("POSITION", 3, std::move(positions)));
  std::vector<float> normals;
  for (size_t i = 0; i < n; ++i) normals.insert(normals.end(), {0, 0, 1});
  p.attributes.push_back(stream("NORMAL", 3, normals));
  Mesh m;
  m.primitives.push_back(std::move(p));
  return m;
}

Scene oneNodeScene(Mesh mesh, Node node = {}) {
  Scene s;
  s.meshes.push_back(std::move(mesh));
  node.mesh = 0;
  s.nodes.push_back(node);
  s.scenes.push_back({"", {0}, nullptr, nullptr});
  s.defaultScene = 0;
  return s;
}

// World positions of every vertex of node n's mesh (first primitive).
std::vector<dvec3> worldPositions(Scene& s, int n) {
  computeWorldTransforms(s);
  const Node& node = s.nodes[size_t(n)];
  const Attribute& pos = *s.meshes[size_t(node.mesh)].primitives[0].find("POSITION");
  std::vector<dvec3> out;
  for (size_t v = 0; v < pos.count(); ++v)
    out.push_back(transformPoint(node.world, dvec3(pos.data[3 * v], pos.data[3 * v + 1], pos.data[3 * v + 2])));
  return out;
}

double largestDistance(const std::vector<dvec3>& a, const std::vector<dvec3>& b) {
  double d = 0;
  for (size_t i = 0; i < a.size(); ++i) d = std::max(d, glm::length(a[i] - b[i]));
  return d;
}

const Json& streamRow(const Json& report, const std::string& kind) {
  for (const Json& row : report["streams"])
    if (row["kind"] == kind) return row;
  static const Json none;
  return none;
}

TEST(QuantizeStreams, LevelFarFromTheOriginKeepsSubMillimetrePrecision) {
  // A 4 m wide piece of level 1e5 m from the origin: the grid is relative to
  // the mesh's own box, so the step is 4 m / 65534, not float's 8 mm at 1e5.
  Scene s = oneNodeScene(triangleMesh({100000, 0, 0, 100004, 0, 0, 100000, 2, 1}));
  const std::vector<dvec3> before = worldPositions(s, 0);
  const Json report = quantizeStreams(s, {});
  const Attribute& pos = *s.meshes[0].primitives[0].find("POSITION");
  EXPECT_EQ(pos.encoding, ComponentType::Short);
  EXPECT_TRUE(pos.encodingNormalized);
  // The dequantization is in the node: centre (100002, 1, 0.5), scale 2 (the largest half extent).
  EXPECT_DOUBLE_EQ(s.nodes[0].translation[0], 100002);
  EXPECT_DOUBLE_EQ(s.nodes[0].translation[1], 1);
  EXPECT_DOUBLE_EQ(s.nodes[0].scale[0], 2);
  const double moved = largestDistance(before, worldPositions(s, 0));
  EXPECT_LE(moved, std::sqrt(3.0) * 0.5 * 2.0 / 32767 + 1e-9);
  const Json& row = streamRow(report, "POSITION");
  EXPECT_EQ(row["streams"], 1);
  EXPECT_NEAR(row["maxError"].get<double>(), moved, 1e-12);
  EXPECT_LT(row["maxError"].get<double>(), 1e-4);  // 0.1 mm
}

TEST(QuantizeStreams, ZeroExtentOnOneAxisAndASinglePointStayFinite) {
  Scene flat = oneNodeScene(triangleMesh({0, 0, 0, 1, 0, 0, 0, 0, 1}));  // y extent 0
  const std::vector<dvec3> before = worldPositions(flat, 0);
  quantizeStreams(flat, {});
  for (float v : flat.meshes[0].primitives[0].find("POSITION")->data) EXPECT_TRUE(std::isfinite(v));
  EXPECT_LE(largestDistance(before, worldPositions(flat, 0)), 1e-4);

  Mesh point = triangleMesh({3, -2, 7});
  point.primitives[0].mode = PrimitiveMode::Points;
  Scene single = oneNodeScene(point);
  quantizeStreams(single, {});
  const Attribute& pos = *single.meshes[0].primitives[0].find("POSITION");
  EXPECT_EQ(pos.data, (std::vector<float>{0, 0, 0}));  // the box centre
  EXPECT_DOUBLE_EQ(single.nodes[0].scale[0], 1);     // no extent: scale 1, not 0
  EXPECT_EQ(worldPositions(single, 0)[0], dvec3(3, -2, 7));
}

TEST(QuantizeStreams, MirroredRotatedNodeAndItsChildKeepTheirWorldTransforms) {
  Node parent;
  parent.rotation = {0, 0.7071067811865476, 0, 0.7071067811865476};
  parent.scale = {-1, 2, 1};  // mirrored
  parent.translation = {5, 0, -3};
  parent.children = {1};
  Scene s = oneNodeScene(triangleMesh({1, 1, 1, 3, 1, 1, 1, 4, 2}), parent);
  Node child;  // a light holder under the mesh node: it must not move
  child.parent = 0;
  child.translation = {0.5, 0.25, 0};
  child.rotation = {0.6, 0, 0, 0.8};
  s.nodes.push_back(child);
  computeWorldTransforms(s);
  const Mat4 childWorld = s.nodes[1].world;
  const double det = determinant3x3(s.nodes[0].world);
  const std::vector<dvec3> before = worldPositions(s, 0);
  quantizeStreams(s, {});
  EXPECT_LE(largestDistance(before, worldPositions(s, 0)), 2.5e-4);
  computeWorldTransforms(s);
  EXPECT_GT(determinant3x3(s.nodes[0].world) * det, 0);  // handedness kept
  for (size_t k = 0; k < 16; ++k) EXPECT_NEAR(s.nodes[1].world[k], childWorld[k], 1e-12) << k;
}

TEST(QuantizeStreams, InstancedNodeTakesTheGridInEveryInstance) {
  Node node;
  node.translation = {10, 0, 0};
  Scene s = oneNodeScene(triangleMesh({-1, 0, 0, 1, 0, 0, 0, 3, 0}), node);
  s.nodes[0].instanceAttributes = {stream("TRANSLATION", 3, {0, 0, 0, 5, 0, 0}),
                                   stream("ROTATION", 4, {0, 0, 0, 1, 0, 0, 0.7071068f, 0.7071068f})};
  auto instanceWorld = [&](size_t i) {
    const Attribute& pos = *s.meshes[0].primitives[0].find("POSITION");
    const Node& n = s.nodes[0];
    const float* t = nullptr;
    const float* r = nullptr;
    const float* sc = nullptr;
    for (const Attribute& a : n.instanceAttributes) {
      if (a.semantic == "TRANSLATION") t = &a.data[3 * i];
      if (a.semantic == "ROTATION") r = &a.data[4 * i];
      if (a.semantic == "SCALE") sc = &a.data[3 * i];
    }
    Node inst;
    if (t) inst.translation = {t[0], t[1], t[2]};
    if (r) inst.rotation = {r[0], r[1], r[2], r[3]};
    if (sc) inst.scale = {sc[0], sc[1], sc[2]};
    const Mat4 m = multiply(n.world, localMatrix(inst));
    std::vector<dvec3> out;
    for (size_t v = 0; v < pos.count(); ++v)
      out.push_back(transformPoint(m, dvec3(pos.data[3 * v], pos.data[3 * v + 1], pos.data[3 * v + 2])));
    return out;
  };
  computeWorldTransforms(s);
  const auto before0 = instanceWorld(0), before1 = instanceWorld(1);
  quantizeStreams(s, {});
  computeWorldTransforms(s);
  EXPECT_EQ(s.nodes[0].translation[0], 10);  // the node itself is not moved
  EXPECT_LE(largestDistance(before0, instanceWorld(0)), 1e-4);
  EXPECT_LE(largestDistance(before1, instanceWorld(1)), 1e-4);
}

TEST(QuantizeStreams, SkinnedAndAnimatedPositionsStayFloatWithTheReason) {
  Scene s = oneNodeScene(triangleMesh({0, 0, 0, 1, 0, 0, 0, 1, 0}));
  s.nodes[0].skin = 0;
  s.skins.push_back({});
  s.skins[0].joints = {0};
  Primitive& p = s.meshes[0].primitives[0];
  p.attributes.push_back(stream("JOINTS_0", 4, std::vector<float>(12, 0)));
  p.attributes.push_back(stream("WEIGHTS_0", 4, {0.5f, 0.3f, 0.2f, 0, 1.0f / 3, 1.0f / 3, 1.0f / 3, 0, 1, 0, 0, 0}));
  const Json report = quantizeStreams(s, {});
  EXPECT_EQ(p.find("POSITION")->encoding, ComponentType::Float);
  EXPECT_EQ(streamRow(report, "POSITION")["keptFloat"], 1);
  EXPECT_EQ(report["skipped"][0]["reason"], "skinned (the node transform does not apply to skinned vertices)");
  // Weights: bytes whose sum is exactly 255 per vertex (1/3 three times rounds to 85 + 85 + 85).
  const Attribute& w = *p.find("WEIGHTS_0");
  EXPECT_EQ(w.encoding, ComponentType::UnsignedByte);
  for (size_t v = 0; v < 3; ++v) {
    int sum = 0;
    for (size_t k = 0; k < 4; ++k) sum += int(std::lround(w.data[4 * v + k] * 255));
    EXPECT_EQ(sum, 255) << v;
  }
  EXPECT_NEAR(w.data[0], 0.5, 1.0 / 255);
  EXPECT_EQ(w.data[3], 0.0f);  // a zero weight stays zero

  Scene animated = oneNodeScene(triangleMesh({0, 0, 0, 1, 0, 0, 0, 1, 0}));
  Animation a;
  a.channels.push_back({0, 0, "translation", nullptr, nullptr, nullptr, nullptr});
  animated.animations.push_back(a);
  const Json r2 = quantizeStreams(animated, {});
  EXPECT_EQ(r2["skipped"][0]["reason"], "the node is animated");
}

TEST(QuantizeStreams, NormalsTakeBytesWithinTheAngleBudgetAndUvsOutsideTheUnitSquareStayFloat) {
  Mesh m = triangleMesh({0, 0, 0, 1, 0, 0, 0, 1, 0});
  Primitive& p = m.primitives[0];
  const float c = float(1 / std::sqrt(3.0));
  p.find("NORMAL")->data = {c, c, c, 0.6f, 0.8f, 0, 0, 0, 0};  // a zero normal stays zero
  p.attributes.push_back(stream("TEXCOORD_0", 2, {0, 0, 1, 0, 0.5f, 1}));
  p.attributes.push_back(stream("TEXCOORD_1", 2, {0, 0, 4, 0, 0, 4}));
  p.attributes.push_back(stream("COLOR_0", 4, std::vector<float>(12, 0.25f)));
  Scene s = oneNodeScene(m);
  QuantizeOptions strict;
  strict.maxNormalDegrees = 0.01;  // bytes cannot do this: shorts
  Scene s2 = s;
  const Json report = quantizeStreams(s, {});
  const Primitive& q = s.meshes[0].primitives[0];
  EXPECT_EQ(q.find("NORMAL")->encoding, ComponentType::Byte);
  EXPECT_LT(streamRow(report, "NORMAL")["maxError"].get<double>(), 0.5);
  EXPECT_EQ(q.find("NORMAL")->data[6], 0.0f);
  EXPECT_EQ(q.find("TEXCOORD_0")->encoding, ComponentType::UnsignedShort);
  EXPECT_EQ(q.find("TEXCOORD_1")->encoding, ComponentType::Float);
  EXPECT_EQ(streamRow(report, "TEXCOORD")["keptFloatBecause"]["values outside [0, 1] and no material to carry a transform"], 1);
  EXPECT_EQ(q.find("COLOR_0")->encoding, ComponentType::UnsignedByte);
  EXPECT_FLOAT_EQ(q.find("COLOR_0")->data[0], 64.0f / 255);

  quantizeStreams(s2, strict);
  EXPECT_EQ(s2.meshes[0].primitives[0].find("NORMAL")->encoding, ComponentType::Short);
}

TEST(QuantizeStreams, WriterStoresTheChosenIntegersAndOurLoaderReadsTheSameValues) {
  Mesh m = triangleMesh({100000, 0, 0, 100004, 0, 0, 100000, 2, 1});
  m.primitives[0].attributes.push_back(stream("TEXCOORD_0", 2, {0, 0, 1, 0, 0.5f, 1}));
  Scene s = oneNodeScene(m);
  quantizeStreams(s, {});
  const std::filesystem::path out = test::freshDir("quantize_writer") / "q.glb";
  const WrittenAsset written = writeAsset(s, out, {});
  EXPECT_EQ(written.extensionsRequired, std::vector<std::string>{"KHR_mesh_quantization"});
  const Scene back = loadAsset(out);
  const Primitive& p = back.meshes[0].primitives[0];
  EXPECT_EQ(p.find("POSITION")->sourceType, ComponentType::Short);
  EXPECT_EQ(p.find("NORMAL")->sourceType, ComponentType::Byte);
  EXPECT_EQ(p.find("TEXCOORD_0")->sourceType, ComponentType::UnsignedShort);
  // Bit-identical to what the pass left in memory: the pass snapped, the writer lost nothing.
  for (const char* semantic : {"POSITION", "NORMAL", "TEXCOORD_0"})
    EXPECT_EQ(p.find(semantic)->data, s.meshes[0].primitives[0].find(semantic)->data) << semantic;
  EXPECT_EQ(back.nodes[0].translation, s.nodes[0].translation);
  // POSITION bytes: 3 shorts padded to 8 per vertex (the last one unpadded) instead of 12.
  const EncodedAsset encoded = encodeAsset(s, OutputFormat::Gltf, "q.bin", {});
  const Json doc = Json::parse(encoded.document.begin(), encoded.document.end());
  const Json& accessor = doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"].get<size_t>()];
  EXPECT_EQ(accessor["componentType"], 5122);
  EXPECT_EQ(accessor["normalized"], true);
  EXPECT_EQ(accessor["max"], Json::array({32767, 16384, 8192}));  // integers, as glTF wants for min/max
  const Json& view = doc["bufferViews"][accessor["bufferView"].get<size_t>()];
  EXPECT_EQ(view["byteStride"], 8);
  // Three elements of 8 bytes, the last padded too: three.js r187 reads a
  // strided view as count x stride (docs/readers.md).
  EXPECT_EQ(view["byteLength"], 3 * 8);
}

TEST(QuantizeStreams, WriterSharesEqualStreamsAcrossPrimitives) {
  Mesh m = triangleMesh({0, 0, 0, 1, 0, 0, 0, 1, 0});
  Primitive copy = m.primitives[0];
  copy.indices = {0, 2, 1};
  copy.hasIndices = true;
  m.primitives.push_back(copy);
  Scene s = oneNodeScene(m);
  quantizeStreams(s, {});
  const EncodedAsset encoded = encodeAsset(s, OutputFormat::Gltf, "x.bin", {});
  const Json doc = Json::parse(encoded.document.begin(), encoded.document.end());
  const Json& prims = doc["meshes"][0]["primitives"];
  EXPECT_EQ(prims[0]["attributes"]["POSITION"], prims[1]["attributes"]["POSITION"]);
  EXPECT_EQ(prims[0]["attributes"]["NORMAL"], prims[1]["attributes"]["NORMAL"]);
  EXPECT_EQ(doc["accessors"].size(), 3u);  // POSITION, NORMAL, the one index list
}

}  // namespace
}  // namespace toonbake

namespace toonbake {
namespace {

TEST(QuantizeStreams, ToonRimTakesBytesWithItsScaleOnTheMaterial) {
  Mesh m = triangleMesh({0, 0, 0, 1, 0, 0, 0, 1, 0});
  m.primitives[0].material = 0;
  m.primitives[0].attributes.push_back(stream("_TOON_RIM", 4, {0.1f, 0.2f, 0.4f, 2, 0, 0, 0, 8, 0.4f, 0.4f, 0.4f, 5}));
  Scene s = oneNodeScene(m);
  Material family;
  family.extensions = Json::parse(R"({"TOONBAKE_materials_toon":{"rim":{"vertexAttribute":"_TOON_RIM"}}})");
  s.materials.push_back(family);
  const std::vector<float> original = s.meshes[0].primitives[0].find("_TOON_RIM")->data;
  const Json report = quantizeStreams(s, {});
  const Attribute& rim = *s.meshes[0].primitives[0].find("_TOON_RIM");
  EXPECT_EQ(rim.encoding, ComponentType::UnsignedByte);
  EXPECT_EQ(s.materials[0].extensions["TOONBAKE_materials_toon"]["rim"]["vertexAttributeScale"],
            Json::parse("[0.4000000059604645, 0.4000000059604645, 0.4000000059604645, 8.0]"));
  // Read back as a reader does: value x scale, within half a step of the original.
  for (size_t i = 0; i < rim.data.size(); ++i) {
    const double scale = i % 4 == 3 ? 8.0 : double(0.4f);
    EXPECT_NEAR(rim.data[i] * scale, original[i], scale / 255 / 2 + 1e-7) << i;
  }
  EXPECT_LE(streamRow(report, "_TOON_RIM")["maxError"].get<double>(), 8.0 / 255 / 2 + 1e-7);
}

}  // namespace
}  // namespace toonbake

namespace toonbake {
namespace {

// Triangles as sets of rotations: meshopt's triangle codec may start a
// triangle at another corner (same winding, same triangle).
std::vector<std::array<uint32_t, 3>> canonicalTriangles(const std::vector<uint32_t>& indices) {
  std::vector<std::array<uint32_t, 3>> out;
  for (size_t t = 0; t + 2 < indices.size(); t += 3) {
    std::array<uint32_t, 3> tri = {indices[t], indices[t + 1], indices[t + 2]};
    while (tri[0] != std::min({tri[0], tri[1], tri[2]})) tri = {tri[1], tri[2], tri[0]};
    out.push_back(tri);
  }
  return out;
}

// The pass runs its position groups and streams in parallel: the report and
// the written bytes are the same for 1, 2 and 4 threads (the VR level fixture).
TEST(QuantizeStreams, TheSameForAnyThreadCount) {
  const std::filesystem::path dir = test::freshDir("quantize_threads");
  const std::filesystem::path level = dir / "level.glb";
  ASSERT_EQ(test::runCommand(std::string(TOONBAKE_CLI) + " fixture vr-level -o " + level.string()), 0);
  auto run = [&](int threads) {
    Scene s = loadAsset(level);
    QuantizeOptions o;
    o.threads = threads;
    const Json report = quantizeStreams(s, o);
    return std::make_pair(report.dump(), encodeAsset(s, OutputFormat::Glb, "", {}).document);
  };
  const auto one = run(1);
  EXPECT_GT(one.first.size(), 100u);
  for (int threads : {2, 4}) {
    const auto other = run(threads);
    EXPECT_EQ(other.first, one.first) << threads;
    EXPECT_TRUE(other.second == one.second) << threads;
  }
}

// --compress: EXT_meshopt_compression over the quantized streams decodes to
// exactly the vertex bytes of the uncompressed file and the same triangles,
// in the same order and winding (the VR level fixture, baked).
TEST(MeshoptCompression, DecodesToExactlyTheQuantizedStreams) {
  const std::filesystem::path dir = test::freshDir("meshopt_roundtrip");
  const std::filesystem::path level = dir / "level.glb";
  ASSERT_EQ(test::runCommand(std::string(TOONBAKE_CLI) + " fixture vr-level -o " + level.string()), 0);
  ASSERT_EQ(test::runCommand(std::string(TOONBAKE_CLI) + " bake " + level.string() + " -o " + (dir / "q.glb").string()), 0);
  ASSERT_EQ(test::runCommand(std::string(TOONBAKE_CLI) + " bake " + level.string() + " --compress -o " +
                             (dir / "c.glb").string()),
            0);
  const Scene plain = loadAsset(dir / "q.glb");
  const Scene compressed = loadAsset(dir / "c.glb");
  ASSERT_EQ(plain.meshes.size(), compressed.meshes.size());
  size_t streams = 0;
  for (size_t m = 0; m < plain.meshes.size(); ++m)
    for (size_t p = 0; p < plain.meshes[m].primitives.size(); ++p) {
      const Primitive& a = plain.meshes[m].primitives[p];
      const Primitive& b = compressed.meshes[m].primitives[p];
      EXPECT_EQ(canonicalTriangles(a.indices), canonicalTriangles(b.indices)) << m << "/" << p;
      ASSERT_EQ(a.attributes.size(), b.attributes.size());
      for (size_t k = 0; k < a.attributes.size(); ++k) {
        EXPECT_EQ(a.attributes[k].semantic, b.attributes[k].semantic);
        EXPECT_EQ(a.attributes[k].sourceType, b.attributes[k].sourceType);
        EXPECT_EQ(a.attributes[k].data, b.attributes[k].data) << m << "/" << p << " " << a.attributes[k].semantic;
        ++streams;
      }
    }
  EXPECT_GT(streams, 300u);
  const size_t plainBytes = test::readBytes(dir / "q.glb").size();
  const size_t compressedBytes = test::readBytes(dir / "c.glb").size();
  EXPECT_LT(compressedBytes * 2, plainBytes) << compressedBytes << " vs " << plainBytes;
}

}  // namespace
}  // namespace toonbake

namespace toonbake {
namespace {

// The hard cases a review found: each once.
TEST(QuantizeStreams, ReviewedEdgeCases) {
  // A rim scale already on the material (a baked file baked again) is kept in the values.
  Mesh m = triangleMesh({0, 0, 0, 1, 0, 0, 0, 1, 0});
  m.primitives[0].material = 0;
  m.primitives[0].attributes.push_back(stream("_TOON_RIM", 4, std::vector<float>(12, 0.5f)));
  Scene s = oneNodeScene(m);
  Material family;
  family.extensions = Json::parse(
      R"({"TOONBAKE_materials_toon":{"rim":{"vertexAttribute":"_TOON_RIM","vertexAttributeScale":[0.4,0.4,0.4,8]}}})");
  s.materials.push_back(family);
  quantizeStreams(s, {});
  const Json& scale = s.materials[0].extensions["TOONBAKE_materials_toon"]["rim"]["vertexAttributeScale"];
  EXPECT_NEAR(scale[0].get<double>() * s.meshes[0].primitives[0].find("_TOON_RIM")->data[0], 0.2, 1e-6);
  EXPECT_NEAR(scale[3].get<double>() * s.meshes[0].primitives[0].find("_TOON_RIM")->data[3], 4.0, 1e-6);

  // An instanced node with only a custom instance attribute gets TRANSLATION and SCALE of its count.
  Scene inst = oneNodeScene(triangleMesh({0, 0, 0, 2, 0, 0, 0, 2, 0}));
  inst.nodes[0].instanceAttributes = {stream("_ID", 1, {0, 1, 2})};
  quantizeStreams(inst, {});
  for (const Attribute& a : inst.nodes[0].instanceAttributes) EXPECT_EQ(a.count(), 3u) << a.semantic;

  // A normal longer than 1 is not clamped into another direction: it stays float.
  Scene longNormal = oneNodeScene(triangleMesh({0, 0, 0, 1, 0, 0, 0, 1, 0}));
  longNormal.meshes[0].primitives[0].find("NORMAL")->data = {3, 4, 0, 0, 0, 1, 0, 0, 1};
  const Json r = quantizeStreams(longNormal, {});
  EXPECT_EQ(longNormal.meshes[0].primitives[0].find("NORMAL")->encoding, ComponentType::Float);
  EXPECT_EQ(streamRow(r, "NORMAL")["keptFloat"], 1);

  // A near-black linear colour would move by several sRGB steps in a byte: shorts.
  Scene dark = oneNodeScene(triangleMesh({0, 0, 0, 1, 0, 0, 0, 1, 0}));
  dark.meshes[0].primitives[0].attributes.push_back(stream("COLOR_0", 3, {0.002f, 0.5f, 1, 1, 1, 1, 1, 1, 1}));
  quantizeStreams(dark, {});
  EXPECT_EQ(dark.meshes[0].primitives[0].find("COLOR_0")->encoding, ComponentType::UnsignedShort);
}

}  // namespace
}  // namespace toonbake

namespace toonbake {
namespace {

// A 64 x 64 PNG's first bytes: signature and IHDR, enough for sniffImageSize.
std::vector<uint8_t> pngHeader(uint32_t side) {
  std::vector<uint8_t> b = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13, 'I', 'H', 'D', 'R'};
  for (int shift : {24, 16, 8, 0}) b.push_back(uint8_t(side >> shift));
  for (int shift : {24, 16, 8, 0}) b.push_back(uint8_t(side >> shift));
  b.insert(b.end(), {8, 6, 0, 0, 0, 0, 0, 0, 0});
  return b;
}

// Tiling UVs (outside [0, 1]) take a per-material KHR_texture_transform grid
// while 16 bits hold them to the texel budget; the transform goes on every
// texture info of the material reading the set, and is required.
TEST(QuantizeStreams, TilingUvsTakeATextureTransformWithinTheTexelBudget) {
  auto sceneWithTiling = [](uint32_t side, float extent) {
    Mesh m = triangleMesh({0, 0, 0, 1, 0, 0, 0, 1, 0});
    m.primitives[0].material = 0;
    m.primitives[0].attributes.push_back(stream("TEXCOORD_0", 2, {-2, -1, extent - 2, -1, -2, extent - 1}));
    Scene s = oneNodeScene(m);
    Material mat;
    mat.baseColorTexture.texture = 0;
    mat.extensions = Json::parse(R"({"TOONBAKE_materials_toon":{"shadeTexture":{"index":0}}})");
    s.materials.push_back(mat);
    s.textures.push_back({});
    s.textures[0].source = 0;
    s.images.push_back({});
    s.images[0].data = pngHeader(side);
    return s;
  };
  Scene s = sceneWithTiling(64, 6);
  const std::vector<float> original = s.meshes[0].primitives[0].find("TEXCOORD_0")->data;
  quantizeStreams(s, {});
  const Attribute& uv = *s.meshes[0].primitives[0].find("TEXCOORD_0");
  EXPECT_EQ(uv.encoding, ComponentType::UnsignedShort);
  const Json& t = s.materials[0].baseColorTexture.extensions["KHR_texture_transform"];
  EXPECT_EQ(t["offset"], Json::parse("[-2.0, -1.0]"));
  EXPECT_EQ(s.materials[0].extensions["TOONBAKE_materials_toon"]["shadeTexture"]["extensions"]["KHR_texture_transform"], t);
  for (size_t i = 0; i < uv.data.size(); ++i) {
    const double back = t["offset"][i % 2].get<double>() + t["scale"][i % 2].get<double>() * uv.data[i];
    EXPECT_NEAR(back, original[i], 6.0 / 65535) << i;
  }
  EXPECT_NE(std::find(s.extensionsRequired.begin(), s.extensionsRequired.end(), "KHR_texture_transform"),
            s.extensionsRequired.end());

  // The same range on a 4096-texel texture: half a step is 0.19 texel, over the budget: FLOAT.
  Scene big = sceneWithTiling(4096, 6);
  quantizeStreams(big, {});
  EXPECT_EQ(big.meshes[0].primitives[0].find("TEXCOORD_0")->encoding, ComponentType::Float);
  EXPECT_TRUE(big.materials[0].baseColorTexture.extensions.is_null());
  EXPECT_TRUE(big.extensionsRequired.empty());
}

}  // namespace
}  // namespace toonbake
