// Symmetric sampled Hausdorff distance between two triangle meshes: a lower
// bound, the seed of the certified bound the LOD levels are judged by
// (hausdorff_bound.h), and the benchmark's metric for the peers.
//
// Samples on each surface: every referenced vertex once, the centroid of
// every triangle longer than half the sample spacing, and a barycentric lattice inside triangles longer than the sample
// spacing (n = ceil(longest edge / spacing) subdivisions, at most 8; the spacing
// grows by 1.5x until each side has at most 200,000 lattice points). No
// random numbers: the same meshes give the same bits. Each sample's distance
// to the other surface is exact (closest point on triangle, double precision)
// through a uniform grid; the result is max over both directions. Degenerate
// triangles (zero area) still count as their edges. Changes nothing.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "mesh/triangle_grid.h"

namespace toonbake {

struct HausdorffResult {
  double distance = 0;  // symmetric: max(forward, backward), in the soups' units
  double forward = 0;   // max over samples of a of the distance to b
  double backward = 0;  // max over samples of b of the distance to a
  size_t samples = 0;   // both directions together
};

// spacing <= 0: 1/128 of a's bounding-box diagonal. threads: 0 = hardware
// threads; the result is identical for any count (a max is order-free).
HausdorffResult sampledHausdorff(const TriangleSoup& a, const TriangleSoup& b, double spacing = 0, int threads = 1);

// The same with a's search grid built once, for measuring many levels
// against one LOD0. `a` must outlive the returned object.
struct PreparedSurface {
  const TriangleSoup* soup = nullptr;
  TriangleGrid grid;
};
struct PreparedSurfaceDeleter {
  void operator()(PreparedSurface* p) const;
};
std::unique_ptr<PreparedSurface, PreparedSurfaceDeleter> prepareSurface(const TriangleSoup& a);
HausdorffResult sampledHausdorff(const PreparedSurface& a, const TriangleSoup& b, double spacing = 0, int threads = 1);
// Both grids built already (the certified bound reuses b's).
HausdorffResult sampledHausdorff(const PreparedSurface& a, const PreparedSurface& b, double spacing, int threads);

// Every triangle on a lattice of `spacing` (no subdivision cap, no global
// budget: the gap between samples is at most `spacing`, so the result is at
// most spacing / sqrt(3) below the true distance). For independent checks.
HausdorffResult denseSampledHausdorff(const TriangleSoup& a, const TriangleSoup& b, double spacing, int threads = 1);

}  // namespace toonbake
