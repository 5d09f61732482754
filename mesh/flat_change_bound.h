// A bound on the Hausdorff distance between two surfaces that differ only
// where flat regions were re-triangulated: what most LOD levels of a level's
// props are (a plank's faces, a barrel's facets, a floor), and what the
// searches of the certified bound (hausdorff_bound.h) spent most of the
// fixture's measurement on (126 of its 154 levels at scale 10 below 0.01 px).
//
// Triangles with the same three corner positions (bits) are the same point
// set on both sides: distance 0. The other ("changed") triangles of both
// sides are grouped by plane: triangles that share a corner and face the
// same way (normals within 2.5 degrees) are one group, which must lie in a
// slab around one plane. Inside a group each edge is split at every vertex
// of the group that lies on it (within `absolute` / 4): a level that dropped
// the middle vertex v of a straight crease has an edge u -> w where LOD0 has
// u -> v -> w. If then the oriented edges of a's changed triangles and of
// b's cancel in every group, both sides' triangles, projected onto the
// group's plane, cover every point the same number of times (equal
// boundaries give equal winding numbers, and positively oriented triangles
// cover a point as often as its winding number). So every point of one side
// lies above or below a point of the other, up to the slab's thickness, or
// within twice the largest split distance of the other side's edges.
//
// The result is a bound, never below the true distance, or nothing: any
// group that is not flat, not one-sided, has a zero-area triangle or edges
// that do not cancel leaves the whole pair to the searches. It costs hash
// lookups per triangle and edge, no point-to-surface search.
#pragma once

#include <cstddef>
#include <optional>

#include "mesh/triangle_grid.h"

namespace toonbake {

struct FlatChangeBound {
  double bound = 0;        // >= the symmetric Hausdorff distance, <= `absolute`
  size_t changedA = 0;     // triangles of a with no triangle of the same corners in b
  size_t changedB = 0;     // and of b
  size_t groups = 0;       // planes the changed triangles fall into
  size_t edgeSplits = 0;   // edges split at a vertex lying on them
};

// `absolute`: the largest bound worth returning (the caller's slack); a
// pair whose bound would exceed it is left to the searches (nullopt).
std::optional<FlatChangeBound> flatChangeBound(const TriangleSoup& a, const TriangleSoup& b, double absolute);

}  // namespace toonbake
