// The toon material model, its options, and its canonical identity.
//
// One ToonMaterial per glTF material, written as the material extension
// TOONBAKE_materials_toon (schema:
// docs/extensions/TOONBAKE_materials_toon.schema.json). The runtime shades it as
//
//   lit   = baseColorFactor * baseColorTexture
//   shade = shadeColorFactor * shadeTexture * mix(1, occlusion, strength)
//   cel   = floor(saturate(N·L + bandShift) * bands) / bands   (edges widened by bandSoftness)
//   color = mix(shade, lit, max(cel, ambientFloor)) + rim + emissive
//   rim   = rimColor * rimStrength * pow(saturate(1 - N·V + rimLift), rimPower)
//
// A COLOR_0 vertex colour multiplies both lit and shade (and alpha), as glTF's
// vertex colour multiplies the base colour. Material families carry each
// member's colour in a palette texture and, when their rims differ, its
// rimColor * rimStrength and rimPower in the palette's lower half
// (rim.paletteTexture / paletteOffset / paletteScale); files baked before
// 2026-12-22 carry them per vertex (rim.vertexAttribute "_TOON_RIM").
//
// An unlit toon material (KHR_materials_unlit) is `lit` only. shadingShift /
// shadingToony are the VRMC_materials_mtoon 1.0 equivalents: kept as given by
// an MToon source, derived from the bands otherwise (docs/toon-materials.md).
//
// Identity: canonicalKey() is a 16-hex-digit FNV-1a 64 of the extension JSON
// without its "key" member; two toon materials with the same key render the
// same. The batching pass groups by it.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "scene/error.h"
#include "scene/fnv1a.h"
#include "scene/scene.h"

namespace toonbake {

inline constexpr const char* kToonExtension = "TOONBAKE_materials_toon";
inline constexpr const char* kMToonExtension = "VRMC_materials_mtoon";
// Per-vertex rim (files baked before 2026-12-22; families now use the
// palette): VEC4, rim colour x strength in xyz, power in w; used when
// rim.vertexAttribute names it.
inline constexpr const char* kToonRimSemantic = "_TOON_RIM";

enum class OutlineMode { None, Screen, Hull };  // "none", "screen", "hull"

const char* outlineModeName(OutlineMode mode);

struct ToonMaterial {
  std::string source = "pbr";  // "pbr", "unlit", "mtoon1", "vrm0"
  bool unlit = false;

  std::array<float, 4> baseColorFactor = {1, 1, 1, 1};
  TextureRef baseColorTexture;
  std::array<float, 3> shadeColorFactor = {0, 0, 0};
  TextureRef shadeTexture;           // usually the base colour texture again
  TextureRef shadeOcclusionTexture;  // glTF occlusionTexture (scale = strength)

  int bands = 3;
  float bandSoftness = 0;  // 0 = hard steps; width of each step edge in bands (0..1)
  float bandShift = 0;     // added to N·L before quantizing
  float ambientFloor = 0.1f;
  float shadingShift = -0.5f;  // MToon 1.0 shadingShiftFactor equivalent
  float shadingToony = 5.0f / 6.0f;

  std::array<float, 3> rimColor = {1, 1, 1};
  float rimPower = 5;
  float rimStrength = 0;
  float rimLift = 0;
  float rimLightingMix = 1;

  OutlineMode outlineMode = OutlineMode::Screen;
  float outlineWidth = 0.002f;  // hull: metres; screen: fraction of screen height
  // A hull whose width is in screen units (normalized device coordinates),
  // as MToon's screenCoordinates and VRM 0.x _OutlineWidthMode 2: still an
  // inverted hull, pushed out the same on screen at any distance, not our
  // screen-space pass.
  bool outlineWidthInScreen = false;
  std::array<float, 3> outlineColor = {0, 0, 0};
  float outlineLightingMix = 0;
  TextureRef outlineWidthTexture;

  std::array<float, 3> emissiveFactor = {0, 0, 0};
  float emissiveStrength = 1;
  TextureRef emissiveTexture;

  AlphaMode alphaMode = AlphaMode::Opaque;
  float alphaCutoff = 0.5f;
  bool doubleSided = false;

  // MToon 1.0 fields the toon model does not shade (matcap, UV animation,
  // rim mask, GI equalization, render queue, shading-shift texture, ...),
  // carried verbatim so VRMC_materials_mtoon output keeps them.
  Json mtoonPassthrough = Json::object();
};

// A partial toon material: what a config entry sets. Unset fields keep the
// converted value.
struct ToonOverride {
  std::optional<int> bands;
  std::optional<float> bandSoftness, bandShift, ambientFloor;
  std::optional<std::array<float, 3>> shadeColor;  // absolute shade colour factor
  std::optional<std::array<float, 3>> shadeTint;   // shade = base * tint (PBR rule)
  std::optional<std::array<float, 3>> rimColor;
  std::optional<float> rimPower, rimStrength;
  std::optional<OutlineMode> outlineMode;
  std::optional<float> outlineWidth;
  std::optional<std::array<float, 3>> outlineColor;
};

struct ToonMaterialRule {
  std::string match;  // glob over the material name: '*', '?', [abc]
  ToonOverride values;
};

struct ToonOptions {
  // Applied to materials converted from PBR / unlit before the rules.
  ToonOverride defaults;
  // Applied in order to every material (MToon sources too) whose name matches.
  std::vector<ToonMaterialRule> rules;
  int maxTextureSize = 0;  // 0: keep sizes; N: fit inside N x N
  bool allowMissingTextures = false;
  bool dedupMaterials = true;
  bool dedupImages = true;
  int threads = 0;      // image decoding/resizing; 0: all cores. The output is the same for any count.
  bool enabled = true;  // --no-toon-materials turns the pass off
};

// The TOONBAKE_materials_toon JSON (every field written, fixed order,
// floats at their shortest round-trip decimal), including "key".
Json toonToJson(const ToonMaterial& toon);
// 16 lowercase hex digits: FNV-1a 64 over toonToJson() without "key".
std::string canonicalKey(const ToonMaterial& toon);
// The same key for an already written extension object (its "key" ignored),
// for passes that edit the JSON in place (material families).
std::string canonicalKeyOfJson(const Json& toonExtension);

// A float as the double with the same shortest decimal (0.1f → 0.1).
double tidy(float value);
Json textureRefToJson(const TextureRef& ref, const char* scaleName);
float srgbToLinear(float c);
float linearToSrgb(float c);
// glob with '*', '?' and [...] classes (no escapes), whole-string match.
bool globMatch(const std::string& pattern, const std::string& text);

}  // namespace toonbake
