// Position welding for outline normals: which vertices of one mesh are the
// same point, so that the smoothed normal never tears at a UV seam, a hard
// edge or a material boundary.
//
// Changes nothing in the Scene; it only computes a cluster id per vertex.
// Two vertices weld when they are in the same group (callers put skinned and
// rigid geometry in different groups: never weld across skins) and every
// coordinate differs by at most `tolerance` (Chebyshev distance); welding is
// the transitive closure of that relation (union-find), so the result does
// not depend on vertex order. tolerance = max(relative * largest bbox extent,
// 2^-22 * largest |coordinate|): relative to the mesh, never absolute, and
// never below ~2 float ulps of the coordinates, so vertices 1 ulp apart weld
// far from the origin too. relative == 0 welds bit-identical positions only.
// Refuses nothing: non-finite positions (NaN/Inf) never weld and stay alone.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace toonbake {

// The default relative tolerance (outline normals, and the LOD simplifier's
// seam detection): 2^-20 of the largest bbox extent.
inline constexpr double kDefaultWeldTolerance = 0x1p-20;

struct WeldResult {
  std::vector<uint32_t> cluster;      // per vertex: 0..clusterCount-1, numbered by first vertex
  std::vector<uint32_t> firstVertex;  // per cluster: its lowest vertex index (the canonical position)
  double tolerance = 0;               // the absolute tolerance used
  size_t nonFinite = 0;               // vertices with a NaN/Inf coordinate (never welded)
  size_t clusterCount() const { return firstVertex.size(); }
};

// xyz: 3 floats per vertex. group: one id per vertex, or nullptr (all one group).
WeldResult weldPositions(const float* xyz, size_t count, const uint8_t* group, double relativeTolerance);

// The absolute tolerance weldPositions uses for these positions.
double weldTolerance(const float* xyz, size_t count, double relativeTolerance);

}  // namespace toonbake
