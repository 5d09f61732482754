// Tests for bake/writer: JSON layout, binary layout, GLB container, .gltf
// output, determinism, atomic file output and Draco compression.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <draco/compression/decode.h>
#include <draco/core/decoder_buffer.h>
#include <draco/mesh/mesh.h>
#include <gtest/gtest.h>

#include "scene/atomic_file.h"
#include "scene/error.h"
#include "scene/scene.h"
#include "scene/sha256.h"
#include "scene/version.h"
#include "scene/writer.h"

namespace toonbake {
namespace {

namespace fs = std::filesystem;

constexpr int kGridW = 350, kGridH = 200;  // 70000 vertices: forces 32-bit indices
constexpr float kStepX = 0.01f, kStepY = 0.02f;

float gridZ(int i, int j) { return 0.001f * float((i * 7 + j * 3) % 13); }

Attribute makeAttribute(std::string semantic, int components, std::vector<float> data) {
  Attribute a;
  a.semantic = std::move(semantic);
  a.components = components;
  a.data = std::move(data);
  return a;
}

Primitive makeGridPrimitive() {
  Primitive p;
  std::vector<float> pos, nrm, uv;
  for (int j = 0; j < kGridH; ++j) {
    for (int i = 0; i < kGridW; ++i) {
      pos.insert(pos.end(), {float(i) * kStepX, float(j) * kStepY, gridZ(i, j)});
      nrm.insert(nrm.end(), {0, 0, 1});
      uv.insert(uv.end(), {float(i) / float(kGridW - 1), float(j) / float(kGridH - 1)});
    }
  }
  p.attributes.push_back(makeAttribute("POSITION", 3, pos));
  p.attributes.push_back(makeAttribute("NORMAL", 3, nrm));
  p.attributes.push_back(makeAttribute("TEXCOORD_0", 2, uv));
  p.hasIndices = true;
  for (int j = 0; j + 1 < kGridH; ++j) {
    for (int i = 0; i + 1 < kGridW; ++i) {
      const uint32_t a = uint32_t(j * kGridW + i), b = a + 1, c = a + uint32_t(kGridW), d = c + 1;
      p.indices.insert(p.indices.end(), {a, b, d, a, d, c});
    }
  }
  return p;
}

// Non-indexed triangles with skinning attributes.
Primitive makeSkinnedPrimitive() {
  Primitive p;
  p.attributes.push_back(makeAttribute("POSITION", 3, {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, 2, 1, 0, 1, 2, 0}));
  std::vector<float> joints, weights;
  for (int v = 0; v < 6; ++v) {
    joints.insert(joints.end(), {float(v % 4), 0, 0, 0});
    weights.insert(weights.end(), {1, 0, 0, 0});
  }
  p.attributes.push_back(makeAttribute("JOINTS_0", 4, joints));
  p.attributes.push_back(makeAttribute("WEIGHTS_0", 4, weights));
  p.attributes.push_back(makeAttribute("TEXCOORD_0", 2, {0, 0, 1, 0, 0, 1, 1, 1, 1, 0, 0, 1}));
  p.material = 0;
  return p;
}

// Indexed lines with a morph target and joint values that need 16 bits.
Primitive makeLinePrimitive() {
  Primitive p;
  p.mode = PrimitiveMode::Lines;
  p.attributes.push_back(makeAttribute("POSITION", 3, {0, 0, 0, 1, 0, 0, 1, 1, 0}));
  p.attributes.push_back(makeAttribute("JOINTS_0", 4, {300, 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0}));
  p.attributes.push_back(makeAttribute("WEIGHTS_0", 4, {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0}));
  p.hasIndices = true;
  p.indices = {0, 1, 1, 2};
  MorphTarget t;
  t.attributes.push_back(makeAttribute("POSITION", 3, {0, 0, 1, 0, 0, -2, 0.5f, 0, 0}));
  p.targets.push_back(t);
  p.material = 1;
  return p;
}

Scene makeScene() {
  Scene s;
  s.asset.copyright = "test";

  Mesh grid;
  grid.name = "grid";
  grid.primitives.push_back(makeGridPrimitive());
  grid.primitives.push_back(makeSkinnedPrimitive());
  s.meshes.push_back(grid);
  Mesh lines;
  lines.primitives.push_back(makeLinePrimitive());
  lines.weights = {0.5f};
  s.meshes.push_back(lines);

  s.nodes.resize(7);
  Node& root = s.nodes[0];
  root.name = "root";
  root.translation = {1, 2, 3};
  root.children = {1, 2, 3, 5, 6};
  Node& matrixNode = s.nodes[1];
  matrixNode.name = "matrixNode";
  matrixNode.parent = 0;
  matrixNode.hasMatrix = true;
  matrixNode.matrix = {2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 5, 0, 0, 1};
  matrixNode.mesh = 0;
  Node& lineNode = s.nodes[2];
  lineNode.parent = 0;
  lineNode.mesh = 1;
  lineNode.weights = {0.25f};
  lineNode.camera = 0;
  Node& lightNode = s.nodes[3];
  lightNode.name = "light";
  lightNode.parent = 0;
  lightNode.hasMatrix = true;  // identity: no "matrix" written
  lightNode.light = 0;
  lightNode.extras = {{"note", "keep"}};
  Node& joint = s.nodes[4];
  joint.name = "joint";
  joint.parent = 5;
  joint.rotation = {0, 0, 0.7071068, 0.7071068};
  Node& skinRoot = s.nodes[5];
  skinRoot.parent = 0;
  skinRoot.children = {4};
  skinRoot.scale = {2, 2, 2};
  Node& instanced = s.nodes[6];
  instanced.parent = 0;
  instanced.mesh = 0;
  instanced.instanceAttributes.push_back(makeAttribute("TRANSLATION", 3, {0, 0, 0, 10, 0, 0, 20, 0, 0}));

  Skin skin;
  skin.joints = {4};
  skin.skeleton = 5;
  skin.inverseBindMatrices = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -1, 0, 1};
  s.skins.push_back(skin);

