// The streams pass (bake/drop_unread_streams.h): what nothing reads goes, what
// something may read stays, each with its reason.
#include <gtest/gtest.h>

#include "bake/drop_unread_streams.h"

namespace toonbake {
namespace {

Primitive primitiveWith(std::initializer_list<const char*> semantics, int material) {
  Primitive p;
  p.material = material;
  for (const char* s : semantics) {
    const int c = std::string(s) == "TANGENT" || std::string(s) == "COLOR_0" ? 4 : std::string(s).rfind("TEXCOORD", 0) == 0 ? 2 : 3;
    p.attributes.push_back({s, c, std::vector<float>(size_t(c) * 3, 1.0f)});
  }
  return p;
}

std::vector<std::string> semanticsOf(const Primitive& p) {
  std::vector<std::string> out;
  for (const Attribute& a : p.attributes) out.push_back(a.semantic);
  return out;
}

Scene sceneWith(std::vector<Material> materials, std::vector<Primitive> primitives) {
  Scene s;
  s.materials = std::move(materials);
  Mesh m;
  m.primitives = std::move(primitives);
  s.meshes.push_back(std::move(m));
  return s;
}

TEST(DropUnreadStreams, TexcoordsTangentsAndWhiteColoursNothingReadsAreDropped) {
  Material plain;  // no texture at all
  Material textured;
  textured.baseColorTexture.texture = 0;
  textured.normalTexture.texture = 0;
  textured.normalTexture.texCoord = 1;
  Material toonShade;  // a texture only inside an extension, on set 2 via KHR_texture_transform
  toonShade.extensions = Json::parse(
      R"({"TOONBAKE_materials_toon":{"shadeTexture":{"index":0,"extensions":{"KHR_texture_transform":{"texCoord":2}}}}})");
  Scene s = sceneWith({plain, textured, toonShade},
                      {primitiveWith({"POSITION", "NORMAL", "TEXCOORD_0", "TANGENT", "COLOR_0"}, 0),
                       primitiveWith({"POSITION", "TEXCOORD_0", "TEXCOORD_1", "TEXCOORD_2", "TANGENT"}, 1),
                       primitiveWith({"POSITION", "TEXCOORD_0", "TEXCOORD_2", "TANGENT"}, 2)});
  s.meshes[0].primitives[0].find("COLOR_0")->data[5] = 0.5f;  // not all white: kept
  const Json report = dropUnreadStreams(s, {});
  EXPECT_EQ(semanticsOf(s.meshes[0].primitives[0]), (std::vector<std::string>{"POSITION", "NORMAL", "COLOR_0"}));
  EXPECT_EQ(semanticsOf(s.meshes[0].primitives[1]),
            (std::vector<std::string>{"POSITION", "TEXCOORD_0", "TEXCOORD_1", "TANGENT"}));
  // Set 2 through the override, set 0 for readers without KHR_texture_transform.
  EXPECT_EQ(semanticsOf(s.meshes[0].primitives[2]),
            (std::vector<std::string>{"POSITION", "TEXCOORD_0", "TEXCOORD_2"}));
  size_t bytes = 0;
  for (const Json& d : report["dropped"]) bytes += d["bytes"].get<size_t>();
  // TEXCOORD_0 and TEXCOORD_2 (3 vertices x 2 floats), TANGENT x2 (3 x 4 floats).
  EXPECT_EQ(bytes, 2u * 24 + 2u * 48);
  EXPECT_EQ(report["bytesDropped"], bytes);

  // Anisotropy reads the tangent without any texture; a texture-transform
  // override keeps its base set too (readers without the extension use it).
  Material anisotropic;
  anisotropic.extensions = Json::parse(R"({"KHR_materials_anisotropy":{"anisotropyStrength":0.5}})");
  Material overridden;
  overridden.baseColorTexture.texture = 0;
  overridden.baseColorTexture.extensions = Json::parse(R"({"KHR_texture_transform":{"texCoord":1}})");
  Scene kept = sceneWith({anisotropic, overridden}, {primitiveWith({"POSITION", "TANGENT"}, 0),
                                                     primitiveWith({"POSITION", "TEXCOORD_0", "TEXCOORD_1"}, 1)});
  dropUnreadStreams(kept, {});
  EXPECT_EQ(kept.meshes[0].primitives[0].attributes.size(), 2u);
  EXPECT_EQ(kept.meshes[0].primitives[1].attributes.size(), 3u);

  Scene white = sceneWith({plain}, {primitiveWith({"POSITION", "COLOR_0"}, 0)});
  dropUnreadStreams(white, {});
  EXPECT_EQ(semanticsOf(white.meshes[0].primitives[0]), (std::vector<std::string>{"POSITION"}));
}

// Known reader defect (docs/readers.md): three-vrm's MToon with a normal map
// does not link when TANGENT is there. The workaround drops it for MToon
// materials only; a PBR material with the same normal map keeps it.
TEST(DropUnreadStreams, TangentGoesWhereMToonHasANormalMapAsAReaderWorkaround) {
  Material mtoon;
  mtoon.normalTexture.texture = 0;
  mtoon.extensions = Json::parse(R"({"VRMC_materials_mtoon":{"specVersion":"1.0"}})");
  Material pbr;
  pbr.normalTexture.texture = 0;
  Scene s = sceneWith({mtoon, pbr}, {primitiveWith({"POSITION", "NORMAL", "TEXCOORD_0", "TANGENT"}, 0),
                                     primitiveWith({"POSITION", "NORMAL", "TEXCOORD_0", "TANGENT"}, 1)});
  Scene off = s;
  const Json report = dropUnreadStreams(s, {});
  EXPECT_EQ(semanticsOf(s.meshes[0].primitives[0]), (std::vector<std::string>{"POSITION", "NORMAL", "TEXCOORD_0"}));
  EXPECT_EQ(semanticsOf(s.meshes[0].primitives[1]),
            (std::vector<std::string>{"POSITION", "NORMAL", "TEXCOORD_0", "TANGENT"}));
  EXPECT_EQ(report["dropped"][0]["reason"], kMToonTangentDefect);
  DropStreamOptions noWorkarounds;
  noWorkarounds.readerWorkarounds = false;
  dropUnreadStreams(off, noWorkarounds);
  EXPECT_EQ(off.meshes[0].primitives[0].attributes.size(), 4u);
}

TEST(DropUnreadStreams, KeepsWhatAReaderOutsideTheMaterialMayUse) {
  Material plain;
  auto run = [&](auto&& change, const DropStreamOptions& o = {}) {
    Scene s = sceneWith({plain}, {primitiveWith({"POSITION", "TEXCOORD_0", "TANGENT"}, 0)});
    change(s);
    const Json report = dropUnreadStreams(s, o);
    EXPECT_EQ(s.meshes[0].primitives[0].attributes.size(), 3u) << report.dump();
    return report;
  };
  DropStreamOptions tangentOutlines;
  tangentOutlines.tangentOutlineNormals = true;
  EXPECT_EQ(run([](Scene&) {}, tangentOutlines)["kept"]["tangent-space outline normals"], 2);
  run([](Scene& s) { s.extensions = Json::parse(R"({"VRM":{"materialProperties":[]}})"); });
  run([](Scene& s) {
    s.meshes[0].primitives[0].extensions = Json::parse(R"({"KHR_materials_variants":{"mappings":[]}})");
  });
  run([](Scene& s) {
    s.meshes[0].primitives[0].targets.push_back(
        {{{"TEXCOORD_0", 2, std::vector<float>(6, 0.0f)}, {"TANGENT", 3, std::vector<float>(9, 0.0f)}}});
  });
}

}  // namespace
}  // namespace toonbake
