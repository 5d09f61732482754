#include "bake/bake_options_json.h"

#include "bake/batch_inputs.h"
#include "material/toon_materials.h"

namespace toonbake {

namespace {

template <typename T>
void putOptional(Json& j, const char* key, const std::optional<T>& v) {
  if (v) j[key] = *v;
}

Json overrideToJson(const ToonOverride& o) {
  Json j = Json::object();
  putOptional(j, "bands", o.bands);
  putOptional(j, "bandSoftness", o.bandSoftness);
  putOptional(j, "bandShift", o.bandShift);
  putOptional(j, "ambientFloor", o.ambientFloor);
  putOptional(j, "shadeColor", o.shadeColor);
  putOptional(j, "shadeTint", o.shadeTint);
  putOptional(j, "rimColor", o.rimColor);
  putOptional(j, "rimPower", o.rimPower);
  putOptional(j, "rimStrength", o.rimStrength);
  if (o.outlineMode) j["outlineMode"] = outlineModeName(*o.outlineMode);
  putOptional(j, "outlineWidth", o.outlineWidth);
  putOptional(j, "outlineColor", o.outlineColor);
  return j;
}

}  // namespace

Json bakeOptionsToJson(const BakeOptions& o) {
  Json j = Json::object();
  j["draco"] = o.write.draco;
  j["compress"] = o.write.meshoptCompression;
  if (o.write.draco) {
    j["dracoBits"] = {o.write.dracoPositionBits, o.write.dracoNormalBits, o.write.dracoTexcoordBits,
                      o.write.dracoColorBits, o.write.dracoGenericBits};
    j["dracoSpeed"] = o.write.dracoSpeed;
  }
  j["toonMaterials"] = o.toon.enabled;
  if (o.toon.enabled) {
    Json t = Json::object();
    t["defaults"] = overrideToJson(o.toon.defaults);
    Json rules = Json::array();
    for (const ToonMaterialRule& r : o.toon.rules)
      rules.push_back({{"match", r.match}, {"values", overrideToJson(r.values)}});
    t["rules"] = rules;
    t["maxTextureSize"] = o.toon.maxTextureSize;
    t["allowMissingTextures"] = o.toon.allowMissingTextures;
    t["dedupMaterials"] = o.toon.dedupMaterials;
    t["dedupImages"] = o.toon.dedupImages;
    j["toon"] = t;
  }
  // Threads are left out on purpose: the output is identical for any count.
  j["outlineNormals"] = {{"mode", outlineNormalModeName(o.outlineNormals)},
                         {"weldTolerance", o.outlineNormals.weldTolerance},
                         {"autoTangent", o.outlineNormals.autoTangent}};
  const BatchingOptions& b = o.batching;
  j["batching"] = {{"enabled", b.enabled},
                   {"target", b.target == BatchingOptions::Target::GpuDriven ? "gpu-driven" : "merged"},
                   {"materialFamilies", b.materialFamilies},
                   {"atlases", b.atlases},
                   {"atlasMaxSize", b.atlas.maxSize},
                   {"atlasPadding", b.atlas.padding},
                   {"instancing", b.instancing},
                   {"merge", b.merge},
                   {"frameCostBudget", b.frameCostBudget},
                   {"instanceMinUses", b.instanceMinUses},
                   {"instanceMinVertices", b.instanceMinVertices},
                   {"mergeCopyBudgetBytes", b.mergeCopyBudgetBytes}};
  j["celLod"] = {{"enabled", o.celLod.enabled}};
  if (o.celLod.enabled)
    j["celLod"].update({{"viewRange", {o.celLod.viewNear, o.celLod.viewFar}},
                        {"pxThreshold", o.celLod.pxThreshold},
                        {"bandPxThreshold", o.celLod.bandPxThreshold},
                        {"maxLevels", o.celLod.maxLevels},
                        {"celNdotl", o.celLod.celNdotl},
                        {"displayHeightPx", o.celLod.screen.heightPx},
                        {"fovYRadians", o.celLod.screen.fovYRadians}});
  j["quantize"] = {{"enabled", o.quantize.enabled}};
  if (o.quantize.enabled) j["quantize"]["maxNormalDegrees"] = o.quantize.maxNormalDegrees;
  return j;
}

BakeOptions applyOptionOverrides(const BakeOptions& base, const Json& overrides, const std::string& where) {
  BakeOptions o = base;
  if (overrides.is_null()) return o;
  for (auto it = overrides.begin(); it != overrides.end(); ++it) {
    const std::string key = it.key();
    const Json& v = it.value();
    auto fail = [&](const std::string& expected) {
      throw BatchUsageError(where + "/options/" + key + ": expected " + expected + ", got " + v.dump());
    };
    // The on/off options: every pass's `enabled` and the passes' boolean switches.
    const std::pair<const char*, bool*> switches[] = {
        {"draco", &o.write.draco},
        {"compress", &o.write.meshoptCompression},
        {"toonMaterials", &o.toon.enabled},
        {"allowMissingTextures", &o.toon.allowMissingTextures},
        {"batching", &o.batching.enabled},
        {"materialFamilies", &o.batching.materialFamilies},
        {"instancing", &o.batching.instancing},
        {"merge", &o.batching.merge},
        {"lod", &o.celLod.enabled},
        {"celNdotl", &o.celLod.celNdotl},
        {"quantize", &o.quantize.enabled},
    };
    bool* flag = nullptr;
    for (const auto& [name, target] : switches)
      if (key == name) flag = target;
    if (flag) {
      if (!v.is_boolean()) fail("true or false");
      *flag = v.get<bool>();
    } else if (key == "maxTextureSize") {
      if (!v.is_number_integer() || v.get<int64_t>() < 0 || v.get<int64_t>() > 65536) fail("an integer in 0..65536");
      o.toon.maxTextureSize = v.get<int>();
    } else if (key == "config") {
      if (!v.is_string()) fail("a config file path");
      const ToonOptions parsed = parseToonConfig(v.get<std::string>());
      o.toon.defaults = parsed.defaults;
      o.toon.rules = parsed.rules;
    } else if (key == "outlineNormals") {
      if (!v.is_string() || !parseOutlineNormalMode(v.get<std::string>(), o.outlineNormals))
        fail("one of \"auto\", \"object\", \"tangent\", \"none\"");
    } else if (key == "weldTolerance") {
      if (!v.is_number() || v.get<double>() < 0 || v.get<double>() > 0.01) fail("a number in 0..0.01");
      o.outlineNormals.weldTolerance = v.get<double>();
    } else if (key == "target") {
      if (!v.is_string() || (v.get<std::string>() != "merged" && v.get<std::string>() != "gpu-driven"))
        fail("\"merged\" or \"gpu-driven\"");
      o.batching.target =
          v.get<std::string>() == "gpu-driven" ? BatchingOptions::Target::GpuDriven : BatchingOptions::Target::Merged;
    } else if (key == "mergeCopyBudget") {
      if (!v.is_number() || v.get<double>() < 0 || v.get<double>() > 1e15) fail("a number of bytes in 0..1e15");
      o.batching.mergeCopyBudgetBytes = v.get<double>();
    } else if (key == "frameCostBudget") {
      if (!v.is_number() || v.get<double>() < 0 || v.get<double>() > 100) fail("a number in 0..100");
      o.batching.frameCostBudget = v.get<double>();
    } else if (key == "viewRange") {
      if (!v.is_string() || !parseViewRange(v.get<std::string>(), o.celLod.viewNear, o.celLod.viewFar))
        fail("\"NEAR,FAR\" in metres with 0 <= NEAR < FAR");
    } else if (key == "lodPxThreshold") {
      if (!v.is_number() || !(v.get<double>() > 0 && v.get<double>() <= 100)) fail("a number in (0, 100]");
      o.celLod.pxThreshold = v.get<double>();
    } else if (key == "lodMaxLevels") {
      if (!v.is_number_integer() || v.get<int64_t>() < 1 || v.get<int64_t>() > 8) fail("an integer in 1..8");
      o.celLod.maxLevels = v.get<int>();
    } else {
      throw BatchUsageError(
          where + "/options/" + key +
          ": unknown option (known: draco, compress, toonMaterials, config, maxTextureSize, "
          "allowMissingTextures, outlineNormals, weldTolerance, batching, target, materialFamilies, "
          "instancing, merge, frameCostBudget, mergeCopyBudget, lod, viewRange, lodPxThreshold, lodMaxLevels, celNdotl, "
          "quantize)");
    }
  }
  return o;
}

}  // namespace toonbake