  Animation anim;
  anim.name = "move";
  AnimationSampler move;
  move.input = {0, 1, 2};
  move.output = makeAttribute("", 3, {0, 0, 0, 1, 0, 0, 2, 0, 0});
  AnimationSampler turn;
  turn.input = {0, 1, 2};
  turn.output = makeAttribute("", 4, {0, 0, 0, 1, 0, 0, 1, 0, 0, 0, 0, 1});
  turn.interpolation = "STEP";
  anim.samplers = {move, turn};
  AnimationChannel c0;
  c0.sampler = 0;
  c0.node = 4;
  c0.path = "translation";
  AnimationChannel c1;
  c1.sampler = 1;
  c1.node = 4;
  c1.path = "rotation";
  anim.channels = {c0, c1};
  s.animations.push_back(anim);

  Light light;
  light.type = "spot";
  light.color = {1, 0.5f, 0.25f};
  light.intensity = 2;
  light.range = 10;
  s.lights.push_back(light);

  Camera camera;
  camera.yfov = 0.8;
  camera.znear = 0.1;
  s.cameras.push_back(camera);

  Image image;
  image.name = "signature";
  image.data = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};  // mimeType sniffed
  s.images.push_back(image);
  Sampler sampler;
  sampler.magFilter = 9729;
  sampler.wrapS = 33071;
  s.samplers.push_back(sampler);
  Texture texture;
  texture.source = 0;
  texture.sampler = 0;
  s.textures.push_back(texture);

  Material toon;
  toon.name = "toon";
  toon.baseColorFactor = {0.8f, 0.8f, 0.8f, 1};
  toon.baseColorTexture.texture = 0;
  toon.baseColorTexture.extensions = {{"KHR_texture_transform", {{"scale", {2, 2}}}}};
  toon.alphaMode = AlphaMode::Mask;
  toon.extensions = {{"KHR_materials_emissive_strength", {{"emissiveStrength", 2}}}};
  s.materials.push_back(toon);
  Material plain;
  plain.hasPbr = false;
  plain.doubleSided = true;
  plain.extras = {{"extensions", {{"NOT_AN_EXTENSION", {}}}}};  // extras are not walked
  s.materials.push_back(plain);

  SceneRoot main;
  main.name = "main";
  main.nodes = {0};
  s.scenes.push_back(main);
  s.defaultScene = 0;

  s.extensionsRequired = {"KHR_texture_transform", "KHR_materials_variants"};
  return s;
}

uint32_t readU32(const std::vector<uint8_t>& d, size_t offset) {
  uint32_t v = 0;
  std::memcpy(&v, d.data() + offset, 4);
  return v;
}

struct Glb {
  Json json;
  std::vector<uint8_t> bin;  // BIN chunk, with its padding
};

// Checks the container layout and splits it.
void parseGlb(const std::vector<uint8_t>& d, Glb& out) {
  ASSERT_GE(d.size(), 20u);
  EXPECT_EQ(readU32(d, 0), 0x46546C67u);
  EXPECT_EQ(readU32(d, 4), 2u);
  ASSERT_EQ(readU32(d, 8), d.size());
  const uint32_t jsonLength = readU32(d, 12);
  EXPECT_EQ(readU32(d, 16), 0x4E4F534Au);
  EXPECT_EQ(jsonLength % 4, 0u);
  ASSERT_LE(20u + jsonLength, d.size());
  const std::string text(d.begin() + 20, d.begin() + 20 + jsonLength);
  out.json = Json::parse(text);
  // Padding after the JSON text is spaces.
  const size_t end = text.find_last_not_of(' ');
  EXPECT_EQ(text[end], '}');
  EXPECT_LT(text.size() - end - 1, 4u);

  const size_t binHeader = 20 + jsonLength;
  if (binHeader == d.size()) return;
  ASSERT_LE(binHeader + 8, d.size());
  const uint32_t binLength = readU32(d, binHeader);
  EXPECT_EQ(readU32(d, binHeader + 4), 0x004E4942u);
  EXPECT_EQ(binLength % 4, 0u);
  ASSERT_EQ(binHeader + 8 + binLength, d.size());
  out.bin.assign(d.begin() + std::ptrdiff_t(binHeader + 8), d.end());
}

template <typename T>
std::vector<T> readView(const Json& json, const std::vector<uint8_t>& bin, int view) {
  const Json& v = json["bufferViews"][size_t(view)];
  const size_t offset = v.value("byteOffset", size_t(0));
  const size_t length = v["byteLength"];
  EXPECT_EQ(length % sizeof(T), 0u);
  std::vector<T> out(length / sizeof(T));
  std::memcpy(out.data(), bin.data() + offset, length);
  return out;
}

// The accessor's own elements (T: its component type), from its byteOffset
// in its view and at the view's byteStride when there is one.
template <typename T>
std::vector<T> readAccessor(const Json& json, const std::vector<uint8_t>& bin, int accessor) {
  const Json& a = json["accessors"][size_t(accessor)];
  const Json& v = json["bufferViews"][a["bufferView"].get<size_t>()];
  const std::map<std::string, size_t> components = {{"SCALAR", 1}, {"VEC2", 2}, {"VEC3", 3}, {"VEC4", 4}, {"MAT4", 16}};
  const size_t n = components.at(a["type"].get<std::string>()), count = a["count"].get<size_t>();
  const size_t stride = v.value("byteStride", n * sizeof(T));
  const size_t start = v.value("byteOffset", size_t(0)) + a.value("byteOffset", size_t(0));
  EXPECT_LE(start - v.value("byteOffset", size_t(0)) + (count - 1) * stride + n * sizeof(T), v["byteLength"].get<size_t>());
  std::vector<T> out(count * n);
  for (size_t i = 0; i < count; ++i) std::memcpy(&out[i * n], bin.data() + start + i * stride, n * sizeof(T));
  return out;
}

const Json& primitive(const Json& json, size_t mesh, size_t prim) { return json["meshes"][mesh]["primitives"][prim]; }
const Json& accessorOf(const Json& json, int index) { return json["accessors"][size_t(index)]; }

std::array<float, 3> positionMin(const Attribute& a) {
  std::array<float, 3> m{INFINITY, INFINITY, INFINITY};
  for (size_t i = 0; i < a.count(); ++i)
    for (size_t c = 0; c < 3; ++c) m[c] = std::min(m[c], a.data[i * 3 + c]);
  return m;
}
std::array<float, 3> positionMax(const Attribute& a) {
  std::array<float, 3> m{-INFINITY, -INFINITY, -INFINITY};
  for (size_t i = 0; i < a.count(); ++i)
    for (size_t c = 0; c < 3; ++c) m[c] = std::max(m[c], a.data[i * 3 + c]);
  return m;
}

class WriterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scene = makeScene();
    encodedGlb = encodeAsset(scene, OutputFormat::Glb, "", options);
    parseGlb(encodedGlb.document, glb);
  }
  Scene scene;
  WriteOptions options;
  EncodedAsset encodedGlb;
  Glb glb;
};

TEST(WriterFormat, FormatFromExtension) {
  EXPECT_EQ(outputFormatForPath("a/b.gltf"), OutputFormat::Gltf);
  EXPECT_EQ(outputFormatForPath("B.GLTF"), OutputFormat::Gltf);
  EXPECT_EQ(outputFormatForPath("b.glb"), OutputFormat::Glb);
  EXPECT_EQ(outputFormatForPath("b"), OutputFormat::Glb);
  EXPECT_EQ(outputFormatForPath("b.gltf.tmp"), OutputFormat::Glb);
}

TEST(WriterFormat, EmptySceneHasNoBuffer) {
  Scene empty;
  EncodedAsset out = encodeAsset(empty, OutputFormat::Glb, "", {});
  Glb glb;
  parseGlb(out.document, glb);
  EXPECT_TRUE(glb.bin.empty());
  EXPECT_EQ(out.document.size(), 20 + readU32(out.document, 12));
  EXPECT_EQ(glb.json.dump(), R"({"asset":{"version":"2.0","generator":"toonbake )" TOONBAKE_VERSION R"("}})");
  WriteOptions named;
  named.generator = "me";
  EncodedAsset gltf = encodeAsset(empty, OutputFormat::Gltf, "x.bin", named);
  EXPECT_TRUE(gltf.bin.empty());
  EXPECT_EQ(Json::parse(gltf.document).dump(), R"({"asset":{"version":"2.0","generator":"me"}})");
}

TEST_F(WriterTest, GlbContainer) {
  EXPECT_TRUE(encodedGlb.bin.empty());
  const Json& j = glb.json;
  ASSERT_EQ(j["buffers"].size(), 1u);
  EXPECT_FALSE(j["buffers"][0].contains("uri"));
  const size_t byteLength = j["buffers"][0]["byteLength"];
  EXPECT_LE(byteLength, glb.bin.size());
  EXPECT_LT(glb.bin.size() - byteLength, 4u);
  for (size_t i = byteLength; i < glb.bin.size(); ++i) EXPECT_EQ(glb.bin[i], 0) << i;
  for (const Json& v : j["bufferViews"]) {
    const size_t offset = v.value("byteOffset", size_t(0));
    EXPECT_EQ(offset % 4, 0u);
    EXPECT_EQ(v["buffer"], 0);
    EXPECT_LE(offset + size_t(v["byteLength"]), byteLength);
  }
  // Vertex streams of one element size share a view with their byteStride
  // stated (glTF requires it then), each accessor at a whole element of it;
  // every other accessor (indices, animation, skins) has its own view.
  std::map<int, int> users;
  for (const Json& a : j["accessors"]) {
    ASSERT_TRUE(a.contains("bufferView"));
    ++users[int(a["bufferView"])];
  }
  size_t shared = 0;
  for (const auto& [view, n] : users) {
    const Json& v = j["bufferViews"][size_t(view)];
    if (n == 1) continue;
    ++shared;
    EXPECT_EQ(v.value("target", 0), 34962) << view;
    ASSERT_TRUE(v.contains("byteStride")) << view;
    for (const Json& a : j["accessors"])
      if (int(a["bufferView"]) == view) EXPECT_EQ(a.value("byteOffset", size_t(0)) % v["byteStride"].get<size_t>(), 0u);
  }
  EXPECT_GT(shared, 0u);
}

TEST_F(WriterTest, AssetAndExtensionLists) {
  const Json& j = glb.json;
  EXPECT_EQ(j["asset"]["version"], "2.0");
  EXPECT_EQ(j["asset"]["generator"], std::string("toonbake ") + TOONBAKE_VERSION);
  EXPECT_EQ(j["asset"]["copyright"], "test");
  EXPECT_FALSE(j["asset"].contains("minVersion"));
  EXPECT_EQ(j["extensionsUsed"], Json({"EXT_mesh_gpu_instancing", "KHR_lights_punctual",
                                       "KHR_materials_emissive_strength", "KHR_texture_transform"}));
  EXPECT_EQ(j["extensionsRequired"], Json({"KHR_texture_transform"}));
  EXPECT_EQ(j["scene"], 0);
  EXPECT_EQ(j["scenes"], Json::parse(R"([{"name":"main","nodes":[0]}])"));
  // Fixed key order at the root.
  std::vector<std::string> keys;
  for (const auto& [k, v] : j.items()) keys.push_back(k);
  EXPECT_EQ(keys, (std::vector<std::string>{"asset", "extensionsUsed", "extensionsRequired", "scene", "scenes", "nodes",
                                            "cameras", "meshes", "materials", "textures", "images", "samplers", "skins",
                                            "animations", "accessors", "bufferViews", "buffers", "extensions"}));
}

TEST_F(WriterTest, GridPrimitive) {
  const Json& j = glb.json;
  const Json& p = primitive(j, 0, 0);
  EXPECT_FALSE(p.contains("mode"));
  EXPECT_FALSE(p.contains("material"));
  const Primitive& src = scene.meshes[0].primitives[0];

  const Json& pos = accessorOf(j, p["attributes"]["POSITION"]);
  EXPECT_EQ(pos["componentType"], 5126);
  EXPECT_EQ(pos["count"], 70000);
  EXPECT_EQ(pos["type"], "VEC3");
  const auto lo = positionMin(src.attributes[0]), hi = positionMax(src.attributes[0]);
  EXPECT_EQ(pos["min"], Json({double(lo[0]), double(lo[1]), double(lo[2])}));
  EXPECT_EQ(pos["max"], Json({double(hi[0]), double(hi[1]), double(hi[2])}));
  EXPECT_EQ(pos["max"][0], double(float(kGridW - 1) * kStepX));
  EXPECT_EQ(pos["max"][2], double(0.012f));
  EXPECT_EQ(readAccessor<float>(j, glb.bin, p["attributes"]["POSITION"]), src.attributes[0].data);
  EXPECT_EQ(j["bufferViews"][size_t(pos["bufferView"])]["target"], 34962);

  const Json& uv = accessorOf(j, p["attributes"]["TEXCOORD_0"]);
  EXPECT_EQ(uv["type"], "VEC2");
  EXPECT_FALSE(uv.contains("min"));
  EXPECT_EQ(accessorOf(j, p["attributes"]["NORMAL"])["count"], 70000);

  const Json& idx = accessorOf(j, p["indices"]);
  EXPECT_EQ(idx["componentType"], 5125);
  EXPECT_EQ(idx["count"], (kGridW - 1) * (kGridH - 1) * 6);
  EXPECT_EQ(idx["type"], "SCALAR");
  EXPECT_EQ(j["bufferViews"][size_t(idx["bufferView"])]["target"], 34963);
  EXPECT_EQ(readAccessor<uint32_t>(j, glb.bin, p["indices"]), src.indices);
}

