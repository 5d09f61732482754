// An upper bound on the distance from a triangle T to a surface S taken
// along T's normal: for a coarse LOD triangle over a finely tessellated
// curved patch (a sphere's chord over 28 of its LOD0 triangles, the asset
// yard's glass), where the bounds of hausdorff_bound.cpp need T cut into
// pieces the size of S's triangles before one candidate covers each, and 1 %
// more on top of that (up to 240 sub-triangles and 500 searches per level
// triangle on the yard).
//
// Every point p of T whose line along T's normal n meets a triangle t of S
// is at most |s| from S, s the signed distance along n from p to t's plane.
// Over the piece of T inside t's prism (T clipped by the three planes
// through t's edges along n) s is affine, so its largest magnitude is at the
// piece's corners. If the prisms of the triangles used cover all of T, the
// largest corner value over all pieces bounds max over T of d(p, S). The
// bound is tight where S is nearly parallel to T at its farthest point (the
// chord's middle), and loose across creases (there the searches' bounds are
// used instead).
//
// Coverage, certified: the triangles used are those of S near T (within
// `reach` of T's plane, their projection's box meeting T's) that face n (cosine > 0.1, so each projects with
// positive orientation). Their projected area covers a point as often as the
// winding number of their boundary chain (the edges, by welded vertex, that
// do not cancel) around it. So if no boundary edge comes near T's projection
// and T's centroid is covered, every point of T is.
#pragma once

#include <initializer_list>
#include <optional>

#include "mesh/triangle_grid.h"

namespace toonbake {

struct VerticalBound {
  double upper = 0;        // >= max over T of d(p, S)
  glm::dvec3 farthest{0.0};  // the point of T where the bound was found (a lower-bound probe)
};

// nullopt: S's triangles near T do not cover it (an open border under T, a
// part of S facing away), or more than `maxTriangles` of them are near.
// seeds: triangles of S near T (found for its corners); the others are
// reached from them across shared vertices.
std::optional<VerticalBound> verticalBound(const glm::dvec3 (&t)[3], const TriangleGrid& s, double reach,
                                           std::initializer_list<uint32_t> seeds, size_t maxTriangles = 4096);

}  // namespace toonbake
