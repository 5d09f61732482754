// convertMaterialsToToon(): the material pass, in order.
//
// 1. Each material becomes a ToonMaterial: from VRMC_materials_mtoon 1.0 if
//    present, else from the VRM 0.x materialProperties entry with the same
//    index (and name) whose shader is "VRM/MToon", else from PBR / unlit
//    (then config defaults). Config rules whose glob matches the name apply
//    next, in order.
// 2. The material gains TOONBAKE_materials_toon (not required: its PBR fields
//    stay as the fallback) and VRMC_materials_mtoon 1.0 (replacing a source
//    one by the same values plus our overrides).
// 3. Equal materials are merged (material_dedup.cpp), then images are
//    validated, merged and resized (texture_resize.cpp).
#include "material/toon_materials.h"

namespace toonbake {

namespace {
const Json* vrm0Properties(const Scene& s, size_t index, const std::string& name) {
  if (!s.extensions.is_object()) return nullptr;
  auto vrm = s.extensions.find("VRM");
  if (vrm == s.extensions.end() || !vrm->is_object()) return nullptr;
  auto props = vrm->find("materialProperties");
  if (props == vrm->end() || !props->is_array()) return nullptr;
  auto isMToon = [](const Json& p) {
    return p.is_object() && p.contains("shader") && p["shader"].is_string() &&
           p["shader"].get<std::string>() == "VRM/MToon";
  };
  auto nameOf = [](const Json& p) {
    return p.is_object() && p.contains("name") && p["name"].is_string() ? p["name"].get<std::string>() : std::string();
  };
  // The entry at the same index (the VRM 0.x rule); by name when the indices disagree.
  if (index < props->size() && (nameOf((*props)[index]) == name || nameOf((*props)[index]).empty()))
    return isMToon((*props)[index]) ? &(*props)[index] : nullptr;
  for (const Json& p : *props)
    if (!name.empty() && nameOf(p) == name) return isMToon(p) ? &p : nullptr;
  return nullptr;
}
}  // namespace

Json convertMaterialsToToon(Scene& scene, const ToonOptions& options) {
  Json counts = {{"pbr", 0}, {"unlit", 0}, {"mtoon1", 0}, {"vrm0", 0}};
  Json perMaterial = Json::array();
  std::vector<std::string> notes;
  for (size_t i = 0; i < scene.materials.size(); ++i) {
    Material& m = scene.materials[i];
    ToonMaterial toon;
    const Json* mtoon =
        m.extensions.is_object() && m.extensions.contains(kMToonExtension) ? &m.extensions[kMToonExtension] : nullptr;
    const Json* vrm0 = mtoon ? nullptr : vrm0Properties(scene, i, m.name);
    if (mtoon) toon = toonFromMToon1(m, *mtoon);
    else if (vrm0) toon = toonFromVrm0(m, *vrm0);
    else toon = toonFromPbr(m, options.defaults);
    Json applied = Json::array();
    for (size_t r = 0; r < options.rules.size(); ++r)
      if (globMatch(options.rules[r].match, m.name)) {
        applyOverride(toon, options.rules[r].values);
        applied.push_back(options.rules[r].match);
      }
    counts[toon.source] = counts[toon.source].get<int>() + 1;
    if (!m.extensions.is_object()) m.extensions = Json::object();
    m.extensions[kToonExtension] = toonToJson(toon);
    m.extensions[kMToonExtension] = mtoon1FromToon(toon);
    Json note = {
        {"material", int(i)}, {"name", m.name}, {"source", toon.source}, {"key", m.extensions[kToonExtension]["key"]}};
    if (!applied.empty()) note["rules"] = applied;
    if (toon.shadeOcclusionTexture.texture >= 0) note["occlusion"] = "darkens the shade term (no MToon 1.0 equivalent)";
    perMaterial.push_back(std::move(note));
  }
  const size_t before = scene.materials.size();
  const int deduplicated = options.dedupMaterials ? dedupMaterials(scene, notes) : 0;
  TextureReport tex = processTextures(scene, options);

  Json details = Json::object();
  details["materials"] = int(before);
  details["converted"] = counts;
  details["deduplicated"] = deduplicated;
  details["materialsAfter"] = int(scene.materials.size());
  details["textures"] = {{"decoded", tex.imagesDecoded},
                         {"resized", tex.imagesResized},
                         {"deduplicated", tex.imagesDeduplicated},
                         {"skipped", tex.imagesSkipped},
                         {"maxTextureSize", options.maxTextureSize},
                         {"resizedImages", tex.resized}};
  details["perMaterial"] = perMaterial;
  details["notes"] = notes;
  details["warnings"] = tex.warnings;
  return details;
}

}  // namespace toonbake
