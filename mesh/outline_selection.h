// Which meshes need outline normals in `auto` mode: those drawn with a
// material that has an inverted-hull outline. Reads the Scene only.
//
// A material has a hull outline when any of these holds:
//   - extensions.TOONBAKE_materials_toon.outline.mode == "hull" (our toon
//     material pass);
//   - extensions.VRMC_materials_mtoon.outlineWidthMode is present and not
//     "none" (VRM 1.0 MToon; the default is "none");
//   - VRM 0.x: the root extension VRM.materialProperties entry for it (same
//     name, else the same index) has shader "VRM/MToon" and
//     floatProperties._OutlineWidthMode > 0.
#pragma once

#include <vector>

#include "scene/scene.h"

namespace toonbake {

bool materialHasHullOutline(const Scene& scene, int material);

// Per mesh: true when any of its triangle primitives uses such a material.
std::vector<bool> meshesWithHullOutline(const Scene& scene);

}  // namespace toonbake
