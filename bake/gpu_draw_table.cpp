// See gpu_draw_table.h.
#include "bake/gpu_draw_table.h"

#include <algorithm>
#include <map>
#include <set>
#include <tuple>

#include "material/toon_model.h"
#include "scene/scene_ops.h"

namespace toonbake {
namespace {

const char* alphaName(AlphaMode a) { return a == AlphaMode::Blend ? "BLEND" : a == AlphaMode::Mask ? "MASK" : "OPAQUE"; }

// The textures a material samples as the runtime draws it: the toon material's
// slots where it has one, else the PBR base colour and emissive textures.
std::vector<int> sampledTextures(const Material& m) {
  std::vector<int> out;
  if (m.extensions.is_object() && m.extensions.contains(kToonExtension)) {
    const Json& toon = m.extensions[kToonExtension];
    for (const char* slot : {"baseColorTexture", "shadeTexture", "shadeOcclusionTexture", "emissiveTexture"})
      if (toon.contains(slot) && toon[slot].is_object() && toon[slot].contains("index"))
        out.push_back(toon[slot]["index"].get<int>());
    return out;
  }
  for (const TextureRef* t : {&m.baseColorTexture, &m.emissiveTexture})
    if (t->texture >= 0) out.push_back(t->texture);
  return out;
}

}  // namespace

Json recordGpuDrawTable(Scene& scene) {
  // Per material group (alpha mode, double-sided, textured): its materials,
  // and the primitives and triangles the drawn scene gives it.
  using GroupKey = std::tuple<int, bool, bool>;
  struct Group {
    std::set<int> materials;
    size_t primitives = 0, triangles = 0;
  };
  std::map<GroupKey, Group> groups;
  std::set<std::pair<int, int>> textures;  // (image, sampler) pairs sampled
  auto keyOf = [&](int material) {
    if (material < 0 || size_t(material) >= scene.materials.size()) return GroupKey{0, false, false};
    const Material& m = scene.materials[size_t(material)];
    bool textured = false;
    for (int t : sampledTextures(m))
      if (t >= 0 && size_t(t) < scene.textures.size() && scene.textures[size_t(t)].source >= 0) {
        textured = true;
        textures.insert({scene.textures[size_t(t)].source, scene.textures[size_t(t)].sampler});
      }
    return GroupKey{int(m.alphaMode), m.doubleSided, textured};
  };
  size_t objects = 0;
  forEachDrawnNode(scene, [&](int n) {
    const Node& node = scene.nodes[size_t(n)];
    if (node.mesh < 0) return;
    const size_t instances = instanceCount(node);
    objects += instances;
    for (const Primitive& p : scene.meshes[size_t(node.mesh)].primitives) {
      if (p.mode != PrimitiveMode::Triangles) continue;
      Group& g = groups[keyOf(p.material)];
      if (p.material >= 0) g.materials.insert(p.material);
      g.primitives += instances;
      const size_t corners = p.hasIndices              ? p.indices.size()
                             : p.attributes.empty()      ? 0
                             : p.attributes[0].components ? p.attributes[0].data.size() / size_t(p.attributes[0].components)
                                                          : 0;
      g.triangles += instances * (corners / 3);
    }
  });
  Json table = Json::object();
  table["objects"] = objects;
  table["textures"] = textures.size();
  Json list = Json::array();
  for (const auto& [key, g] : groups) {
    const auto& [alpha, doubleSided, textured] = key;
    list.push_back({{"alphaMode", alphaName(AlphaMode(alpha))},
                    {"doubleSided", doubleSided},
                    {"textured", textured},
                    {"materials", std::vector<int>(g.materials.begin(), g.materials.end())},
                    {"primitives", g.primitives},
                    {"triangles", g.triangles}});
  }
  table["materialGroups"] = list;
  if (!scene.extensions.is_object()) scene.extensions = Json::object();
  scene.extensions[kGpuDrivenExtension] = table;
  if (std::find(scene.extensionsUsed.begin(), scene.extensionsUsed.end(), kGpuDrivenExtension) ==
      scene.extensionsUsed.end())
    scene.extensionsUsed.push_back(kGpuDrivenExtension);
  return table;
}

}  // namespace toonbake
