// How far a cel band boundary moves when N·L is computed per vertex and
// interpolated instead of computed per pixel from the interpolated normal.
//
// For each triangle with NORMAL, at barycentric lattice points inside it
// (corners excluded: there both agree), for each light direction L:
//   pixel  f = dot(normalize(sum b_i n_i), L)    vertex  v = sum b_i dot(n_i, L)
// A band boundary of the material (f = t, t = j / bands - bandShift) passing
// there is displaced, to first order, by |f - v| / |grad v| along the
// surface, capped at the triangle's longest edge (beyond that the per-vertex
// band edge has left the triangle). The result is the max over the samples
// and lights where f lies within 0.1 of a threshold (where a boundary runs for
// that light or one close to it), in mesh units. Deterministic (fixed lattice
// and lights). Cost: the triangles are visited longest edge first, and the
// rest skipped once no edge left is longer than the maximum (the cap), and a
// flat-shaded face (one normal at its corners) at once; neither changes the
// maximum.
// Changes nothing. Triangles without NORMAL are not counted (hasNormals false).
#pragma once

#include <array>
#include <vector>

#include "scene/scene.h"

namespace toonbake {

using Direction = std::array<double, 3>;

// n directions spread over the sphere (Fibonacci lattice), unit length.
std::vector<Direction> sphereDirections(int n);

struct BandError {
  double displacement = 0;  // max, mesh units
  bool hasNormals = false;  // false: no triangle primitive had NORMAL
  size_t samples = 0;
};

// The N·L values where the mesh's materials change band: for each
// TOONBAKE_materials_toon "cel" material j / bands - bandShift (j = 1 ..
// bands - 1), inside (-1, 1); "unlit" adds none; a primitive without a toon
// material uses the toon defaults (3 bands, shift 0). Sorted, unique.
std::vector<double> bandThresholds(const Scene& scene, const Mesh& mesh);

// subdivision: lattice subdivision (2 to 16); reduced automatically so that
// triangles x points x lights stays under `budget` evaluations.
BandError celBandError(const Mesh& mesh, const std::vector<Direction>& lights, const std::vector<double>& thresholds,
                       int subdivision = 4, double budget = 4e7);

}  // namespace toonbake
