// The toon material pass (material/): PBR conversion rules with exact values,
// MToon 1.0 and VRM 0.x inputs against their source fields, config errors,
// image validation / dedup / resize, and the CLI's exit code for a bad config.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>

#include "material/image_codec.h"
#include "material/jpeg_decodes.h"
#include "material/toon_materials.h"
#include "scene/loader.h"
#include "scene/writer.h"
#include "tests/test_util.h"

namespace toonbake {
namespace {

namespace fs = std::filesystem;

fs::path asset(const std::string& rel) { return test::assetsDir() / rel; }

#define REQUIRE_ASSETS() \
  if (test::assetsDir().empty()) GTEST_SKIP() << "../shared/assets is absent"

// ---- PBR rules, table-driven -------------------------------------------------

struct PbrCase {
  const char* name;
  std::array<float, 4> base;
  float metallic, roughness;
  std::array<float, 3> shade;  // base * (0.6, 0.55, 0.75)
  float rimPower, rimStrength;
  std::array<float, 3> rimColor;
};

TEST(ToonPbrRules, ShadeAndRimFromBaseMetallicRoughness) {
  const PbrCase cases[] = {
      {"white dielectric, roughness 0", {1, 1, 1, 1}, 0, 0, {0.6f, 0.55f, 0.75f}, 8, 0.25f, {1, 1, 1}},
      {"white dielectric, roughness 1", {1, 1, 1, 1}, 0, 1, {0.6f, 0.55f, 0.75f}, 2, 0, {1, 1, 1}},
      {"black metal, roughness 1", {0, 0, 0, 1}, 1, 1, {0, 0, 0}, 2, 0.25f, {0, 0, 0}},
      {"black metal, roughness 0", {0, 0, 0, 1}, 1, 0, {0, 0, 0}, 8, 0.5f, {0, 0, 0}},
      {"orange half metal", {0.8f, 0.4f, 0.2f, 1}, 0.5f, 0.5f, {0.48f, 0.22f, 0.15f}, 5, 0.25f, {0.9f, 0.7f, 0.6f}},
      {"alpha 0 keeps alpha", {1, 0.5f, 0, 0}, 0, 0.5f, {0.6f, 0.275f, 0}, 5, 0.125f, {1, 1, 1}},
  };
  for (const PbrCase& c : cases) {
    SCOPED_TRACE(c.name);
    Material m;
    m.baseColorFactor = c.base;
    m.metallicFactor = c.metallic;
    m.roughnessFactor = c.roughness;
    const ToonMaterial t = toonFromPbr(m, {});
    EXPECT_EQ(t.source, "pbr");
    EXPECT_FALSE(t.unlit);
    EXPECT_EQ(t.baseColorFactor, c.base);
    for (size_t i = 0; i < 3; ++i) {
      EXPECT_FLOAT_EQ(t.shadeColorFactor[i], c.shade[i]);
      EXPECT_FLOAT_EQ(t.rimColor[i], c.rimColor[i]);
    }
    EXPECT_FLOAT_EQ(t.rimPower, c.rimPower);
    EXPECT_FLOAT_EQ(t.rimStrength, c.rimStrength);
    EXPECT_EQ(t.bands, 3);
    EXPECT_FLOAT_EQ(t.bandSoftness, 0);
    EXPECT_FLOAT_EQ(t.ambientFloor, 0.1f);
    EXPECT_EQ(t.outlineMode, OutlineMode::Screen);
    EXPECT_FLOAT_EQ(t.shadingToony, 5.0f / 6.0f);
    EXPECT_FLOAT_EQ(t.shadingShift, -0.5f);
  }
}

TEST(ToonPbrRules, EmissiveUnlitOcclusionAlphaAndTextures) {
  Material m;
  m.emissiveFactor = {1, 0.5f, 0.25f};
  m.extensions = Json::parse(R"({"KHR_materials_emissive_strength":{"emissiveStrength":7.5}})");
  m.emissiveTexture.texture = 2;
  m.baseColorTexture.texture = 1;
  m.baseColorTexture.texCoord = 1;
  m.baseColorTexture.extensions = Json::parse(R"({"KHR_texture_transform":{"offset":[0.5,0],"scale":[2,2]}})");
  m.occlusionTexture.texture = 3;
  m.occlusionTexture.scale = 0.7f;
  m.alphaMode = AlphaMode::Mask;
  m.alphaCutoff = 0.25f;
  m.doubleSided = true;
  const ToonMaterial t = toonFromPbr(m, {});
  EXPECT_EQ(t.emissiveFactor, (std::array<float, 3>{1, 0.5f, 0.25f}));
  EXPECT_FLOAT_EQ(t.emissiveStrength, 7.5f);
  EXPECT_EQ(t.emissiveTexture.texture, 2);
  EXPECT_EQ(t.shadeTexture.texture, 1);
  EXPECT_EQ(t.shadeOcclusionTexture.texture, 3);
  EXPECT_EQ(t.alphaMode, AlphaMode::Mask);
  const Json j = toonToJson(t);
  EXPECT_EQ(j["emissiveStrength"], 7.5);
  EXPECT_EQ(j["shadeOcclusionTexture"], Json::parse(R"({"index":3,"texCoord":0,"strength":0.7})"));
  // Texture transforms are kept on every copy of the texture reference.
  EXPECT_EQ(j["baseColorTexture"].dump(),
            R"({"index":1,"texCoord":1,"extensions":{"KHR_texture_transform":{"offset":[0.5,0],"scale":[2,2]}}})");
  EXPECT_EQ(j["shadeTexture"], j["baseColorTexture"]);
  EXPECT_EQ(j["alphaMode"], "MASK");
  EXPECT_EQ(j["alphaCutoff"], 0.25);
  EXPECT_EQ(j["doubleSided"], true);
  EXPECT_EQ(j["key"].get<std::string>().size(), 16u);

  Material u;
  u.baseColorFactor = {0.2f, 0.4f, 0.6f, 1};
  u.extensions = Json::parse(R"({"KHR_materials_unlit":{}})");
  const ToonMaterial ut = toonFromPbr(u, {});
  EXPECT_EQ(ut.source, "unlit");
  EXPECT_TRUE(ut.unlit);
  EXPECT_FLOAT_EQ(ut.rimStrength, 0);
  EXPECT_EQ(toonToJson(ut)["shading"], "unlit");
  EXPECT_EQ(mtoon1FromToon(ut)["shadingToonyFactor"], 1.0);
  EXPECT_EQ(mtoon1FromToon(ut)["shadeColorFactor"], Json::parse("[0.2,0.4,0.6]"));
}

TEST(ToonPbrRules, BandsMapToMToonToonyAndShift) {
  ToonMaterial t;
  struct Case {
    int bands;
    float softness, shift;
    float toony, mshift;
  } cases[] = {
      {3, 0, 0, 5.0f / 6.0f, -0.5f},
      {2, 0, 0, 1.0f, -0.5f},
      {4, 0.5f, 0, 0.6875f, -0.5f},
      {3, 0, 0.2f, 5.0f / 6.0f, -0.3f},
  };
  for (const Case& c : cases) {
    t.bands = c.bands;
    t.bandSoftness = c.softness;
    t.bandShift = c.shift;
    deriveMToonShading(t);
    EXPECT_FLOAT_EQ(t.shadingToony, c.toony) << c.bands;
    EXPECT_NEAR(t.shadingShift, c.mshift, 1e-6) << c.bands;
  }
  // The ambient floor folds into MToon's shade colour: mix(shade, base, 0.1).
  Material white;
  const Json mt = mtoon1FromToon(toonFromPbr(white, {}));
  EXPECT_NEAR(mt["shadeColorFactor"][0].get<double>(), 0.64, 1e-6);
  EXPECT_NEAR(mt["shadeColorFactor"][1].get<double>(), 0.595, 1e-6);
  EXPECT_NEAR(mt["shadeColorFactor"][2].get<double>(), 0.775, 1e-6);
  // A PBR source gets our screen-space outline; MToon has no such thing (its
  // outlines are hulls), so MToon readers get none rather than a hull on every mesh.
  EXPECT_EQ(mt["outlineWidthMode"], "none");
  EXPECT_EQ(mt["parametricRimFresnelPowerFactor"], 2.0);  // roughness 1
}

// ---- MToon inputs ------------------------------------------------------------

const Material* findMaterial(const Scene& s, const std::string& name) {
  for (const Material& m : s.materials)
    if (m.name == name) return &m;
  return nullptr;
}

// Every field the source VRMC_materials_mtoon sets comes out with the same value.
void expectMToonFieldsKept(const Json& source, const Json& out) {
  for (auto it = source.begin(); it != source.end(); ++it) {
    if (it.key() == "specVersion") continue;
    ASSERT_TRUE(out.contains(it.key())) << it.key();
    if (it.value().is_number()) EXPECT_NEAR(out[it.key()].get<double>(), it.value().get<double>(), 1e-6) << it.key();
    else if (it.value().is_array())
      for (size_t i = 0; i < it.value().size(); ++i)
        EXPECT_NEAR(out[it.key()][i].get<double>(), it.value()[i].get<double>(), 1e-6) << it.key();
    else if (it.value().is_object() && it.value().contains("index")) {  // textureInfo: texCoord defaults to 0
      EXPECT_EQ(out[it.key()]["index"], it.value()["index"]) << it.key();
      EXPECT_EQ(out[it.key()].value("texCoord", 0), it.value().value("texCoord", 0)) << it.key();
    } else EXPECT_EQ(out[it.key()], it.value()) << it.key();
  }
}

TEST(ToonMToon, ThreeVrmCubeKeepsEveryField) {
  REQUIRE_ASSETS();
  Scene s = loadAsset(asset("three-vrm/packages/three-vrm-materials-mtoon/examples/models/cube.gltf"));
  const Json source = s.materials[0].extensions[kMToonExtension];
  convertMaterialsToToon(s, {});
  const Json& toon = s.materials[0].extensions[kToonExtension];
  EXPECT_EQ(toon["source"], "mtoon1");
  EXPECT_EQ(toon["shadeColorFactor"], Json::parse("[0.9,0.5,0.4]"));
  EXPECT_EQ(toon["shadeTexture"]["index"], 2);
  EXPECT_EQ(toon["shadingToony"], 0.5);
  EXPECT_EQ(toon["shadingShift"], 0.0);
  EXPECT_EQ(toon["ambientFloor"], 0.0);
  EXPECT_EQ(toon["bands"], 2);
  EXPECT_EQ(toon["bandShift"], 0.5);
  EXPECT_EQ(toon["bandSoftness"], 1.0);
  EXPECT_EQ(toon["rim"]["power"], 5.0);
  EXPECT_EQ(toon["rim"]["lightingMix"], 0.0);
  EXPECT_EQ(toon["rim"]["color"], Json::parse("[0,0,0]"));
  EXPECT_EQ(toon["outline"]["mode"], "hull");
  EXPECT_EQ(toon["outline"]["width"], 0.02);
  EXPECT_EQ(toon["outline"]["color"], Json::parse("[1,0.5,0]"));
  EXPECT_EQ(toon["outline"]["lightingMix"], 0.0);
  EXPECT_EQ(toon["outline"]["widthTexture"]["index"], 1);
  expectMToonFieldsKept(source, s.materials[0].extensions[kMToonExtension]);
}

TEST(ToonMToon, UvAnimationSampleUsesReadmeDefaults) {
  REQUIRE_ASSETS();
  Scene s =
      loadAsset(asset("vrm-specification/samples/VRMC_materials_mtoon_UV_Animation_Test/vrm/"
                      "VRMC_materials_mtoon_UV_Animation_Test.vrm"));
  std::vector<Json> sources;
  for (const Material& m : s.materials) sources.push_back(m.extensions[kMToonExtension]);
  convertMaterialsToToon(s, {});
  ASSERT_EQ(s.materials.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    const Json& toon = s.materials[i].extensions[kToonExtension];
    EXPECT_EQ(toon["source"], "mtoon1");
    EXPECT_EQ(toon["shadeColorFactor"], Json::parse("[1,1,1]"));
    // Absent in the source: the MToon 1.0 README defaults (not the schema's).
    EXPECT_EQ(toon["shadingToony"], 0.9);
    EXPECT_EQ(toon["rim"]["power"], 5.0);
    EXPECT_EQ(toon["rim"]["lightingMix"], 1.0);
    EXPECT_EQ(toon["outline"]["mode"], "none");
    expectMToonFieldsKept(sources[i], s.materials[i].extensions[kMToonExtension]);
  }
  EXPECT_EQ(s.materials[0].extensions[kMToonExtension]["uvAnimationScrollXSpeedFactor"], 1);
  EXPECT_EQ(s.materials[2].extensions[kMToonExtension]["uvAnimationRotationSpeedFactor"], 1);
}

TEST(ToonMToon, VrmAddonMultiUvVrm1KeepsEveryField) {
  REQUIRE_ASSETS();
  Scene s = loadAsset(asset("vrm-addon-for-blender/tests/resources/vrm/5.2/out/blend/multi_uv_vrm1.vrm"));
  const Json source = s.materials[0].extensions[kMToonExtension];
  convertMaterialsToToon(s, {});
  EXPECT_EQ(s.materials[0].extensions[kToonExtension]["source"], "mtoon1");
  expectMToonFieldsKept(source, s.materials[0].extensions[kMToonExtension]);
}

// VRM 0.x: colours are sRGB-encoded; shading migrates as UniVRM does.
void expectVrm0(const Json& props, const Json& toon) {
  const Json& f = props["floatProperties"];
  const Json& v = props["vectorProperties"];
  for (size_t c = 0; c < 3; ++c) {
    EXPECT_NEAR(toon["shadeColorFactor"][c].get<double>(), srgbToLinear(v["_ShadeColor"][c].get<float>()), 1e-6);
    EXPECT_NEAR(toon["rim"]["color"][c].get<double>(), srgbToLinear(v["_RimColor"][c].get<float>()), 1e-6);
    EXPECT_NEAR(toon["outline"]["color"][c].get<double>(), srgbToLinear(v["_OutlineColor"][c].get<float>()), 1e-6);
  }
  const double toony0 = f["_ShadeToony"].get<double>(), shift0 = f["_ShadeShift"].get<double>();
  const double lo = shift0, hi = 1 + (shift0 - 1) * toony0;
  EXPECT_NEAR(toon["shadingToony"].get<double>(), std::clamp((2 - (hi - lo)) / 2, 0.0, 1.0), 1e-6);
  EXPECT_NEAR(toon["shadingShift"].get<double>(), std::clamp(-(hi + lo) / 2, -1.0, 1.0), 1e-6);
  EXPECT_NEAR(toon["rim"]["power"].get<double>(), f["_RimFresnelPower"].get<double>(), 1e-6);
  EXPECT_NEAR(toon["rim"]["lift"].get<double>(), f["_RimLift"].get<double>(), 1e-6);
  const int mode = f["_OutlineWidthMode"].get<int>();
  // Modes 1 (world) and 2 (screen coordinates) are both inverted hulls in
  // MToon; 2 measures the width in screen height.
  EXPECT_EQ(toon["outline"]["mode"], mode == 1 || mode == 2 ? "hull" : "none");
  EXPECT_EQ(toon["outline"].value("widthSpace", "world"), mode == 2 ? "screen" : "world");
  EXPECT_NEAR(toon["outline"]["width"].get<double>(), f["_OutlineWidth"].get<double>() * 0.01, 1e-6);
}

TEST(ToonMToon, Vrm0InputsMatchTheirMaterialProperties) {
  REQUIRE_ASSETS();
  const char* files[] = {"godot-vrm/vrm_samples/Godette_vrm_v4.vrm",
                         "vrm-addon-for-blender/tests/resources/vrm/5.2/out/blend/mtoon1_vrm0_gamma.vrm",
                         "vrm-addon-for-blender/tests/resources/vrm/5.2/out/blend/mtoon1_2_20_61_vrm0.vrm",
                         "vrm-addon-for-blender/tests/resources/vrm/5.2/out/blend/material.vrm"};
  for (const char* file : files) {
    SCOPED_TRACE(file);
    Scene s = loadAsset(asset(file));
    const Json props = s.extensions["VRM"]["materialProperties"];
    const size_t count = s.materials.size();
    convertMaterialsToToon(s, {});
    ASSERT_EQ(s.materials.size(), count);  // VRM files are never deduplicated
    int mtoon = 0;
    for (size_t i = 0; i < count; ++i) {
      const Json& toon = s.materials[i].extensions[kToonExtension];
      if (props[i]["shader"] == "VRM/MToon") {
        ++mtoon;
        EXPECT_EQ(toon["source"], "vrm0");
        expectVrm0(props[i], toon);
      } else {
        EXPECT_NE(toon["source"], "vrm0");
      }
    }
    EXPECT_GT(mtoon, 0);
  }
  // Godette's face, by hand: _ShadeToony 0.8, _ShadeShift -0.45 → range
  // [-0.45, -0.16]: toony 0.855, shift 0.305; screen-coordinates outline 0.25 % → 0.0025.
  Scene g = loadAsset(asset("godot-vrm/vrm_samples/Godette_vrm_v4.vrm"));
  convertMaterialsToToon(g, {});
  const Json& face = findMaterial(g, "Face")->extensions[kToonExtension];
  EXPECT_NEAR(face["shadingToony"].get<double>(), 0.855, 1e-6);
  EXPECT_NEAR(face["shadingShift"].get<double>(), 0.305, 1e-6);
  EXPECT_EQ(face["outline"]["mode"], "hull");  // screen coordinates: a hull measured in screen height
  EXPECT_EQ(face["outline"]["widthSpace"], "screen");
  EXPECT_NEAR(face["outline"]["width"].get<double>(), 0.0025, 1e-7);
  EXPECT_NEAR(face["outline"]["lightingMix"].get<double>(), 0.925, 1e-6);
  EXPECT_EQ(findMaterial(g, "GodotLogo")->extensions[kToonExtension]["source"], "unlit");
  EXPECT_EQ(findMaterial(g, "Backpack")->extensions[kToonExtension]["source"], "pbr");
}

// ---- Config --------------------------------------------------------------------

std::string configError(const std::string& text) {
  try {
    parseToonConfigText(text, "toon.json");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(ToonConfig, ErrorsNameFileKeyPathAndExpectation) {
  EXPECT_EQ(configError(R"({"defaults":{"bandz":3}})"),
            "toon.json: /defaults/bandz: unknown key (known: bands, bandSoftness, bandShift, ambientFloor, shadeColor, "
            "shadeTint, rim, outline)");
  EXPECT_EQ(configError(R"({"defaults":{"bands":"3"}})"),
            "toon.json: /defaults/bands: expected an integer in [2, 16], got a string");
  EXPECT_EQ(configError(R"({"defaults":{"bands":40}})"),
            "toon.json: /defaults/bands: expected an integer in [2, 16], got 40");
  EXPECT_EQ(configError(R"({"materials":[{"match":"*"},{"match":"Glass*","outline":{"mode":"thick"}}]})"),
            R"(toon.json: /materials/1/outline/mode: expected one of "none", "screen", "hull", got "thick")");
  EXPECT_EQ(configError(R"({"materials":[{"match":"A","rim":{"color":[1,1]}}]})"),
            "toon.json: /materials/0/rim/color: expected an array of 3 numbers in [0, 1], got an array of 2");
  EXPECT_EQ(configError(R"({"materials":[{"match":"A","rim":{"color":[1,2,0]}}]})"),
            "toon.json: /materials/0/rim/color/1: expected a number in [0, 1], got 2");
  EXPECT_EQ(configError(R"({"materials":[{"bands":3}]})"),
            "toon.json: /materials/0: missing key \"match\" (a glob over material names)");
  EXPECT_EQ(configError(R"({"materials":{}})"), "toon.json: /materials: expected an array, got an object");
  EXPECT_EQ(configError(R"({"outline":{}})"), "toon.json: /outline: unknown key (known: defaults, materials)");
  EXPECT_EQ(configError(R"([1])"), "toon.json: expected an object, got an array");
  // A number beyond double's range is nlohmann's out_of_range, not a parse_error (found by fuzz_toon_config).
  EXPECT_EQ(configError(R"({"defaults":{"bandShift":1e999}})").rfind("toon.json: not valid JSON: ", 0), 0u);
  EXPECT_EQ(configError(R"({"defaults":{"ambientFloor":0.5,"bandSoftness":0.25}})"), "(no error)");
}

TEST(ToonConfig, DefaultsAndGlobRulesApplyInOrder) {
  EXPECT_TRUE(globMatch("Glass*", "GlassPlasticMat"));
  EXPECT_TRUE(globMatch("*Mat", "GlassPlasticMat"));
  EXPECT_TRUE(globMatch("?ace", "Face"));
  EXPECT_TRUE(globMatch("[FB]*", "Body"));
  EXPECT_FALSE(globMatch("[!FB]*", "Body"));
  EXPECT_FALSE(globMatch("Glass", "GlassPlasticMat"));
  const ToonOptions o =
      parseToonConfigText(R"({"defaults":{"bands":4,"ambientFloor":0.2,"outline":{"mode":"hull","width":0.01}},
    "materials":[{"match":"Metal*","rim":{"strength":1,"color":[1,0.5,0]}},{"match":"*Parts*","bands":2,"shadeColor":[0.1,0.2,0.3]}]})",
                          "toon.json");
  Scene s;
  s.materials.resize(3);
  s.materials[0].name = "MetalPartsMat";
  s.materials[1].name = "LeatherPartsMat";
  s.materials[2].name = "Lenses";
  s.materials[2].baseColorFactor = {0.5f, 0.5f, 0.5f, 1};
  const Json details = convertMaterialsToToon(s, o);
  EXPECT_EQ(details["deduplicated"], 0);
  const Json& metal = s.materials[0].extensions[kToonExtension];
  EXPECT_EQ(metal["bands"], 2);
  EXPECT_EQ(metal["ambientFloor"], 0.2);
  EXPECT_EQ(metal["rim"]["strength"], 1.0);
  EXPECT_EQ(metal["rim"]["color"], Json::parse("[1,0.5,0]"));
  EXPECT_EQ(metal["shadeColorFactor"], Json::parse("[0.1,0.2,0.3]"));
  EXPECT_EQ(metal["outline"]["mode"], "hull");
  EXPECT_EQ(metal["outline"]["width"], 0.01);
  EXPECT_EQ(metal["shadingToony"], 1.0);  // 2 bands: one hard step
  EXPECT_EQ(details["perMaterial"][0]["rules"], Json::parse(R"(["Metal*","*Parts*"])"));
  const Json& lenses = s.materials[2].extensions[kToonExtension];
  EXPECT_EQ(lenses["bands"], 4);
  EXPECT_EQ(lenses["shadeColorFactor"], Json::parse("[0.3,0.275,0.375]"));
}

TEST(ToonConfig, CliExitsTwoNamingTheKey) {
  REQUIRE_ASSETS();
  const fs::path dir = test::freshDir("toon_cli");
  test::writeText(dir / "toon.json", R"({"materials":[{"match":"*","outline":{"width":"wide"}}]})");
  std::string out;
  const std::string cmd = std::string(TOONBAKE_CLI) + " bake '" + asset("bevy/assets/models/cube/cube.gltf").string() +
                          "' -o '" + (dir / "out.glb").string() + "' --config '" + (dir / "toon.json").string() + "'";
  EXPECT_EQ(test::runCommand(cmd, &out), 2);
  EXPECT_EQ(out, "toonbake: error: toon.json: /materials/0/outline/width: expected a number in [0, 1], got a string\n");
  EXPECT_FALSE(fs::exists(dir / "out.glb"));
  test::writeText(dir / "toon.json", R"({"materials":[{"match":"*","bands":3}]})");
  EXPECT_EQ(test::runCommand(cmd + " -q", &out), 0) << out;
}

// ---- Dedup and textures ------------------------------------------------------

TEST(ToonDedup, EqualAfterConversionBecomesOneAndPrimitivesFollow) {
  Scene s;
  s.materials.resize(3);
  s.materials[0].name = "a";
  s.materials[1].name = "b";  // same values as "a"
  s.materials[2].name = "c";
  s.materials[2].roughnessFactor = 0.5f;
  s.meshes.resize(1);
  s.meshes[0].primitives.resize(3);
  for (int i = 0; i < 3; ++i) s.meshes[0].primitives[size_t(i)].material = i;
  s.meshes[0].primitives[2].extensions = Json::parse(
      R"({"KHR_materials_variants":{"mappings":[{"material":1,"variants":[0]},{"material":2,"variants":[1]}]}})");
  const Json d = convertMaterialsToToon(s, {});
  EXPECT_EQ(d["deduplicated"], 1);
  ASSERT_EQ(s.materials.size(), 2u);
  EXPECT_EQ(s.materials[0].name, "a");
  EXPECT_EQ(s.materials[1].name, "c");
  EXPECT_EQ(s.meshes[0].primitives[1].material, 0);
  EXPECT_EQ(s.meshes[0].primitives[2].material, 1);
  EXPECT_EQ(s.meshes[0].primitives[2].extensions["KHR_materials_variants"]["mappings"][0]["material"], 0);
  EXPECT_EQ(s.meshes[0].primitives[2].extensions["KHR_materials_variants"]["mappings"][1]["material"], 1);
  EXPECT_NE(s.materials[0].extensions[kToonExtension]["key"], s.materials[1].extensions[kToonExtension]["key"]);
}

Scene twoTexturesOf(const std::vector<uint8_t>& png) {
  Scene s;
  s.images.resize(2);
  for (Image& i : s.images) {
    i.data = png;
    i.mimeType = "image/png";
  }
  s.images[1].name = "copy";
  s.textures.resize(2);
  s.textures[0].source = 0;
  s.textures[1].source = 1;
  s.materials.resize(2);
  s.materials[0].name = "base";
  s.materials[0].baseColorTexture.texture = 0;
  s.materials[1].name = "normal";
  s.materials[1].normalTexture.texture = 1;
  return s;
}

TEST(ToonTextures, IdenticalImagesMergeAndResizeFitsTheBox) {
  REQUIRE_ASSETS();
  const auto png =
      test::readBytes(asset("bevy/assets/models/FlightHelmet/FlightHelmet_Materials_LensesMat_BaseColor.png"));
  Scene s = twoTexturesOf(png);
  ToonOptions o;
  o.maxTextureSize = 100;
  const Json d = convertMaterialsToToon(s, o);
  EXPECT_EQ(d["textures"]["deduplicated"], 1);
  ASSERT_EQ(s.images.size(), 1u);
  EXPECT_EQ(s.textures[1].source, 0);
  EXPECT_EQ(d["textures"]["resized"], 1);
  EXPECT_EQ(d["textures"]["resizedImages"][0].dump(), R"({"image":0,"from":[512,512],"to":[100,100],"space":"sRGB"})");
  EXPECT_NE(s.images[0].data, png);
  // Deterministic: the same input gives the same bytes.
  Scene again = twoTexturesOf(png);
  convertMaterialsToToon(again, o);
  EXPECT_EQ(again.images[0].data, s.images[0].data);
}

TEST(ToonTextures, CorruptImageNamesImageAndMaterialOrBecomesPlaceholder) {
  REQUIRE_ASSETS();
  auto png = test::readBytes(asset("bevy/assets/models/FlightHelmet/FlightHelmet_Materials_LensesMat_Normal.png"));
  png.resize(200);  // truncated
  Scene s = twoTexturesOf(png);
  s.images[0].data = {'n', 'o', 'p', 'e'};
  ToonOptions o;
  o.dedupImages = false;
  try {
    convertMaterialsToToon(s, o);
    ADD_FAILURE() << "no error";
  } catch (const AssetError& e) {
    EXPECT_EQ(e.pointer(), "/images/0");
    EXPECT_EQ(e.message().rfind("image 0 used by material 0 'base': cannot decode image/png", 0), 0u) << e.message();
  }
  Scene w = twoTexturesOf(png);
  w.images[0].data = {'n', 'o', 'p', 'e'};
  o.allowMissingTextures = true;
  const Json d = convertMaterialsToToon(w, o);
  ASSERT_EQ(d["warnings"].size(), 2u);
  EXPECT_EQ(d["warnings"][1].get<std::string>().rfind(
                "/images/1: image 1 'copy' used by material 1 'normal': cannot decode image/png", 0),
            0u);
  EXPECT_EQ(w.images[0].mimeType, "image/png");
  EXPECT_EQ(w.images[0].data.size(), w.images[0].data.size());
  EXPECT_NE(w.images[0].data, w.images[1].data);  // white vs flat normal
}

// ---- image codec plugin (material/image_codec.h) -----------------------------

bool mapped(const std::string& needle) {
  std::ifstream maps("/proc/self/maps");
  const std::string all((std::istreambuf_iterator<char>(maps)), std::istreambuf_iterator<char>());
  return all.find(needle) != std::string::npos;
}

// OpenImageIO is not linked; the pass loads the plugin only to decode an
// image a material references. (ctest runs each test in its own process; run
// by hand after a texture test, this one has nothing to prove and skips.)
TEST(ImageCodec, NoReferencedDecodableImageNeverLoadsThePlugin) {
  if (imageCodecLoaded()) GTEST_SKIP() << "the codec was loaded by an earlier test in this process";
  EXPECT_FALSE(mapped("libOpenImageIO")) << "the test executable links OpenImageIO";
  Scene s;
  s.materials.resize(2);
  s.materials[0].name = "plain";
  s.images.resize(2);
  s.images[0].data = {0xAB, 'K', 'T', 'X', ' ', '2', '0'};
  s.images[0].mimeType = "image/ktx2";
  s.images[1].data = {'n', 'o', 'p', 'e'};  // a "PNG" no material uses: not decoded
  s.images[1].mimeType = "image/png";
  s.textures.resize(1);
  s.textures[0].source = 0;
  s.materials[1].baseColorTexture.texture = 0;
  ToonOptions o;
  o.maxTextureSize = 64;
  const Json d = convertMaterialsToToon(s, o);
  EXPECT_EQ(d["textures"]["skipped"], 1);
  EXPECT_EQ(d["textures"]["decoded"], 0);
  EXPECT_FALSE(imageCodecLoaded());
  EXPECT_FALSE(mapped(TOONBAKE_IMAGECODEC_TEST_FILE));
  EXPECT_FALSE(mapped("libOpenImageIO"));
}

// libjpeg-turbo's check (material/jpeg_decodes.h): a whole JPEG decodes;
// one cut short anywhere, or not a JPEG at all, does not.
TEST(JpegDecodes, AWholeJpegDecodesATruncatedOneDoesNot) {
  REQUIRE_ASSETS();
  const std::vector<uint8_t> jpeg = test::readBytes(asset("google-draco/testdata/InterpolationTest/glTF/l.jpg"));
  ASSERT_GT(jpeg.size(), 1000u);
  EXPECT_TRUE(jpegDecodes(jpeg.data(), jpeg.size()));
  for (size_t keep : {size_t(2), size_t(100), jpeg.size() / 2, jpeg.size() - 2})
    EXPECT_FALSE(jpegDecodes(jpeg.data(), keep)) << keep;
  const uint8_t nope[] = {'n', 'o', 'p', 'e'};
  EXPECT_FALSE(jpegDecodes(nope, sizeof nope));
  EXPECT_FALSE(jpegDecodes(nope, 0));
}

// A PNG or JPEG that needs no resize is proved to decode by stb_image (a
// JPEG by libjpeg-turbo first): the
// plugin (0.3 s of loading) stays out. The same PNG with a resize, or one
// stb refuses, goes through the plugin (the two tests after this one).
TEST(ImageCodec, PngAndJpegNeedingNoResizeAreCheckedWithoutThePlugin) {
  REQUIRE_ASSETS();
  if (imageCodecLoaded()) GTEST_SKIP() << "the codec was loaded by an earlier test in this process";
  Scene s = twoTexturesOf(
      test::readBytes(asset("bevy/assets/models/FlightHelmet/FlightHelmet_Materials_LensesMat_BaseColor.png")));
  s.images[1].data = test::readBytes(asset("google-draco/testdata/InterpolationTest/glTF/l.jpg"));
  s.images[1].mimeType = "image/jpeg";
  ToonOptions o;
  o.maxTextureSize = 0;  // keep every size: no resize
  const Json d = convertMaterialsToToon(s, o);
  EXPECT_EQ(d["textures"]["decoded"], 2);
  EXPECT_EQ(d["textures"]["resized"], 0);
  EXPECT_FALSE(imageCodecLoaded());
  EXPECT_FALSE(mapped("libOpenImageIO"));
  // A JPEG labelled PNG is not trusted to stb (the codec is told "png").
  Scene mislabelled = twoTexturesOf(s.images[1].data);
  EXPECT_THROW(convertMaterialsToToon(mislabelled, o), AssetError);
  EXPECT_TRUE(imageCodecLoaded());
}

TEST(ImageCodec, DecodingAnImageLoadsThePluginOnce) {
  REQUIRE_ASSETS();
  Scene s = twoTexturesOf(
      test::readBytes(asset("bevy/assets/models/FlightHelmet/FlightHelmet_Materials_LensesMat_BaseColor.png")));
  ToonOptions o;
  o.maxTextureSize = 256;  // a resize: only the codec does that
  convertMaterialsToToon(s, o);
  ASSERT_TRUE(imageCodecLoaded());
  EXPECT_TRUE(mapped(TOONBAKE_IMAGECODEC_TEST_FILE));
  const ImageCodec& codec = imageCodec();
  EXPECT_EQ(&codec, &imageCodec());
  EXPECT_EQ(codec.abi, kImageCodecAbi);
  EXPECT_EQ(std::string(codec.name).rfind("OpenImageIO ", 0), 0u) << codec.name;
}

TEST(ImageCodec, LookupOrderIsEnvironmentThenBuildTreeThenNextToTheExecutable) {
  ::setenv("TOONBAKE_PLUGIN_DIR", "/opt/somewhere/", 1);
  const std::vector<std::string> c = detail::imageCodecCandidates();
  ::unsetenv("TOONBAKE_PLUGIN_DIR");
  // This executable is build/tests/x, so <exe>/../lib/toonbake is the build
  // tree's module directory: listed once.
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0], std::string("/opt/somewhere/") + TOONBAKE_IMAGECODEC_TEST_FILE);
  EXPECT_EQ(fs::path(c[1]).filename(), TOONBAKE_IMAGECODEC_TEST_FILE);
  EXPECT_TRUE(fs::exists(c[1])) << c[1];
  EXPECT_EQ(fs::path(c[1]).parent_path().filename(), "toonbake");
  EXPECT_EQ(fs::path(c[1]).parent_path().parent_path().filename(), "lib");
  EXPECT_EQ(detail::imageCodecCandidates(), std::vector<std::string>{c[1]});  // unset: no environment entry
}

TEST(ImageCodec, AFailedLoadNamesEveryPathTriedAndWhy) {
  const fs::path dir = test::freshDir("image_codec_missing");
  test::writeText(dir / "libnot_elf.so", "not a shared library");
  std::string error;
  EXPECT_EQ(detail::openImageCodec({(dir / "absent.so").string(), (dir / "libnot_elf.so").string()}, &error), nullptr);
  EXPECT_NE(error.find((dir / "absent.so").string() + " (not found)"), std::string::npos) << error;
  EXPECT_NE(error.find((dir / "libnot_elf.so").string() + " ("), std::string::npos) << error;
  EXPECT_EQ(error.find((dir / "libnot_elf.so").string() + " (not found)"), std::string::npos)
      << error;  // dlopen's reason
}

}  // namespace
}  // namespace toonbake