TEST_F(WriterTest, SkinnedAndLinePrimitives) {
  const Json& j = glb.json;
  const Json& skinned = primitive(j, 0, 1);
  EXPECT_EQ(skinned["material"], 0);
  EXPECT_FALSE(skinned.contains("indices"));
  const Json& joints = accessorOf(j, skinned["attributes"]["JOINTS_0"]);
  EXPECT_EQ(joints["componentType"], 5121);
  EXPECT_EQ(joints["type"], "VEC4");
  EXPECT_EQ(joints["count"], 6);
  const std::vector<uint8_t> jointBytes = readAccessor<uint8_t>(j, glb.bin, skinned["attributes"]["JOINTS_0"]);
  ASSERT_EQ(jointBytes.size(), 24u);
  EXPECT_EQ(jointBytes[4 * 3], 3);
  EXPECT_EQ(jointBytes[4 * 5], 1);
  EXPECT_EQ(accessorOf(j, skinned["attributes"]["WEIGHTS_0"])["componentType"], 5126);
  EXPECT_EQ(accessorOf(j, skinned["attributes"]["POSITION"])["max"], Json({2.0, 2.0, 0.0}));

  const Json& line = primitive(j, 1, 0);
  EXPECT_EQ(line["mode"], 1);
  EXPECT_EQ(line["material"], 1);
  const Json& idx = accessorOf(j, line["indices"]);
  EXPECT_EQ(idx["componentType"], 5123);
  EXPECT_EQ(idx["count"], 4);
  EXPECT_EQ(readAccessor<uint16_t>(j, glb.bin, line["indices"]), (std::vector<uint16_t>{0, 1, 1, 2}));
  const Json& lineJoints = accessorOf(j, line["attributes"]["JOINTS_0"]);
  EXPECT_EQ(lineJoints["componentType"], 5123);
  EXPECT_EQ(readAccessor<uint16_t>(j, glb.bin, line["attributes"]["JOINTS_0"])[0], 300);
  ASSERT_EQ(line["targets"].size(), 1u);
  const Json& morph = accessorOf(j, line["targets"][0]["POSITION"]);
  EXPECT_EQ(morph["componentType"], 5126);
  EXPECT_EQ(morph["min"], Json({0.0, 0.0, -2.0}));
  EXPECT_EQ(morph["max"], Json({0.5, 0.0, 1.0}));
  EXPECT_EQ(j["meshes"][1]["weights"], Json({0.5}));
  EXPECT_EQ(j["meshes"][0]["name"], "grid");
  EXPECT_FALSE(j["meshes"][1].contains("name"));
}

TEST_F(WriterTest, Nodes) {
  const Json& n = glb.json["nodes"];
  ASSERT_EQ(n.size(), 7u);
  EXPECT_EQ(n[0], Json::parse(R"({"name":"root","children":[1,2,3,5,6],"translation":[1.0,2.0,3.0]})"));
  EXPECT_EQ(n[1]["matrix"], Json({2.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 5.0, 0.0, 0.0, 1.0}));
  EXPECT_FALSE(n[1].contains("translation"));
  EXPECT_EQ(n[2], Json::parse(R"({"camera":0,"mesh":1,"weights":[0.25]})"));
  EXPECT_EQ(n[3], Json::parse(R"({"name":"light","extensions":{"KHR_lights_punctual":{"light":0}},
                                  "extras":{"note":"keep"}})"));
  EXPECT_EQ(n[4]["rotation"], Json({0.0, 0.0, 0.7071068, 0.7071068}));
  EXPECT_EQ(n[5], Json::parse(R"({"children":[4],"scale":[2.0,2.0,2.0]})"));
  const Json& inst = n[6]["extensions"]["EXT_mesh_gpu_instancing"]["attributes"];
  const Json& translation = accessorOf(glb.json, inst["TRANSLATION"]);
  EXPECT_EQ(translation["count"], 3);
  EXPECT_EQ(translation["type"], "VEC3");
  EXPECT_FALSE(glb.json["bufferViews"][size_t(translation["bufferView"])].contains("target"));

  const Json& lights = glb.json["extensions"]["KHR_lights_punctual"]["lights"];
  EXPECT_EQ(lights, Json::parse(R"([{"type":"spot","color":[1.0,0.5,0.25],"intensity":2.0,"range":10.0,
                                     "spot":{"innerConeAngle":0.0,"outerConeAngle":0.7853982}}])"));
  EXPECT_EQ(glb.json["cameras"], Json::parse(R"([{"type":"perspective","perspective":{"yfov":0.8,"znear":0.1}}])"));
}

