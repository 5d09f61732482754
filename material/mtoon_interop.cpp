// MToon ↔ ToonMaterial: VRMC_materials_mtoon 1.0 and VRM 0.x MToon in,
// VRMC_materials_mtoon 1.0 out.
//
// In: the shade colour, shading shift/toony, rim, outline and emissive of the
// source are kept as they are (ambient floor 0: MToon has none, its shade
// colour already is the floor). Absent MToon 1.0 fields take the defaults of
// the MToon 1.0 README, which disagree with its JSON schema for
// shadeColorFactor (README [0,0,0], schema [1,1,1]), rimLightingMixFactor
// (1.0 vs 0.0) and parametricRimFresnelPowerFactor (5.0 vs 1.0). VRM 0.x
// colours (_ShadeColor, _RimColor, _OutlineColor) are sRGB-encoded and are
// decoded to linear; _ShadeToony/_ShadeShift migrate as UniVRM's MToon10
// migration defines (range [shift, lerp(1, shift, toony)], toony = margin,
// shift = -centre); _OutlineWidth is centimetres / per cent → ×0.01.
// The cel bands of an MToon source: 2 bands, shift and softness fitted to the
// MToon ramp (bandShift = 0.5 + shadingShift, softness = 4 (1 - toony), ≤ 1).
//
// Out: every field written. Bands become one ramp (shift/toony as in
// deriveMToonShading); the ambient floor is folded into shadeColorFactor
// (mix(shade, base, floor)) when shade and base share a texture; rim colour
// × strength; outline screen → screenCoordinates (fraction of screen height),
// hull → worldCoordinates (metres). Occlusion has no MToon field.
// Refuses nothing: malformed MToon fields keep their defaults.
#include <algorithm>
#include <cmath>
#include <set>

#include "material/toon_materials.h"

