// Material dedup: materials equal after conversion become one.
//
// Changes: Scene::materials (later duplicates removed, the first of each
// group kept with its name), Primitive::material and the material indices of
// KHR_materials_variants mappings. Equality is the material's full glTF JSON
// without its name (PBR fields, textures with their transforms, every
// extension including TOONBAKE_materials_toon, extras), compared as text.
// Refuses (merges nothing, says why in `notes`) when something else indexes
// materials: a VRM 0.x `VRM` or VRM 1.0 `VRMC_vrm` root extension
// (materialProperties, expression binds) or a KHR_animation_pointer channel.
#include <map>

#include "material/toon_materials.h"
#include "scene/scene_ops.h"

namespace toonbake {

namespace {
Json texJson(const TextureRef& r, const char* scaleName) {
  if (r.texture < 0) return Json();
  Json j = textureRefToJson(r, scaleName);
  if (!r.extras.is_null()) j["extras"] = r.extras;
  return j;
}
}  // namespace

Json materialIdentityJson(const Material& m) {
  Json j = Json::object();
  Json pbr = Json::object();
  pbr["hasPbr"] = m.hasPbr;
  pbr["baseColorFactor"] = Json::array(
      {tidy(m.baseColorFactor[0]), tidy(m.baseColorFactor[1]), tidy(m.baseColorFactor[2]), tidy(m.baseColorFactor[3])});
  pbr["baseColorTexture"] = texJson(m.baseColorTexture, nullptr);
  pbr["metallicFactor"] = tidy(m.metallicFactor);
  pbr["roughnessFactor"] = tidy(m.roughnessFactor);
  pbr["metallicRoughnessTexture"] = texJson(m.metallicRoughnessTexture, nullptr);
  pbr["extensions"] = m.pbrExtensions;
  pbr["extras"] = m.pbrExtras;
  j["pbr"] = pbr;
  j["normalTexture"] = texJson(m.normalTexture, "scale");
  j["occlusionTexture"] = texJson(m.occlusionTexture, "strength");
  j["emissiveTexture"] = texJson(m.emissiveTexture, nullptr);
  j["emissiveFactor"] = Json::array({tidy(m.emissiveFactor[0]), tidy(m.emissiveFactor[1]), tidy(m.emissiveFactor[2])});
  j["alphaMode"] = int(m.alphaMode);
  j["alphaCutoff"] = m.alphaMode == AlphaMode::Mask ? Json(tidy(m.alphaCutoff)) : Json();
  j["doubleSided"] = m.doubleSided;
  j["extensions"] = m.extensions;
  j["extras"] = m.extras;
  return j;
}

void remapMaterialIndices(Scene& scene, const std::vector<int>& remap) {
  for (Mesh& mesh : scene.meshes)
    for (Primitive& prim : mesh.primitives) {
      if (prim.material >= 0 && size_t(prim.material) < remap.size()) prim.material = remap[size_t(prim.material)];
      if (!prim.extensions.is_object()) continue;
      auto v = prim.extensions.find("KHR_materials_variants");
      if (v == prim.extensions.end() || !v->is_object() || !v->contains("mappings")) continue;
      for (Json& mapping : (*v)["mappings"])
        if (mapping.is_object() && mapping.contains("material") && mapping["material"].is_number_integer()) {
          const int64_t old = mapping["material"].get<int64_t>();
          if (old >= 0 && size_t(old) < remap.size()) mapping["material"] = remap[size_t(old)];
        }
    }
}

int dedupMaterials(Scene& scene, std::vector<std::string>& notes) {
  if (scene.materials.size() < 2) return 0;
  if (scene.extensions.is_object() && (scene.extensions.contains("VRM") || scene.extensions.contains("VRMC_vrm"))) {
    notes.push_back("material dedup skipped: the VRM root extension indexes materials");
    return 0;
  }
  if (animatesThroughPointers(scene)) {
    notes.push_back("material dedup skipped: KHR_animation_pointer channels may address materials by index");
    return 0;
  }

  std::map<std::string, int> firstByIdentity;
  std::vector<int> remap(scene.materials.size());
  std::vector<Material> kept;
  for (size_t i = 0; i < scene.materials.size(); ++i) {
    const std::string id = materialIdentityJson(scene.materials[i]).dump();
    auto [it, inserted] = firstByIdentity.emplace(id, int(kept.size()));
    if (inserted) kept.push_back(std::move(scene.materials[i]));
    remap[i] = it->second;
  }
  const int removed = int(scene.materials.size() - kept.size());
  if (removed == 0) {
    for (size_t i = 0; i < kept.size(); ++i) scene.materials[i] = std::move(kept[i]);
    return 0;
  }
  scene.materials = std::move(kept);
  remapMaterialIndices(scene, remap);
  return removed;
}

}  // namespace toonbake