TEST_F(WriterTest, SkinAndAnimation) {
  const Json& j = glb.json;
  const Json& skin = j["skins"][0];
  EXPECT_EQ(skin["joints"], Json({4}));
  EXPECT_EQ(skin["skeleton"], 5);
  const Json& ibm = accessorOf(j, skin["inverseBindMatrices"]);
  EXPECT_EQ(ibm["type"], "MAT4");
  EXPECT_EQ(ibm["componentType"], 5126);
  EXPECT_EQ(ibm["count"], 1);
  EXPECT_FALSE(j["bufferViews"][size_t(ibm["bufferView"])].contains("target"));

  const Json& anim = j["animations"][0];
  EXPECT_EQ(anim["name"], "move");
  EXPECT_EQ(anim["channels"], Json::parse(R"([{"sampler":0,"target":{"node":4,"path":"translation"}},
                                              {"sampler":1,"target":{"node":4,"path":"rotation"}}])"));
  const Json& s0 = anim["samplers"][0];
  const Json& s1 = anim["samplers"][1];
  EXPECT_FALSE(s0.contains("interpolation"));
  EXPECT_EQ(s1["interpolation"], "STEP");
  EXPECT_EQ(s0["input"], s1["input"]);  // identical key times share one accessor
  const Json& input = accessorOf(j, s0["input"]);
  EXPECT_EQ(input["type"], "SCALAR");
  EXPECT_EQ(input["min"], Json({0.0}));
  EXPECT_EQ(input["max"], Json({2.0}));
  EXPECT_EQ(accessorOf(j, s0["output"])["type"], "VEC3");
  EXPECT_EQ(accessorOf(j, s1["output"])["type"], "VEC4");
  EXPECT_EQ(accessorOf(j, s1["output"])["count"], 3);
  EXPECT_FALSE(j["bufferViews"][size_t(input["bufferView"])].contains("target"));
}

TEST_F(WriterTest, MaterialsTexturesImages) {
  const Json& j = glb.json;
  EXPECT_EQ(j["materials"][0], Json::parse(R"({"name":"toon","pbrMetallicRoughness":{
      "baseColorFactor":[0.8,0.8,0.8,1.0],
      "baseColorTexture":{"index":0,"extensions":{"KHR_texture_transform":{"scale":[2,2]}}}},
      "alphaMode":"MASK","extensions":{"KHR_materials_emissive_strength":{"emissiveStrength":2}}})"));
  EXPECT_EQ(j["materials"][1], Json::parse(R"({"doubleSided":true,
      "extras":{"extensions":{"NOT_AN_EXTENSION":null}}})"));
  EXPECT_EQ(j["textures"], Json::parse(R"([{"sampler":0,"source":0}])"));
  EXPECT_EQ(j["samplers"], Json::parse(R"([{"magFilter":9729,"wrapS":33071}])"));
  const Json& image = j["images"][0];
  EXPECT_EQ(image["name"], "signature");
  EXPECT_EQ(image["mimeType"], "image/png");
  EXPECT_EQ(readView<uint8_t>(j, glb.bin, image["bufferView"]), scene.images[0].data);
  EXPECT_FALSE(j["bufferViews"][size_t(image["bufferView"])].contains("target"));
}

TEST_F(WriterTest, GltfMatchesGlb) {
  EncodedAsset gltf = encodeAsset(scene, OutputFormat::Gltf, "my scene+1.bin", options);
  const std::string text(gltf.document.begin(), gltf.document.end());
  EXPECT_EQ(text.rfind("{\n  \"asset\": {\n    \"version\": \"2.0\"", 0), 0u);
  Json j = Json::parse(text);
  EXPECT_EQ(j["buffers"][0]["uri"], "my%20scene%2B1.bin");
  EXPECT_EQ(j["buffers"][0]["byteLength"], gltf.bin.size());
  // Same content as the GLB: the bin is the unpadded BIN chunk.
  ASSERT_LE(gltf.bin.size(), glb.bin.size());
  EXPECT_TRUE(std::equal(gltf.bin.begin(), gltf.bin.end(), glb.bin.begin()));
  j["buffers"][0].erase("uri");
  EXPECT_EQ(j, glb.json);
}

TEST_F(WriterTest, Deterministic) {
  EXPECT_EQ(encodeAsset(scene, OutputFormat::Glb, "", options).document, encodedGlb.document);
  EncodedAsset a = encodeAsset(scene, OutputFormat::Gltf, "a.bin", options);
  EncodedAsset b = encodeAsset(scene, OutputFormat::Gltf, "a.bin", options);
  EXPECT_EQ(a.document, b.document);
  EXPECT_EQ(a.bin, b.bin);
  WriteOptions draco;
  draco.draco = true;
  EXPECT_EQ(encodeAsset(scene, OutputFormat::Glb, "", draco).document,
            encodeAsset(scene, OutputFormat::Glb, "", draco).document);
}

TEST(WriterErrors, BadInputThrowsWithPointer) {
  Scene s;
  Mesh m;
  Primitive p;
  p.attributes.push_back(makeAttribute("JOINTS_0", 4, {70000, 0, 0, 0}));
  m.primitives.push_back(p);
  s.meshes.push_back(m);
  try {
    encodeAsset(s, OutputFormat::Glb, "", {});
    FAIL() << "expected AssetError";
  } catch (const AssetError& e) {
    EXPECT_EQ(e.pointer(), "/meshes/0/primitives/0/attributes/JOINTS_0");
  }
  Scene img;
  img.images.emplace_back();
  img.images[0].data = {1, 2, 3};
  EXPECT_THROW(encodeAsset(img, OutputFormat::Glb, "", {}), AssetError);
  img.images[0].data.clear();
  img.images[0].uri = "tex.png";
  EXPECT_EQ(Json::parse(encodeAsset(img, OutputFormat::Gltf, "", {}).document)["images"],
            Json::parse(R"([{"uri":"tex.png"}])"));
}

// ---- file output -----------------------------------------------------------

class WriterFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / ("toonbake_writer_test_" + std::to_string(::getpid()) + "_" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(dir, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(dir, ec);
  }
  std::vector<std::string> listing(const fs::path& d) const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(d)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
  static std::vector<uint8_t> readFile(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
  }
  fs::path dir;
};

TEST_F(WriterFileTest, MissingDirectoryThrowsAndLeavesNothing) {
  const fs::path out = dir / "missing" / "out.glb";
  try {
    writeAsset(makeScene(), out, {});
    FAIL() << "expected AssetError";
  } catch (const AssetError& e) {
    EXPECT_EQ(e.file(), out.string());
    EXPECT_EQ(e.pointer(), "");
  }
  EXPECT_FALSE(fs::exists(dir / "missing"));
  EXPECT_TRUE(listing(dir).empty());
  EXPECT_THROW(writeAsset(makeScene(), dir / "missing" / "out.gltf", {}), AssetError);
  EXPECT_TRUE(listing(dir).empty());
}

