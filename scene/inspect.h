// The figures `toonbake inspect` prints and the bake report records, computed
// from the Scene model. Draw calls follow docs/design-notes.md (the same as gltfpack -v's
// drawCount): every primitive of every mesh node reachable from the drawn
// scene, once per primitive even when instanced, MSFT_lod's highest level only.
#pragma once

#include <set>
#include <string>
#include <vector>

#include "scene/scene.h"

namespace toonbake {

struct InspectFigures {
  size_t nodes = 0;
  size_t meshes = 0;
  size_t primitives = 0;  // in all meshes, drawn or not
  size_t drawCalls = 0;
  // Distinct pipeline variants the drawn primitives need: one per combination
  // of topology, alpha mode, double-sidedness, base-colour texture, unlit,
  // hull outline, skin, morph targets and instancing (what a toon renderer
  // compiles a variant for). COLOR_0 and _TOON_RIM do not split variants: a
  // renderer feeds white / the material's rim when they are absent.
  size_t pipelines = 0;
  size_t materials = 0;
  size_t textures = 0;
  size_t images = 0;
  size_t triangles = 0;  // drawn per frame: instanced nodes count every instance
  size_t vertices = 0;   // likewise
  std::vector<std::string> extensionsUsed;
  std::vector<std::string> extensionsRequired;
};

InspectFigures inspectScene(const Scene& scene);

// Exactly the keys listed in InspectFigures, in that order.
Json figuresToJson(const InspectFigures& f);

// A human-readable listing; with `after`, a before/after table with ratios.
std::string formatFigures(const InspectFigures& f);
std::string formatComparison(const InspectFigures& before, const InspectFigures& after);

}  // namespace toonbake
