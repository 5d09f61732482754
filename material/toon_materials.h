// The material pass and its transforms. Each lives in its own file with a
// doc comment saying what it changes and what it refuses:
//   pbr_to_toon.cpp     PBR / unlit material → ToonMaterial (conversion rules)
//   mtoon_interop.cpp   VRMC_materials_mtoon 1.0 and VRM 0.x MToon in, MToon 1.0 out
//   toon_config.cpp     --config parsing and per-material overrides
//   material_dedup.cpp  equal materials after conversion become one
//   texture_resize.cpp  images through the codec plugin (image_codec.h): validate, resize, dedup
//   toon_materials.cpp  convertMaterialsToToon(): the whole pass, in order
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "material/toon_model.h"

namespace toonbake {

// --- pbr_to_toon.cpp
// The PBR rules (docs/toon-materials.md). `defaults` replaces the rule's
// result field by field.
ToonMaterial toonFromPbr(const Material& material, const ToonOverride& defaults);
// shadingShift / shadingToony equivalent of bands, softness and shift.
void deriveMToonShading(ToonMaterial& toon);
// Applies set fields of `o` to `toon` (shadeTint multiplies the base colour).
void applyOverride(ToonMaterial& toon, const ToonOverride& o);

// --- mtoon_interop.cpp
// From a VRMC_materials_mtoon 1.0 object; MToon README defaults for absent fields.
ToonMaterial toonFromMToon1(const Material& material, const Json& mtoon);
// From a VRM 0.x materialProperties entry whose shader is "VRM/MToon".
ToonMaterial toonFromVrm0(const Material& material, const Json& properties);
// The closest VRMC_materials_mtoon 1.0 object (every field written).
Json mtoon1FromToon(const ToonMaterial& toon);

// --- toon_config.cpp
ToonOptions parseToonConfig(const std::filesystem::path& file);
// displayName appears in errors (the config file's name).
ToonOptions parseToonConfigText(const std::string& text, const std::string& displayName);

// --- material_dedup.cpp
// Merges materials whose written JSON (name aside) is equal; keeps the first,
// remaps primitives and KHR_materials_variants mappings. Refuses (returns 0
// with a note) when something else indexes materials: a VRM / VRMC_vrm root
// extension or a KHR_animation_pointer channel.
int dedupMaterials(Scene& scene, std::vector<std::string>& notes);
// The material as the writer would emit it, minus its name: the dedup identity.
Json materialIdentityJson(const Material& material);
// Rewrites Primitive::material and KHR_materials_variants mappings through
// remap (old index -> new index).
void remapMaterialIndices(Scene& scene, const std::vector<int>& remap);

// --- material_families.cpp
// Untextured toon materials differing only in colour factors become one
// material; the factors move into a palette texture. Returns {materialsBefore,
// materialsAfter, families, materialsMerged, primitivesTinted,
// mtoonRimApproximated, blocked, skipped?}.
Json mergeMaterialFamilies(Scene& scene);

// --- texture_atlas.cpp
struct AtlasOptions {
  // Largest atlas edge, pixels (power of two). 2048: a 4096² atlas is 64 MB
  // of RGBA8 on a headset before mips, and encoding one took 2 s of a 11 s
  // bake (the asset yard's two 2048² truck textures, half the atlas empty).
  int maxSize = 2048;
  int padding = 8;     // edge-dilated border per tile: bilinear + log2(padding) mip levels stay clean
};
// Toon materials differing only in their base-colour texture share one
// atlas. Returns {atlases:[{image,size,tiles,materials,padding,mipLevelsSafe}],
// materialsMerged, blocked:{reason:count}, skipped?}. Throws AssetError
// when the atlas cannot be encoded.
Json buildTextureAtlases(Scene& scene, const AtlasOptions& options);

// --- texture_resize.cpp
struct TextureReport {
  int imagesDecoded = 0;
  int imagesResized = 0;
  int imagesDeduplicated = 0;
  int imagesSkipped = 0;  // formats the codec does not read here (KTX2, ...)
  std::vector<std::string> warnings;
  Json resized = Json::array();  // {image, from:[w,h], to:[w,h]}
};
TextureReport processTextures(Scene& scene, const ToonOptions& options);

// --- toon_materials.cpp
// The pass: converts every material (adds TOONBAKE_materials_toon and
// VRMC_materials_mtoon, keeps the PBR fields as the fallback), dedups
// materials and images, resizes textures. Returns the report details:
// {materials, converted:{pbr,unlit,mtoon1,vrm0}, deduplicated,
//  textures:{decoded,resized,deduplicated,skipped,resizedImages}, notes, warnings}.
// Throws AssetError for a corrupt or missing image (unless allowed).
Json convertMaterialsToToon(Scene& scene, const ToonOptions& options);

}  // namespace toonbake