TEST_F(WriterFileTest, ReadOnlyDirectoryLeavesNoFile) {
  const fs::path ro = dir / "ro";
  fs::create_directory(ro);
  fs::permissions(ro, fs::perms(0555), fs::perm_options::replace);
  {
    // Root (CAP_DAC_OVERRIDE) writes into read-only directories anyway.
    std::ofstream probe(ro / "probe");
    if (probe) {
      probe.close();
      fs::remove(ro / "probe");
      GTEST_SKIP() << "a 0555 directory is writable for this user (running as root?)";
    }
  }
  EXPECT_THROW(writeAsset(makeScene(), ro / "out.glb", {}), AssetError);
  EXPECT_THROW(writeAsset(makeScene(), ro / "out.gltf", {}), AssetError);
  EXPECT_TRUE(listing(ro).empty());
}

TEST_F(WriterFileTest, ReplacesExistingFileAndLeavesNoTemporaries) {
  const Scene s = makeScene();
  const fs::path out = dir / "out.glb";
  { std::ofstream(out) << "old content"; }
  fs::permissions(out, fs::perms(0640), fs::perm_options::replace);
  writeAsset(s, out, {});
  EXPECT_EQ(readFile(out), encodeAsset(s, OutputFormat::Glb, "", {}).document);
  EXPECT_EQ(listing(dir), std::vector<std::string>{"out.glb"});
  EXPECT_EQ(fs::status(out).permissions() & fs::perms::all, fs::perms(0640));  // mode kept

  const fs::path gltf = dir / "scene.gltf";
  writeAsset(s, gltf, {});
  const EncodedAsset expected = encodeAsset(s, OutputFormat::Gltf, "scene.bin", {});
  EXPECT_EQ(readFile(gltf), expected.document);
  EXPECT_EQ(readFile(dir / "scene.bin"), expected.bin);
  EXPECT_EQ(listing(dir), (std::vector<std::string>{"out.glb", "scene.bin", "scene.gltf"}));
}

// The files' SHA-256 (what the batch cache records) only when asked for:
// hashing is a fifth of a large bake's write.
TEST_F(WriterFileTest, HashesTheWrittenFilesOnlyWhenAsked) {
  const Scene s = makeScene();
  EXPECT_TRUE(writeAsset(s, dir / "plain.glb", {}).sha256.empty());
  WriteOptions hashed;
  hashed.hashFiles = true;
  const WrittenAsset glb = writeAsset(s, dir / "out.glb", hashed);
  EXPECT_EQ(glb.sha256, std::vector<std::string>{sha256Hex(readFile(dir / "out.glb"))});
  const WrittenAsset gltf = writeAsset(s, dir / "scene.gltf", hashed);
  EXPECT_EQ(gltf.sha256,
            (std::vector<std::string>{sha256Hex(readFile(dir / "scene.gltf")), sha256Hex(readFile(dir / "scene.bin"))}));
}

TEST_F(WriterFileTest, FailedRenameLeavesNothing) {
  // The target is a directory: the temporary file is written, the rename fails.
  fs::create_directory(dir / "scene.gltf");
  EXPECT_THROW(writeAsset(makeScene(), dir / "scene.gltf", {}), AssetError);
  EXPECT_EQ(listing(dir), std::vector<std::string>{"scene.gltf"});  // no scene.bin, no temporaries
  EXPECT_TRUE(fs::is_directory(dir / "scene.gltf"));

  const char data[] = "x";
  try {
    writeFileAtomically(dir / "scene.gltf", data, 1);
    FAIL() << "expected AssetError";
  } catch (const AssetError& e) {
    EXPECT_EQ(e.file(), (dir / "scene.gltf").string());
  }
  EXPECT_EQ(listing(dir), std::vector<std::string>{"scene.gltf"});
}

// The .bin's rename succeeds and the .gltf's then fails: the old pair must
// stay as it was (the old .bin put back), not an old .gltf beside a new .bin
// nor an old .gltf whose .bin is gone.
TEST_F(WriterFileTest, FailedGltfRenameAfterBinRenameKeepsTheOldPair) {
  const Scene s = makeScene();
  const fs::path gltf = dir / "scene.gltf";
  writeAsset(s, gltf, {});
  const std::vector<uint8_t> oldBin = readFile(dir / "scene.bin");
  // The .gltf becomes a directory holding the old document: its rename now fails.
  fs::remove(gltf);
  fs::create_directory(gltf);
  { std::ofstream(gltf / "kept") << "old"; }
  Scene other = makeScene();
  other.meshes[0].primitives[0].attributes[0].data[0] += 1;  // another .bin
  ASSERT_NE(encodeAsset(other, OutputFormat::Gltf, "scene.bin", {}).bin, oldBin);
  EXPECT_THROW(writeAsset(other, gltf, {}), AssetError);
  EXPECT_EQ(readFile(dir / "scene.bin"), oldBin);
  EXPECT_EQ(listing(dir), (std::vector<std::string>{"scene.bin", "scene.gltf"}));  // no temporaries, no kept link
  EXPECT_TRUE(fs::exists(gltf / "kept"));

  // Without an old .bin the new one is removed again.
  fs::remove(dir / "scene.bin");
  EXPECT_THROW(writeAsset(other, gltf, {}), AssetError);
  EXPECT_EQ(listing(dir), std::vector<std::string>{"scene.gltf"});
}

