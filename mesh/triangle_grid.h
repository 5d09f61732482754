// Nearest-triangle queries over one triangle soup: the exact point-triangle
// distance and a uniform grid of the triangles' bounding boxes, shared by the
// sampled Hausdorff distance (hausdorff.h) and its certified bound
// (hausdorff_bound.h).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <vector>

#include "scene/math.h"

namespace toonbake {

// Positions (xyz per vertex) and a triangle list; what the metrics need.
struct TriangleSoup {
  std::vector<float> positions;
  std::vector<uint32_t> indices;
  size_t triangleCount() const { return indices.size() / 3; }
};

glm::dvec3 soupVertex(const TriangleSoup& s, uint32_t i);

// Squared distance from p to triangle abc, in double (closest point by
// Voronoi regions); a zero-area triangle counts as its edges.
double triangleDistanceSq(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c);

struct TriangleGrid;
// triangleDistanceSq to the grid's triangle t (the same bits, its zero-area
// test made when the grid was built).
double gridTriangleDistanceSq(const TriangleGrid& g, size_t t, const glm::dvec3& p);

// Triangles of one soup binned by bounding box into a uniform grid, cells
// about an average triangle's size (at most 512 per axis).
struct TriangleGrid {
  const TriangleSoup* soup = nullptr;
  glm::dvec3 origin{0.0};
  double cell = 1;
  std::array<int, 3> dims{1, 1, 1};
  std::vector<uint32_t> start;  // CSR over cells
  std::vector<uint32_t> items;
  std::vector<double> boxes;  // per triangle: lo xyz, hi xyz (cheap rejection before the exact test)
  // Per triangle its corners in double, in order: the exact test reads them
  // without the index and float conversions (a fifth of a search's time).
  std::vector<glm::dvec3> corners;
  const glm::dvec3* triangle(size_t t) const { return &corners[3 * t]; }
  // Per triangle whether triangleDistanceSq takes it as its edges (zero
  // area): tested once here, not on every distance.
  std::vector<uint8_t> edgesOnly;
  // Per triangle its plane: unit normal and offset (dot(n, p) + w is the
  // signed distance); zero for a zero-area triangle.
  std::vector<glm::dvec4> planes;
  double planeSlack = 0;  // subtracted from a plane distance before it rejects a triangle (rounding)
  double meanTriangleArea = 0;
  // Vertex fans, for bounds over a region around a vertex: vertices welded by
  // exact position (weld[v] = the first vertex at that position); for each
  // welded vertex whose triangles close one fan around it (every edge at it
  // shared by exactly two of them, windings consistent) and project one to
  // one around the fan's mean normal (fanAxis[v]: each turn from one rim
  // vertex to the next positive and below 180 degrees, one full turn in
  // all), the rim vertices in order: the fan's triangles are (v, rim[i],
  // rim[i + 1]) (fanStart is CSR over welded vertices; an empty range: no
  // such fan, e.g. a border or non-manifold vertex).
  std::vector<uint32_t> weld;
  std::vector<uint32_t> weldSlots;  // open addressing over the positions' bits: weldedVertexAt
  // The triangles at each welded vertex (CSR over vertices; empty ranges
  // for vertices welded into another and for unused ones).
  std::vector<uint32_t> incidentStart;
  std::vector<uint32_t> incident;
  std::vector<uint32_t> fanStart;
  std::vector<uint32_t> fanRim;
  std::vector<glm::dvec3> fanAxis;

  size_t cellIndex(int x, int y, int z) const {
    return (size_t(z) * size_t(dims[1]) + size_t(y)) * size_t(dims[0]) + size_t(x);
  }
  int clampCell(double v, int axis) const {
    const double c = std::floor((v - origin[axis]) / cell);
    return int(std::clamp(c, 0.0, double(dims[size_t(axis)] - 1)));
  }
};

TriangleGrid buildTriangleGrid(const TriangleSoup& s);

// The welded vertex of the grid's soup at exactly this position (3 floats,
// compared bit for bit), or UINT32_MAX: how a level's vertex, which is an
// LOD0 vertex bit for bit, finds itself on the other surface.
uint32_t weldedVertexAt(const TriangleGrid& g, const float* position);

struct NearestTriangle {
  double distanceSq = HUGE_VAL;
  uint32_t triangle = UINT32_MAX;  // UINT32_MAX: the soup has no triangles
};

// The triangle nearest to p and its squared distance, searched in rings of
// cells around p's cell. With enough > 0 the search stops at the first
// triangle within `enough` (then the answer is some triangle that close, not
// necessarily the nearest): a running maximum over many points only needs
// to know that a point is no farther than the maximum so far.
// hints: triangles tried before the grid (those found for nearby points):
// one within `enough` answers at once, and the nearest of them prunes the
// grid's triangles by their boxes. The distance found is the same with or
// without hints; only which of several triangles at `enough` or at the same
// distance is returned may differ.
NearestTriangle nearestTriangle(const TriangleGrid& g, const glm::dvec3& p, double enough,
                                std::initializer_list<uint32_t> hints = {});

}  // namespace toonbake
