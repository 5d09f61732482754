// PBR metallic-roughness (or KHR_materials_unlit) → ToonMaterial.
//
// Changes nothing in the Scene; returns the toon material. The rules, each in
// docs/toon-materials.md and tested in toon_material_test:
//   base        = baseColorFactor / baseColorTexture (alpha kept, also 0)
//   shade       = base.rgb * shadeTint, tint (0.6, 0.55, 0.75) in linear space
//                 (darker, shifted towards blue); the base texture again
//   occlusion   = occlusionTexture darkens the shade term (strength kept)
//   rim power   = 8 - 6 * roughness        (smooth: thin rim, rough: broad)
//   rim strength= 0.25 * (1 - roughness) + 0.25 * metallic
//   rim colour  = mix(white, base.rgb, metallic)
//   emissive    = emissiveFactor, KHR_materials_emissive_strength, texture
//   unlit       = KHR_materials_unlit → shading "unlit", no bands, no rim
//   bands 3, softness 0, shift 0, ambient floor 0.1, outline screen 0.002 black
// Refuses nothing: every glTF material converts. metallicRoughnessTexture is
// not sampled (the rim uses the factors only).
#include <algorithm>

#include "material/toon_materials.h"

namespace toonbake {

namespace {
constexpr std::array<float, 3> kShadeTint = {0.6f, 0.55f, 0.75f};

std::array<float, 3> mulTint(const std::array<float, 4>& base, const std::array<float, 3>& tint) {
  return {std::clamp(base[0] * tint[0], 0.0f, 1.0f), std::clamp(base[1] * tint[1], 0.0f, 1.0f),
          std::clamp(base[2] * tint[2], 0.0f, 1.0f)};
}
}  // namespace

void deriveMToonShading(ToonMaterial& t) {
  // The cel steps rise between N·L = 1/b and (b-1)/b, each edge widened by
  // softness/(2b); MToon's single ramp spans the same interval.
  const float b = float(std::max(t.bands, 1));
  const float lo = 1.0f / b - t.bandSoftness / (2 * b) - t.bandShift;
  const float hi = (b - 1) / b + t.bandSoftness / (2 * b) - t.bandShift;
  t.shadingToony = std::clamp(1.0f - (hi - lo) / 2.0f, 0.0f, 1.0f);
  t.shadingShift = std::clamp(-(lo + hi) / 2.0f, -1.0f, 1.0f);
}

void applyOverride(ToonMaterial& t, const ToonOverride& o) {
  if (o.bands) t.bands = *o.bands;
  if (o.bandSoftness) t.bandSoftness = *o.bandSoftness;
  if (o.bandShift) t.bandShift = *o.bandShift;
  if (o.ambientFloor) t.ambientFloor = *o.ambientFloor;
  if (o.shadeTint) t.shadeColorFactor = mulTint(t.baseColorFactor, *o.shadeTint);
  if (o.shadeColor) t.shadeColorFactor = *o.shadeColor;
  if (o.rimColor) t.rimColor = *o.rimColor;
  if (o.rimPower) t.rimPower = *o.rimPower;
  if (o.rimStrength) t.rimStrength = *o.rimStrength;
  if (o.outlineMode) t.outlineMode = *o.outlineMode;
  if (o.outlineWidth) t.outlineWidth = *o.outlineWidth;
  if (o.outlineColor) t.outlineColor = *o.outlineColor;
  if (o.bands || o.bandSoftness || o.bandShift) deriveMToonShading(t);
}

ToonMaterial toonFromPbr(const Material& m, const ToonOverride& defaults) {
  ToonMaterial t;
  const bool unlit = m.extensions.is_object() && m.extensions.contains("KHR_materials_unlit");
  t.source = unlit ? "unlit" : "pbr";
  t.unlit = unlit;
  t.baseColorFactor = m.baseColorFactor;
  t.baseColorTexture = m.baseColorTexture;
  t.shadeColorFactor = mulTint(m.baseColorFactor, kShadeTint);
  t.shadeTexture = m.baseColorTexture;
  t.shadeOcclusionTexture = m.occlusionTexture;

  const float metallic = std::clamp(m.metallicFactor, 0.0f, 1.0f);
  const float roughness = std::clamp(m.roughnessFactor, 0.0f, 1.0f);
  t.rimPower = 8.0f - 6.0f * roughness;
  t.rimStrength = 0.25f * (1.0f - roughness) + 0.25f * metallic;
  for (int c = 0; c < 3; ++c) t.rimColor[size_t(c)] = 1.0f + (m.baseColorFactor[size_t(c)] - 1.0f) * metallic;
  t.rimLightingMix = 1.0f;

  t.emissiveFactor = m.emissiveFactor;
  t.emissiveTexture = m.emissiveTexture;
  if (m.extensions.is_object()) {
    auto it = m.extensions.find("KHR_materials_emissive_strength");
    if (it != m.extensions.end() && it->is_object()) {
      auto s = it->find("emissiveStrength");
      if (s != it->end() && s->is_number()) t.emissiveStrength = s->get<float>();
    }
  }
  t.alphaMode = m.alphaMode;
  t.alphaCutoff = m.alphaCutoff;
  t.doubleSided = m.doubleSided;
  if (unlit) {
    t.rimStrength = 0;
    t.shadeColorFactor = {t.baseColorFactor[0], t.baseColorFactor[1], t.baseColorFactor[2]};
    t.ambientFloor = 1;
  }
  deriveMToonShading(t);
  applyOverride(t, defaults);
  return t;
}

}  // namespace toonbake