// A pair write killed between its two renames (kill -9 cannot be timed that
// finely in a test, so the files it leaves are laid out by hand, under the pid
// of a process that has exited): the next run's removeStaleTemporaries()
// completes the new pair. Killed before the first rename, the old pair stays.
TEST_F(WriterFileTest, PairKilledBetweenItsRenamesIsCompletedByTheNextRun) {
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) _exit(0);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  const std::string dead = std::to_string(child);

  const Scene s = makeScene();
  Scene other = makeScene();
  other.meshes[0].primitives[0].attributes[0].data[0] += 1;
  const EncodedAsset oldPair = encodeAsset(s, OutputFormat::Gltf, "scene.bin", {});
  const EncodedAsset newPair = encodeAsset(other, OutputFormat::Gltf, "scene.bin", {});
  ASSERT_NE(oldPair.bin, newPair.bin);
  auto put = [&](const std::string& name, const std::vector<uint8_t>& bytes) {
    std::ofstream(dir / name, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  };

  // Killed after the .bin's rename: new .bin, old .gltf, old .bin kept, new .gltf staged.
  put("scene.gltf", oldPair.document);
  put("scene.bin", newPair.bin);
  put(".scene.bin.tmp-" + dead + "-before", oldPair.bin);
  put(".scene.gltf.tmp-" + dead + "-Ab3dE9", newPair.document);
  put(".other.glb.tmp-" + dead + "-zzzzzz", {1, 2, 3});  // an unrelated dead temporary
  EXPECT_EQ(removeStaleTemporaries(dir), 2u);
  EXPECT_EQ(listing(dir), (std::vector<std::string>{"scene.bin", "scene.gltf"}));
  EXPECT_EQ(readFile(dir / "scene.gltf"), newPair.document);
  EXPECT_EQ(readFile(dir / "scene.bin"), newPair.bin);

  // Killed before it: both new files staged, the old pair untouched.
  put("scene.gltf", oldPair.document);
  put("scene.bin", oldPair.bin);
  put(".scene.bin.tmp-" + dead + "-before", oldPair.bin);
  put(".scene.bin.tmp-" + dead + "-Qw12er", newPair.bin);
  put(".scene.gltf.tmp-" + dead + "-Ab3dE9", newPair.document);
  EXPECT_EQ(removeStaleTemporaries(dir), 3u);
  EXPECT_EQ(listing(dir), (std::vector<std::string>{"scene.bin", "scene.gltf"}));
  EXPECT_EQ(readFile(dir / "scene.gltf"), oldPair.document);
  EXPECT_EQ(readFile(dir / "scene.bin"), oldPair.bin);

  // A live writer's temporaries (this process) are left alone.
  const std::string live = ".scene.gltf.tmp-" + std::to_string(::getpid()) + "-Zx9yW8";
  put(live, newPair.document);
  EXPECT_EQ(removeStaleTemporaries(dir), 0u);
  EXPECT_TRUE(fs::exists(dir / live));
}

// A killed writer not yet reaped by its parent (a zombie) is gone too: its
// temporary is removed. (A kill through timeout(1) leaves exactly that.)
TEST_F(WriterFileTest, ZombieWritersTemporariesAreStale) {
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) _exit(0);
  // Wait until it is a zombie, without reaping it.
  siginfo_t info{};
  ASSERT_EQ(waitid(P_PID, id_t(child), &info, WEXITED | WNOWAIT), 0);
  const std::string name = ".out.glb.tmp-" + std::to_string(child) + "-Xy12Zw";
  { std::ofstream(dir / name) << "partial"; }
  EXPECT_EQ(removeStaleTemporaries(dir), 1u);
  EXPECT_TRUE(listing(dir).empty());
  int status = 0;
  EXPECT_EQ(waitpid(child, &status, 0), child);
}

// ---- Draco -----------------------------------------------------------------

