// See drop_unread_streams.h.
#include "bake/drop_unread_streams.h"

#include <algorithm>
#include <map>
#include <set>

#include "scene/scene_ops.h"

namespace toonbake {

namespace {

// Every texture info inside a material's extension JSON: an object with an
// integer "index" (glTF's textureInfo shape), its set from "texCoord" or a
// KHR_texture_transform override.
void collectTextureSets(const Json& j, std::set<int>& sets, bool& normalLike, const std::string& key = "") {
  if (j.is_object()) {
    if (j.contains("index") && j["index"].is_number_integer()) {
      // Both the set a KHR_texture_transform override names and the base set a
      // reader without the extension uses.
      sets.insert(j.value("texCoord", 0));
      if (j.contains("extensions") && j["extensions"].is_object() &&
          j["extensions"].contains("KHR_texture_transform") &&
          j["extensions"]["KHR_texture_transform"].contains("texCoord"))
        sets.insert(j["extensions"]["KHR_texture_transform"].value("texCoord", 0));
      if (key.find("ormalTexture") != std::string::npos || key.find("anisotropyTexture") != std::string::npos)
        normalLike = true;
    }
    for (const auto& [k, v] : j.items()) collectTextureSets(v, sets, normalLike, k);
  } else if (j.is_array()) {
    for (const Json& v : j) collectTextureSets(v, sets, normalLike, key);
  }
}

struct MaterialReads {
  std::set<int> texCoordSets;
  bool tangents = false;
  bool mtoonWithNormalMap = false;  // the three-vrm defect below
};

MaterialReads readsOf(const Scene& scene, int material) {
  MaterialReads r;
  if (material < 0 || size_t(material) >= scene.materials.size()) return r;  // the default material: no textures
  const Material& m = scene.materials[size_t(material)];
  for (const TextureRef* t : m.textureRefs()) {
    if (t->texture < 0) continue;
    Json info = {{"index", t->texture}, {"texCoord", t->texCoord}};
    if (t->extensions.is_object()) info["extensions"] = t->extensions;
    collectTextureSets(info, r.texCoordSets, r.tangents);
  }
  // KHR_materials_anisotropy measures its direction from the tangent, texture or not.
  r.tangents = r.tangents || m.normalTexture.texture >= 0 ||
               (m.extensions.is_object() && m.extensions.contains("KHR_materials_anisotropy"));
  collectTextureSets(m.extensions, r.texCoordSets, r.tangents);
  collectTextureSets(m.pbrExtensions, r.texCoordSets, r.tangents);
  r.mtoonWithNormalMap = m.normalTexture.texture >= 0 && m.extensions.is_object() &&
                         m.extensions.contains("VRMC_materials_mtoon");
  return r;
}

bool allOnes(const Attribute& a) {
  return std::all_of(a.data.begin(), a.data.end(), [](float v) { return v == 1.0f; });
}

bool displacedByTarget(const Primitive& p, const std::string& semantic) {
  for (const MorphTarget& t : p.targets)
    for (const Attribute& a : t.attributes)
      if (a.semantic == semantic) return true;
  return false;
}

}  // namespace

Json dropUnreadStreams(Scene& scene, const DropStreamOptions& options) {
  struct Tally {
    size_t streams = 0, bytes = 0;
  };
  std::map<std::pair<std::string, std::string>, Tally> dropped;  // (semantic, reason)
  std::map<std::string, size_t> kept;
  const bool fileWide = hasRootExtensions(scene) || animatesThroughPointers(scene);
  std::vector<MaterialReads> reads;
  for (size_t m = 0; m < scene.materials.size(); ++m) reads.push_back(readsOf(scene, int(m)));

  for (Mesh& mesh : scene.meshes)
    for (Primitive& p : mesh.primitives) {
      const bool variants = p.extensions.is_object() && p.extensions.contains("KHR_materials_variants");
      const MaterialReads r =
          p.material >= 0 && size_t(p.material) < reads.size() ? reads[size_t(p.material)] : MaterialReads{};
      // Sets stay numbered 0..n-1 (glTF): a set below one that is kept is kept.
      int highestReadSet = -1;
      for (int set : r.texCoordSets) highestReadSet = std::max(highestReadSet, set);
      const bool secondColor = p.find("COLOR_1") != nullptr;
      std::vector<Attribute> keep;
      for (Attribute& a : p.attributes) {
        std::string reason;
        const bool texcoord = a.semantic.starts_with("TEXCOORD_");
        const int set = texcoord ? std::atoi(a.semantic.c_str() + 9) : -1;
        if (a.semantic == "TANGENT" && r.mtoonWithNormalMap && options.readerWorkarounds &&
            !options.tangentOutlineNormals && !displacedByTarget(p, a.semantic)) {
          reason = kMToonTangentDefect;
        } else if (texcoord || a.semantic == "TANGENT") {
          if (texcoord && set < highestReadSet) {
            kept["a higher set is read (sets stay continuous)"]++;
          } else if (r.texCoordSets.count(set) == 0 && !(a.semantic == "TANGENT" && r.tangents)) {
            const char* why = texcoord ? "no texture of the material reads this set"
                                       : "no normal or anisotropy texture in the material";
            if (options.tangentOutlineNormals) kept["tangent-space outline normals"]++;
            else if (fileWide) kept["root extensions or KHR_animation_pointer may read it"]++;
            else if (variants) kept["KHR_materials_variants may pick another material"]++;
            else if (displacedByTarget(p, a.semantic)) kept["a morph target displaces it"]++;
            else reason = why;
          }
        } else if (a.semantic == "COLOR_0" && allOnes(a) && !displacedByTarget(p, a.semantic) && !secondColor) {
          reason = "every value is 1";
        }
        if (reason.empty()) {
          keep.push_back(std::move(a));
          continue;
        }
        Tally& t = dropped[{a.semantic, reason}];
        ++t.streams;
        t.bytes += a.data.size() * 4;
      }
      p.attributes = std::move(keep);
    }

  Json list = Json::array();
  size_t bytes = 0;
  for (const auto& [key, t] : dropped) {
    list.push_back({{"semantic", key.first}, {"reason", key.second}, {"streams", t.streams}, {"bytes", t.bytes}});
    bytes += t.bytes;
  }
  return {{"dropped", list}, {"bytesDropped", bytes}, {"kept", kept}};
}

}  // namespace toonbake