namespace toonbake {

namespace {
float num(const Json& obj, const char* key, float fallback) {
  if (!obj.is_object()) return fallback;
  auto it = obj.find(key);
  return it != obj.end() && it->is_number() ? it->get<float>() : fallback;
}

std::array<float, 3> vec3(const Json& obj, const char* key, std::array<float, 3> fallback) {
  if (!obj.is_object()) return fallback;
  auto it = obj.find(key);
  if (it == obj.end() || !it->is_array() || it->size() < 3) return fallback;
  for (size_t i = 0; i < 3; ++i)
    if (!(*it)[i].is_number()) return fallback;
  return {(*it)[0].get<float>(), (*it)[1].get<float>(), (*it)[2].get<float>()};
}

TextureRef texInfo(const Json& obj, const char* key) {
  TextureRef r;
  if (!obj.is_object()) return r;
  auto it = obj.find(key);
  if (it == obj.end() || !it->is_object()) return r;
  auto idx = it->find("index");
  if (idx == it->end() || !idx->is_number_integer()) return r;
  r.texture = idx->get<int>();
  auto tc = it->find("texCoord");
  if (tc != it->end() && tc->is_number_integer()) r.texCoord = tc->get<int>();
  auto ex = it->find("extensions");
  if (ex != it->end() && ex->is_object()) r.extensions = *ex;
  return r;
}

void commonFromMaterial(ToonMaterial& t, const Material& m) {
  t.baseColorFactor = m.baseColorFactor;
  t.baseColorTexture = m.baseColorTexture;
  t.shadeOcclusionTexture = m.occlusionTexture;
  t.emissiveFactor = m.emissiveFactor;
  t.emissiveTexture = m.emissiveTexture;
  if (m.extensions.is_object()) {
    auto it = m.extensions.find("KHR_materials_emissive_strength");
    if (it != m.extensions.end()) t.emissiveStrength = num(*it, "emissiveStrength", 1.0f);
  }
  t.alphaMode = m.alphaMode;
  t.alphaCutoff = m.alphaCutoff;
  t.doubleSided = m.doubleSided;
  t.ambientFloor = 0;
}

void bandsFromMToon(ToonMaterial& t) {
  t.bands = 2;
  t.bandShift = 0.5f + t.shadingShift;
  t.bandSoftness = std::clamp(4.0f * (1.0f - t.shadingToony), 0.0f, 1.0f);
}

// MToon outlines are inverted hulls; screenCoordinates only measures the
// width in screen height instead of metres.
OutlineMode outlineFromMToon(const std::string& mode) {
  if (mode == "worldCoordinates" || mode == "screenCoordinates") return OutlineMode::Hull;
  return OutlineMode::None;
}

std::array<float, 3> srgb3(const std::array<float, 3>& c) {
  return {srgbToLinear(c[0]), srgbToLinear(c[1]), srgbToLinear(c[2])};
}

Json texOut(const TextureRef& r) { return textureRefToJson(r, nullptr); }

Json arr3(const std::array<float, 3>& v) {
  return Json::array(
      {tidy(std::clamp(v[0], 0.0f, 1.0f)), tidy(std::clamp(v[1], 0.0f, 1.0f)), tidy(std::clamp(v[2], 0.0f, 1.0f))});
}

bool sameTexture(const TextureRef& a, const TextureRef& b) {
  return a.texture == b.texture && a.texCoord == b.texCoord && a.extensions == b.extensions;
}
}  // namespace

ToonMaterial toonFromMToon1(const Material& m, const Json& x) {
  ToonMaterial t;
  t.source = "mtoon1";
  commonFromMaterial(t, m);
  t.shadeColorFactor = vec3(x, "shadeColorFactor", {0, 0, 0});
  t.shadeTexture = texInfo(x, "shadeMultiplyTexture");
  t.shadingShift = num(x, "shadingShiftFactor", 0.0f);
  t.shadingToony = num(x, "shadingToonyFactor", 0.9f);
  bandsFromMToon(t);
  t.rimColor = vec3(x, "parametricRimColorFactor", {0, 0, 0});
  t.rimStrength = 1;
  t.rimPower = num(x, "parametricRimFresnelPowerFactor", 5.0f);
  t.rimLift = num(x, "parametricRimLiftFactor", 0.0f);
  t.rimLightingMix = num(x, "rimLightingMixFactor", 1.0f);
  std::string mode = "none";
  if (x.is_object() && x.contains("outlineWidthMode") && x["outlineWidthMode"].is_string())
    mode = x["outlineWidthMode"].get<std::string>();
  t.outlineMode = outlineFromMToon(mode);
  t.outlineWidthInScreen = mode == "screenCoordinates";
  t.outlineWidth = num(x, "outlineWidthFactor", 0.0f);
  t.outlineColor = vec3(x, "outlineColorFactor", {0, 0, 0});
  t.outlineLightingMix = num(x, "outlineLightingMixFactor", 1.0f);
  t.outlineWidthTexture = texInfo(x, "outlineWidthMultiplyTexture");
  // Everything the toon model does not shade is carried verbatim (matcap, UV
  // animation, GI, render queue, and pre-1.0 names such as giIntensityFactor).
  static const std::set<std::string> kModelled = {"specVersion",
                                                  "shadeColorFactor",
                                                  "shadeMultiplyTexture",
                                                  "shadingShiftFactor",
                                                  "shadingToonyFactor",
                                                  "parametricRimColorFactor",
                                                  "parametricRimFresnelPowerFactor",
                                                  "parametricRimLiftFactor",
                                                  "rimLightingMixFactor",
                                                  "outlineWidthMode",
                                                  "outlineWidthFactor",
                                                  "outlineColorFactor",
                                                  "outlineLightingMixFactor",
                                                  "outlineWidthMultiplyTexture"};
  if (x.is_object())
    for (auto it = x.begin(); it != x.end(); ++it)
      if (!kModelled.count(it.key())) t.mtoonPassthrough[it.key()] = it.value();
  return t;
}

ToonMaterial toonFromVrm0(const Material& m, const Json& p) {
  ToonMaterial t;
  t.source = "vrm0";
  commonFromMaterial(t, m);
  const Json& f = p.is_object() && p.contains("floatProperties") ? p["floatProperties"] : Json();
  const Json& v = p.is_object() && p.contains("vectorProperties") ? p["vectorProperties"] : Json();
  const Json& tx = p.is_object() && p.contains("textureProperties") ? p["textureProperties"] : Json();
  auto texProp = [&](const char* key) {
    TextureRef r;
    if (tx.is_object() && tx.contains(key) && tx[key].is_number_integer()) r.texture = tx[key].get<int>();
    return r;
  };
  t.shadeColorFactor = srgb3(vec3(v, "_ShadeColor", {0.97f, 0.81f, 0.86f}));
  t.shadeTexture = texProp("_ShadeTexture");
  if (t.shadeTexture.texture < 0) t.shadeTexture = t.baseColorTexture;  // as UniVRM's migration
  const float toony0 = num(f, "_ShadeToony", 0.9f);
  const float shift0 = num(f, "_ShadeShift", 0.0f);
  const float lo = shift0, hi = 1.0f + (shift0 - 1.0f) * toony0;
  t.shadingToony = std::clamp((2.0f - (hi - lo)) * 0.5f, 0.0f, 1.0f);
  t.shadingShift = std::clamp(-(hi + lo) * 0.5f, -1.0f, 1.0f);
  bandsFromMToon(t);
  t.rimColor = srgb3(vec3(v, "_RimColor", {0, 0, 0}));
  t.rimStrength = 1;
  t.rimPower = num(f, "_RimFresnelPower", 1.0f);
  t.rimLift = num(f, "_RimLift", 0.0f);
  t.rimLightingMix = num(f, "_RimLightingMix", 0.0f);
  const int widthMode = int(num(f, "_OutlineWidthMode", 0.0f));
  t.outlineMode = widthMode == 1 || widthMode == 2 ? OutlineMode::Hull : OutlineMode::None;
  t.outlineWidthInScreen = widthMode == 2;
  t.outlineWidth = num(f, "_OutlineWidth", 0.5f) * 0.01f;
  t.outlineColor = srgb3(vec3(v, "_OutlineColor", {0, 0, 0}));
  // _OutlineColorMode 0 = fixed colour (no lighting), 1 = mixed lighting.
  t.outlineLightingMix = int(num(f, "_OutlineColorMode", 0.0f)) == 1 ? num(f, "_OutlineLightingMix", 1.0f) : 0.0f;
  t.outlineWidthTexture = texProp("_OutlineWidthTexture");
  TextureRef rimTex = texProp("_RimTexture");
  if (rimTex.texture >= 0) t.mtoonPassthrough["rimMultiplyTexture"] = textureRefToJson(rimTex, nullptr);
  TextureRef sphere = texProp("_SphereAdd");
  if (sphere.texture >= 0) {
    t.mtoonPassthrough["matcapTexture"] = textureRefToJson(sphere, nullptr);
    t.mtoonPassthrough["matcapFactor"] = Json::array({1, 1, 1});
  }
  t.mtoonPassthrough["giEqualizationFactor"] =
      tidy(std::clamp(1.0f - num(f, "_IndirectLightIntensity", 0.1f), 0.0f, 1.0f));
  return t;
}

Json mtoon1FromToon(const ToonMaterial& t) {
  Json j = Json::object();
  j["specVersion"] = "1.0";
  j["transparentWithZWrite"] = t.mtoonPassthrough.value("transparentWithZWrite", false);
  j["renderQueueOffsetNumber"] = t.mtoonPassthrough.value("renderQueueOffsetNumber", 0);
  std::array<float, 3> shade = t.shadeColorFactor;
  if (t.ambientFloor > 0 && sameTexture(t.shadeTexture, t.baseColorTexture))
    for (size_t c = 0; c < 3; ++c) shade[c] = shade[c] + (t.baseColorFactor[c] - shade[c]) * t.ambientFloor;
  j["shadeColorFactor"] = arr3(shade);
  if (t.shadeTexture.texture >= 0) j["shadeMultiplyTexture"] = texOut(t.shadeTexture);
  j["shadingShiftFactor"] = tidy(t.unlit ? 0.0f : t.shadingShift);
  if (t.mtoonPassthrough.contains("shadingShiftTexture"))
    j["shadingShiftTexture"] = t.mtoonPassthrough["shadingShiftTexture"];
  j["shadingToonyFactor"] = tidy(t.unlit ? 1.0f : t.shadingToony);
  j["giEqualizationFactor"] = t.mtoonPassthrough.value("giEqualizationFactor", Json(0.9));
  j["matcapFactor"] = t.mtoonPassthrough.value("matcapFactor", Json::array({0, 0, 0}));
  if (t.mtoonPassthrough.contains("matcapTexture")) j["matcapTexture"] = t.mtoonPassthrough["matcapTexture"];
  std::array<float, 3> rim = {t.rimColor[0] * t.rimStrength, t.rimColor[1] * t.rimStrength,
                              t.rimColor[2] * t.rimStrength};
  j["parametricRimColorFactor"] = arr3(rim);
  if (t.mtoonPassthrough.contains("rimMultiplyTexture"))
    j["rimMultiplyTexture"] = t.mtoonPassthrough["rimMultiplyTexture"];
  j["rimLightingMixFactor"] = tidy(std::clamp(t.rimLightingMix, 0.0f, 1.0f));
  j["parametricRimFresnelPowerFactor"] = tidy(std::max(t.rimPower, 0.0f));
  j["parametricRimLiftFactor"] = tidy(t.rimLift);
  // MToon outlines are always an inverted hull (screenCoordinates only scales
  // its width by distance). Our screen-space outline is a full-screen pass
  // with no MToon equivalent: written as a hull, it would double every draw in
  // three-vrm and need outline normals on every mesh. So a screen outline is
  // "none" in MToon; a hull (an MToon source's) keeps its width space.
  j["outlineWidthMode"] = t.outlineMode != OutlineMode::Hull ? "none"
                          : t.outlineWidthInScreen          ? "screenCoordinates"
                                                             : "worldCoordinates";
  j["outlineWidthFactor"] = tidy(std::max(t.outlineWidth, 0.0f));
  if (t.outlineWidthTexture.texture >= 0) j["outlineWidthMultiplyTexture"] = texOut(t.outlineWidthTexture);
  j["outlineColorFactor"] = arr3(t.outlineColor);
  j["outlineLightingMixFactor"] = tidy(std::clamp(t.outlineLightingMix, 0.0f, 1.0f));
  for (auto it = t.mtoonPassthrough.begin(); it != t.mtoonPassthrough.end(); ++it)
    if (!j.contains(it.key())) j[it.key()] = it.value();
  return j;
}

}  // namespace toonbake