std::unique_ptr<draco::Mesh> decodeDraco(const Json& json, const std::vector<uint8_t>& bin, int view) {
  const std::vector<uint8_t> bytes = readView<uint8_t>(json, bin, view);
  draco::DecoderBuffer buffer;
  buffer.Init(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  draco::Decoder decoder;
  auto result = decoder.DecodeMeshFromBuffer(&buffer);
  if (!result.ok()) return nullptr;
  return std::move(result).value();
}

std::array<float, 3> decodedPosition(const draco::PointAttribute& a, uint32_t point) {
  std::array<float, 3> v{};
  a.ConvertValue<float>(a.mapped_index(draco::PointIndex(point)), 3, v.data());
  return v;
}

TEST(WriterDraco, CompressesTrianglesAndDecodesBack) {
  const Scene scene = makeScene();
  WriteOptions options;
  options.draco = true;
  Glb glb;
  parseGlb(encodeAsset(scene, OutputFormat::Glb, "", options).document, glb);
  const Json& j = glb.json;
  EXPECT_EQ(j["extensionsRequired"], Json({"KHR_draco_mesh_compression", "KHR_texture_transform"}));
  EXPECT_EQ(j["extensionsUsed"][0], "EXT_mesh_gpu_instancing");
  EXPECT_EQ(j["extensionsUsed"][1], "KHR_draco_mesh_compression");
  for (const Json& v : j["bufferViews"]) EXPECT_EQ(v.value("byteOffset", size_t(0)) % 4, 0u);

  // Lines with morph targets stay uncompressed.
  const Json& line = primitive(j, 1, 0);
  EXPECT_FALSE(line.contains("extensions"));
  EXPECT_TRUE(accessorOf(j, line["attributes"]["POSITION"]).contains("bufferView"));

  // Grid: indexed, 70000 points.
  const Json& grid = primitive(j, 0, 0);
  const Json& ext = grid["extensions"]["KHR_draco_mesh_compression"];
  ASSERT_TRUE(ext.is_object());
  EXPECT_EQ(ext["attributes"].size(), 3u);
  const Json& pos = accessorOf(j, grid["attributes"]["POSITION"]);
  const Json& idx = accessorOf(j, grid["indices"]);
  EXPECT_FALSE(pos.contains("bufferView"));
  EXPECT_FALSE(idx.contains("bufferView"));
  EXPECT_EQ(idx["componentType"], 5125);

  std::unique_ptr<draco::Mesh> mesh = decodeDraco(j, glb.bin, ext["bufferView"]);
  ASSERT_TRUE(mesh);
  EXPECT_EQ(mesh->num_points(), 70000u);
  EXPECT_EQ(pos["count"], mesh->num_points());
  EXPECT_EQ(accessorOf(j, grid["attributes"]["NORMAL"])["count"], mesh->num_points());
  EXPECT_EQ(accessorOf(j, grid["attributes"]["TEXCOORD_0"])["count"], mesh->num_points());
  EXPECT_EQ(mesh->num_faces(), size_t((kGridW - 1) * (kGridH - 1) * 2));
  EXPECT_EQ(idx["count"], mesh->num_faces() * 3);

  const int posId = mesh->GetAttributeIdByUniqueId(ext["attributes"]["POSITION"]);
  ASSERT_GE(posId, 0);
  const draco::PointAttribute& dpos = *mesh->attribute(posId);
  EXPECT_EQ(dpos.attribute_type(), draco::GeometryAttribute::POSITION);
  const int uvId = mesh->GetAttributeIdByUniqueId(ext["attributes"]["TEXCOORD_0"]);
  ASSERT_GE(uvId, 0);
  EXPECT_EQ(mesh->attribute(uvId)->num_components(), 2);

  // Every decoded point lies within quantization error of its grid vertex
  // (Draco reorders points, so find the vertex from x/y).
  const Attribute& srcPos = scene.meshes[0].primitives[0].attributes[0];
  const auto lo = positionMin(srcPos), hi = positionMax(srcPos);
  const float extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  const float tolerance = extent / 8192.0f;  // 2^-13 of the bbox extent
  std::vector<int> vertexOfPoint(mesh->num_points());
  std::vector<int> seen(size_t(kGridW * kGridH), 0);
  for (uint32_t p = 0; p < mesh->num_points(); ++p) {
    const auto v = decodedPosition(dpos, p);
    const int i = int(std::lround(v[0] / kStepX)), jj = int(std::lround(v[1] / kStepY));
    ASSERT_TRUE(i >= 0 && i < kGridW && jj >= 0 && jj < kGridH) << p;
    const float* expected = &srcPos.data[size_t(jj * kGridW + i) * 3];
    for (int c = 0; c < 3; ++c) ASSERT_NEAR(v[size_t(c)], expected[c], tolerance) << p << " " << c;
    vertexOfPoint[p] = jj * kGridW + i;
    seen[size_t(vertexOfPoint[p])]++;
  }
  EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int n) { return n == 1; }));
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(double(pos["min"][size_t(c)]), lo[size_t(c)], tolerance);
    EXPECT_NEAR(double(pos["max"][size_t(c)]), hi[size_t(c)], tolerance);
  }

  // The decoded faces are the source triangles (as vertex sets).
  std::set<std::array<uint32_t, 3>> triangles;
  const auto& srcIdx = scene.meshes[0].primitives[0].indices;
  for (size_t f = 0; f < srcIdx.size(); f += 3) {
    std::array<uint32_t, 3> t{srcIdx[f], srcIdx[f + 1], srcIdx[f + 2]};
    std::sort(t.begin(), t.end());
    triangles.insert(t);
  }
  size_t matched = 0;
  for (draco::FaceIndex f(0); f < mesh->num_faces(); ++f) {
    const auto& face = mesh->face(f);
    std::array<uint32_t, 3> t{};
    for (int k = 0; k < 3; ++k) t[size_t(k)] = uint32_t(vertexOfPoint[face[k].value()]);
    std::sort(t.begin(), t.end());
    matched += triangles.count(t);
  }
  EXPECT_EQ(matched, triangles.size());

  // Skinned primitive: not indexed in the source, compressed with its joints.
  const Json& skinned = primitive(j, 0, 1);
  const Json& sext = skinned["extensions"]["KHR_draco_mesh_compression"];
  ASSERT_TRUE(sext.is_object());
  std::unique_ptr<draco::Mesh> small = decodeDraco(j, glb.bin, sext["bufferView"]);
  ASSERT_TRUE(small);
  EXPECT_EQ(accessorOf(j, skinned["attributes"]["POSITION"])["count"], small->num_points());
  EXPECT_EQ(accessorOf(j, skinned["indices"])["count"], small->num_faces() * 3);
  EXPECT_EQ(accessorOf(j, skinned["indices"])["componentType"], 5123);
  EXPECT_EQ(small->num_faces(), 2u);
  const Json& joints = accessorOf(j, skinned["attributes"]["JOINTS_0"]);
  EXPECT_EQ(joints["componentType"], 5121);
  EXPECT_FALSE(joints.contains("bufferView"));
  const draco::PointAttribute& djoints =
      *small->attribute(small->GetAttributeIdByUniqueId(sext["attributes"]["JOINTS_0"]));
  EXPECT_EQ(djoints.attribute_type(), draco::GeometryAttribute::GENERIC);
  EXPECT_EQ(djoints.data_type(), draco::DT_UINT8);
  const draco::PointAttribute& spos =
      *small->attribute(small->GetAttributeIdByUniqueId(sext["attributes"]["POSITION"]));
  const Attribute& srcSkinPos = scene.meshes[0].primitives[1].attributes[0];
  const Attribute& srcJoints = scene.meshes[0].primitives[1].attributes[1];
  for (uint32_t p = 0; p < small->num_points(); ++p) {
    const auto v = decodedPosition(spos, p);
    size_t best = 0;
    float bestDistance = INFINITY;
    for (size_t s = 0; s < srcSkinPos.count(); ++s) {
      float d = 0;
      for (size_t c = 0; c < 3; ++c) d += std::fabs(v[c] - srcSkinPos.data[s * 3 + c]);
      if (d < bestDistance) bestDistance = d, best = s;
    }
    EXPECT_LT(bestDistance, 3 * 2.0f / 8192.0f);
    std::array<uint8_t, 4> jv{};
    djoints.GetMappedValue(draco::PointIndex(p), jv.data());
    EXPECT_EQ(float(jv[0]), srcJoints.data[best * 4]) << p;
  }
}

}  // namespace
}  // namespace toonbake

namespace toonbake {
namespace {

// Draco holds 1..4 components per attribute: a primitive with a MAT4-shaped
// custom attribute stays uncompressed while the others are compressed.
TEST(WriterDraco, MatrixShapedCustomAttributeKeepsThatPrimitiveUncompressed) {
  Scene s;
  Mesh mesh;
  mesh.primitives.push_back(makeGridPrimitive());
  Primitive withMatrix = makeGridPrimitive();
  withMatrix.attributes.push_back(makeAttribute("_FRAME", 16, std::vector<float>(withMatrix.vertexCount() * 16, 0.5f)));
  mesh.primitives.push_back(withMatrix);
  s.meshes.push_back(mesh);
  WriteOptions options;
  options.draco = true;
  Glb glb;
  parseGlb(encodeAsset(s, OutputFormat::Glb, "", options).document, glb);
  const Json& prims = glb.json["meshes"][0]["primitives"];
  EXPECT_TRUE(prims[0]["extensions"].contains("KHR_draco_mesh_compression"));
  EXPECT_FALSE(prims[1].contains("extensions"));
  EXPECT_EQ(glb.json["accessors"][prims[1]["attributes"]["_FRAME"].get<size_t>()]["type"], "MAT4");
}

}  // namespace
}  // namespace toonbake
