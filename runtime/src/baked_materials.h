// Materials, textures, samplers and images for the runtime loader.
//   readMaterials: TOONBAKE_materials_toon per the schema (unknown enum values,
//     wrong types, non-finite numbers, bad texture indices refused); a material
//     without the extension gets the PBR rule's defaults from its base colour,
//     so un-baked files still render (flagged fromExtension = false).
//   readImages: PNG / JPEG through stb_image, each bounded by maxImagePixels;
//     an image that does not decode is an error naming it.
#pragma once

#include "baked_accessors.h"

namespace toonbake::rt {

void readSamplersTexturesImages(const JsonReader& reader, const Json& document, BakedScene& scene,
                                const LoadOptions& options);
void readMaterials(const JsonReader& reader, const Json& document, BakedScene& scene);

}  // namespace toonbake::rt
