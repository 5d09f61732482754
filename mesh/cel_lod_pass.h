// The cel-lod pass: LOD chains with measured errors, switch distances and
// per-vertex cel distances, written as MSFT_lod + TOONBAKE_lod on nodes
// (format: docs/cel-lod.md and docs/extensions/; algorithms in mesh/lod_chain.h).
//
// Changes: appends level meshes and level nodes (in no scene, no parent, the
// LOD0 node's local TRS, skin and instanceAttributes) and adds
// extensions.MSFT_lod, extensions.TOONBAKE_lod and extras.MSFT_screencoverage
// to each LOD0 node that gets a chain. LOD0 itself is never changed, so
// loaders that ignore the extensions show it. Refuses (reported per mesh, no
// chain): meshes with morph targets or without triangles, nodes that already
// have MSFT_lod or are a level of one, nodes whose extras is not an object,
// meshes no level of which would be selected in the view range.
//
// Static key light: the brightest KHR_lights_punctual directional light whose
// node and ancestors no animation channel targets (and no KHR_animation_pointer
// channel exists). For a mesh drawn by one rigid node without instance
// rotations, band error is measured for that light only (else over 32 fixed
// directions), and with `celNdotl` its levels that are vertex-cel somewhere in
// their range get `_CEL_NDOTL` (mesh/cel_ndotl.h); the report gives the
// vertices whose lighting math it saves and the largest |N·L| difference to
// the runtime's normal-matrix N·L.
#pragma once

#include <string>

#include "mesh/lod_chain.h"
#include "scene/scene.h"

namespace toonbake {

struct CelLodOptions {
  bool enabled = true;   // --no-lod turns it off
  double viewNear = -1;  // metres; < 0: from the scene (see defaultViewRange)
  double viewFar = -1;
  double pxThreshold = 1;      // geometric error allowed at a switch distance
  double bandPxThreshold = 1;  // band displacement allowed for per-vertex cel
  int maxLevels = 3;
  bool celNdotl = false;  // bake _CEL_NDOTL of the static key light on vertex-cel levels
  ScreenModel screen;     // default display: one Quest 2 eye, 1920 px, 90 deg
  int threads = 0;        // 0: hardware threads; output identical for any value
};

struct ViewRange {
  double nearMetres = 0, farMetres = 0;
};

// Default view range: near = 0.3 m (the closest a standing player's eye comes
// to a surface), far = the longest distance from an eye 1.6 m above the floor
// of the drawn scene's world bounds, anywhere over its footprint, to the
// bounds: sqrt(dx^2 + dz^2 + max(1.6, dy - 1.6)^2), at least 2 x near. An
// empty scene gives {0.3, 0.6}. Needs Node::world (computeWorldTransforms).
ViewRange defaultViewRange(const Scene& scene);

// Parses "NEAR,FAR" (metres, 0 <= NEAR < FAR, finite); false otherwise.
bool parseViewRange(const std::string& text, double& nearMetres, double& farMetres);

// Runs the pass; returns {"viewRange", "display", "chains": [per node: levels
// table], "skipped": [mesh, reason], "trials": [speed-against-error rows],
// totals}.
Json bakeCelLod(Scene& scene, const CelLodOptions& options);

// The "trials" of a cel-lod report as CSV (header + one row per simplification tried).
std::string celLodTrialsCsv(const Json& details);

}  // namespace toonbake
