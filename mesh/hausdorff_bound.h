// A certified bound on the symmetric Hausdorff distance between two triangle
// meshes: the LOD error every level is judged by. Never below the true
// distance, and at most `tolerance` (relative) above it, plus an absolute
// slack: 1e-6 of the meshes' bounding-box diagonal, or more if the caller
// says what is too small to matter (the LOD chain: 0.01 px at the nearest
// viewing distance).
//
// Why a bound and not samples: a lattice of samples misses the farthest point
// of a long triangle (2CylinderEngine's levels were under-reported by up to
// 15.6 % by the sampled metric), and no fixed density is both cheap and safe.
//
// How: the distance from a point p to one fixed triangle t is convex in p, so
// over a (sub-)triangle T its maximum is at a corner; and d(p, S) <= d(p, t)
// for any t of the surface S. So for T and any candidate t,
// max over p in T of d(p, S) <= max over T's corners of d(corner, t): an
// upper bound. Candidates are the triangles found nearest to T's corners and
// centroid. And d(., S) is 1-Lipschitz, so d(q, S) plus q's distance to T's
// farthest corner bounds it too (q a corner or the centroid); the smaller
// bound is kept. The largest exact point distance seen is the lower bound. A
// (sub-)triangle whose upper bound exceeds (1 + tolerance) x the lower bound
// is split in four at its edge midpoints, until it does not or it has used
// its budget (then the triangle is sampled on a lattice of bounded gap
// instead, and `unrefined` counts it).
//
// Cost: every vertex is searched once (exactly), every triangle's centroid
// once; then only the triangles whose first bound could exceed the maximum
// are refined, largest bound first, so the lower bound that settles all the
// others comes from the farthest ones (hausdorff_bound.cpp, directedBound).
// The second direction (b's points) settles against the first direction's
// lower bound as well, and its searches stop early at half of it: a side far
// below the other is not measured to its own tolerance.
// Deterministic for any thread count: the searches are exact or stop at a
// threshold fixed before they start, and refinement runs in waves of a fixed
// size against the lower bound at the start of the wave.
#pragma once

#include <cstddef>

#include "mesh/hausdorff.h"

namespace toonbake {

struct HausdorffBound {
  double upper = 0;     // >= the true symmetric Hausdorff distance
  double lower = 0;     // <= it: the farthest exactly measured point
  double forward = 0;   // upper bound for a's points to b, within the tolerance of its own distance
  // Upper bound for b's points to a, measured second: where it is below the
  // forward lower bound it is only bounded to the tolerance of that (the
  // symmetric distance needs no more), so it need not be tight.
  double backward = 0;
  size_t points = 0;    // point-to-surface distances evaluated, both directions
  size_t cells = 0;     // (sub-)triangles bounded, both directions
  size_t unrefined = 0;  // triangles not settled within their budget: sampled on a bounded-gap lattice instead
  size_t flush = 0;      // triangles lying on the other surface (see hausdorff_bound.cpp): not certified
};

// tolerance: relative gap allowed between upper and lower (0.01 = 1 %);
// absolute: the absolute gap allowed (in the soups' units; at least 1e-6 of
// the diagonal). threads: 0 = hardware threads.
HausdorffBound hausdorffBound(const PreparedSurface& a, const TriangleSoup& b, double tolerance = 0.01,
                              int threads = 1, double absolute = 0);
HausdorffBound hausdorffBound(const TriangleSoup& a, const TriangleSoup& b, double tolerance = 0.01, int threads = 1,
                              double absolute = 0);

}  // namespace toonbake
