#include "mesh/outline_selection.h"

namespace toonbake {

namespace {

const Json* member(const Json& j, const char* key) {
  if (!j.is_object()) return nullptr;
  auto it = j.find(key);
  return it == j.end() ? nullptr : &*it;
}

// VRM 0.x keeps MToon parameters in VRM.materialProperties, matched to
// materials by name (UniVRM's rule), else by position.
const Json* vrm0Properties(const Scene& scene, int material) {
  const Json* vrm = member(scene.extensions, "VRM");
  const Json* props = vrm ? member(*vrm, "materialProperties") : nullptr;
  if (!props || !props->is_array()) return nullptr;
  const std::string& name = scene.materials[size_t(material)].name;
  if (!name.empty())
    for (const Json& p : *props) {
      const Json* n = member(p, "name");
      if (n && n->is_string() && n->get<std::string>() == name) return &p;
    }
  return size_t(material) < props->size() ? &(*props)[size_t(material)] : nullptr;
}

}  // namespace

bool materialHasHullOutline(const Scene& scene, int material) {
  if (material < 0 || size_t(material) >= scene.materials.size()) return false;
  const Material& m = scene.materials[size_t(material)];
  if (const Json* toon = member(m.extensions, "TOONBAKE_materials_toon")) {
    const Json* outline = member(*toon, "outline");
    const Json* mode = outline ? member(*outline, "mode") : nullptr;
    if (mode && mode->is_string() && mode->get<std::string>() == "hull") return true;
  }
  if (const Json* mtoon = member(m.extensions, "VRMC_materials_mtoon")) {
    const Json* mode = member(*mtoon, "outlineWidthMode");
    if (mode && mode->is_string() && mode->get<std::string>() != "none") return true;
  }
  if (const Json* p = vrm0Properties(scene, material)) {
    const Json* shader = member(*p, "shader");
    const Json* floats = member(*p, "floatProperties");
    const Json* mode = floats ? member(*floats, "_OutlineWidthMode") : nullptr;
    if (shader && shader->is_string() && shader->get<std::string>() == "VRM/MToon" && mode && mode->is_number() &&
        mode->get<double>() > 0)
      return true;
  }
  return false;
}

std::vector<bool> meshesWithHullOutline(const Scene& scene) {
  std::vector<bool> out(scene.meshes.size(), false);
  for (size_t i = 0; i < scene.meshes.size(); ++i)
    for (const Primitive& p : scene.meshes[i].primitives)
      if (p.mode == PrimitiveMode::Triangles && materialHasHullOutline(scene, p.material)) out[i] = true;
  return out;
}

}  // namespace toonbake
