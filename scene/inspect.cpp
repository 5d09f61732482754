#include "scene/inspect.h"

#include <fmt/format.h>

#include "scene/scene_ops.h"

namespace toonbake {

InspectFigures inspectScene(const Scene& scene) {
  InspectFigures f;
  f.nodes = scene.nodes.size();
  f.meshes = scene.meshes.size();
  for (const Mesh& m : scene.meshes) f.primitives += m.primitives.size();
  f.materials = scene.materials.size();
  f.textures = scene.textures.size();
  f.images = scene.images.size();
  f.extensionsUsed = scene.extensionsUsed;
  f.extensionsRequired = scene.extensionsRequired;
  std::set<std::string> variants;
  auto variantOf = [&](const Node& node, const Primitive& p) {
    std::string v = std::to_string(int(p.mode == PrimitiveMode::Triangles ? 4 : int(p.mode)));
    if (p.material >= 0 && size_t(p.material) < scene.materials.size()) {
      const Material& m = scene.materials[size_t(p.material)];
      v += "a" + std::to_string(int(m.alphaMode)) + (m.doubleSided ? "d" : "") +
           (m.baseColorTexture.texture >= 0 ? "t" : "");
      if (m.extensions.is_object()) {
        if (m.extensions.contains("KHR_materials_unlit")) v += "u";
        const Json& toon = m.extensions.value("TOONBAKE_materials_toon", Json::object());
        if (toon.is_object() && toon.contains("outline") && toon["outline"].is_object() &&
            toon["outline"].value("mode", "") == "hull")
          v += "h";
      }
    }
    if (node.skin >= 0) v += "s";
    if (!p.targets.empty()) v += "m";
    if (!node.instanceAttributes.empty()) v += "i";
    return v;
  };
  forEachDrawnNode(scene, [&](int n) {
    const Node& node = scene.nodes[size_t(n)];
    if (node.mesh < 0) return;
    const size_t instances = instanceCount(node);
    for (const Primitive& p : scene.meshes[size_t(node.mesh)].primitives) {
      ++f.drawCalls;
      variants.insert(variantOf(node, p));
      if (p.mode == PrimitiveMode::Triangles) f.triangles += p.elementCount() / 3 * instances;
      f.vertices += p.vertexCount() * instances;
    }
  });
  f.pipelines = variants.size();
  return f;
}

Json figuresToJson(const InspectFigures& f) {
  Json j = Json::object();
  j["nodes"] = f.nodes;
  j["meshes"] = f.meshes;
  j["primitives"] = f.primitives;
  j["drawCalls"] = f.drawCalls;
  j["pipelines"] = f.pipelines;
  j["materials"] = f.materials;
  j["textures"] = f.textures;
  j["images"] = f.images;
  j["triangles"] = f.triangles;
  j["vertices"] = f.vertices;
  j["extensionsUsed"] = f.extensionsUsed;
  j["extensionsRequired"] = f.extensionsRequired;
  return j;
}

namespace {
std::string joinNames(const std::vector<std::string>& names) {
  if (names.empty()) return "-";
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

struct Row {
  const char* label;
  size_t InspectFigures::*field;
};
constexpr Row kRows[] = {
    {"nodes", &InspectFigures::nodes},           {"meshes", &InspectFigures::meshes},
    {"primitives", &InspectFigures::primitives}, {"drawCalls", &InspectFigures::drawCalls},
    {"pipelines", &InspectFigures::pipelines},   {"materials", &InspectFigures::materials},
    {"textures", &InspectFigures::textures},     {"images", &InspectFigures::images},
    {"triangles", &InspectFigures::triangles},   {"vertices", &InspectFigures::vertices},
};
}  // namespace

std::string formatFigures(const InspectFigures& f) {
  std::string s;
  for (const Row& r : kRows) s += fmt::format("{:<20}{}\n", r.label, f.*r.field);
  s += fmt::format("{:<20}{}\n", "extensionsUsed", joinNames(f.extensionsUsed));
  s += fmt::format("{:<20}{}\n", "extensionsRequired", joinNames(f.extensionsRequired));
  return s;
}

std::string formatComparison(const InspectFigures& before, const InspectFigures& after) {
  std::string s = fmt::format("{:<20}{:>12}{:>12}{:>14}\n", "", "before", "after", "after/before");
  for (const Row& r : kRows) {
    const size_t b = before.*r.field, a = after.*r.field;
    const std::string ratio = b ? fmt::format("{:.3f}", double(a) / double(b)) : "-";
    s += fmt::format("{:<20}{:>12}{:>12}{:>14}\n", r.label, b, a, ratio);
  }
  s += fmt::format("{:<20}{}\n", "extensionsUsed",
                   joinNames(before.extensionsUsed) + "  ->  " + joinNames(after.extensionsUsed));
  s += fmt::format("{:<20}{}\n", "extensionsRequired",
                   joinNames(before.extensionsRequired) + "  ->  " + joinNames(after.extensionsRequired));
  return s;
}

}  // namespace toonbake
