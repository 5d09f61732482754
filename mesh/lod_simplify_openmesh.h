// OpenMesh's Decimater (ModQuadric priority + ModNormalFlipping), positions
// only: the comparison simplifier for the benchmark (tests/bench/lod_bench.sh),
// beside meshoptimizer (lod_simplify.h) on the same meshes.
//
// Welds bit-identical positions, builds a half-edge TriMesh, and decimates to
// a face count. Refuses nothing, but faces OpenMesh cannot hold (complex
// edges, repeated corners) are left out of its mesh and counted; seam
// attributes are not kept (a half-edge vertex has one position and the
// benchmark compares geometry). Not used by the bake: the measured figures in
// docs/benchmarks.md ("Cel LOD") show meshoptimizer faster at equal or lower error.
#pragma once

#include "mesh/hausdorff.h"

namespace toonbake {

struct OpenMeshSimplified {
  TriangleSoup soup;
  size_t facesRefused = 0;  // input faces OpenMesh's half-edge mesh could not add
};

// maxNormalDeviationDeg > 0 also adds ModNormalDeviation (shading-aware:
// refuses collapses that turn a face normal by more than that).
OpenMeshSimplified simplifyWithOpenMesh(const TriangleSoup& input, size_t targetTriangles,
                                        double maxNormalDeviationDeg = 0);

}  // namespace toonbake
