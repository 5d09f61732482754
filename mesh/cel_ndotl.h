// The `_CEL_NDOTL` vertex attribute: N·L of a static key light baked per
// vertex, so a vertex-cel level needs no lighting math at all.
//
// Changes: adds (or replaces) `_CEL_NDOTL` (SCALAR float, in [-1, 1]) on each
// triangle primitive with NORMAL: dot(normalize(NORMAL), lightInMeshSpace).
// Refuses nothing; primitives without NORMAL are left alone (and counted).
// The light direction is the unit vector towards the light, in mesh space.
#pragma once

#include "mesh/cel_band_error.h"
#include "scene/scene.h"

namespace toonbake {

struct CelNdotlStats {
  size_t vertices = 0;           // values written
  size_t primitivesWithout = 0;  // triangle primitives without NORMAL
};

CelNdotlStats bakeCelNdotl(Mesh& mesh, const Direction& lightInMeshSpace);

}  // namespace toonbake
