// One coarser version of a triangle primitive, by meshoptimizer's edge
// collapse (meshopt_simplify, quadric error, Debian's 0.18).
//
// Changes: only the index list and which vertices exist. Exact duplicate
// vertices (equal in every attribute) are merged first, which is lossless;
// after simplification vertices no triangle uses are dropped and the rest
// keep their original values bit for bit: every output vertex is an input
// vertex, so UVs, normals at hard edges, colours, JOINTS/WEIGHTS are never
// blended (no weight bleeding across joints), and vertices that share a
// position but differ in an attribute (UV seams, hard edges, skin splits) are
// collapsed only along their seam, which meshopt guarantees for such wedges;
// border vertices (open edges) stay where they are (lockBorder). Positions
// within kDefaultWeldTolerance (position_weld.h, relative to the mesh) count as
// one point for the simplifier, so a seam whose copies differ by rounding is
// a seam, not two locked borders.
// Zero-area triangles (repeated corner, or |u x v| <= 1e-12 x longest edge^2)
// are removed from the result, whether they came in or were made.
// Refuses nothing; returns the input (compacted) when it is not a triangle
// list. Morph targets are not carried: the caller refuses such meshes.
#pragma once

#include <cstddef>

#include "mesh/hausdorff.h"
#include "scene/scene.h"

namespace toonbake {

struct SimplifiedPrimitive {
  Primitive primitive;
  double simplifierError = 0;  // meshopt's own estimate, absolute (mesh units)
  size_t zeroAreaRemoved = 0;  // zero-area triangles dropped from the result
  // Output vertex -> the input vertex whose values it has (empty when the
  // input was passed through), so a level can index its LOD0's own streams.
  std::vector<uint32_t> sourceVertex;
};

// targetTriangles 0: stop only at the error bound. targetError: absolute, in
// the mesh's units (meshopt's relative error is derived with meshopt_simplifyScale).
// lockBorder: vertices on an open edge (one triangle) never move, so a part
// never opens a gap to the mesh or tile it adjoins (meshopt_SimplifyLockBorder).
SimplifiedPrimitive simplifyPrimitive(const Primitive& p, size_t targetTriangles, double targetError,
                                      bool lockBorder = true);

// What every simplification of one primitive shares, computed once (a chain
// simplifies LOD0 several times): the exact-duplicate merge, the seam weld
// and meshopt's scale. Not a triangle list (or no positions): passed through.
struct SimplifyInput {
  Primitive primitive;               // merged: unique vertices, indexed
  std::vector<float> seamPositions;  // positions with near-coincident ones unified
  float scale = 0;
  bool simplifiable = false;
  std::vector<uint32_t> sourceOf;  // merged vertex -> first input vertex with its values
};
SimplifyInput prepareSimplify(const Primitive& p);
SimplifiedPrimitive simplifyPrepared(const SimplifyInput& in, size_t targetTriangles, double targetError,
                                     bool lockBorder = true);

// simplifyPrepared in two steps, for callers that throw most results away
// (a LOD chain keeps a trial only when it removed enough triangles): the
// collapse and the zero-area filter first, which gives the triangle count;
// the vertex cache and fetch order and the new vertex streams, the larger
// part of the time, only for a result that is kept.
struct SimplifiedIndices {
  std::vector<uint32_t> indices;  // over in.primitive's vertices, zero-area triangles removed
  double simplifierError = 0;
  size_t zeroAreaRemoved = 0;
  size_t triangles = 0;  // of the finished primitive (a passed-through input's own)
};
SimplifiedIndices simplifyIndices(const SimplifyInput& in, size_t targetTriangles, double targetError,
                                  bool lockBorder = true);
SimplifiedPrimitive finishSimplified(const SimplifyInput& in, SimplifiedIndices simplified);

// The vertices an index list uses, in order of first use (appended to
// `used`), and the list over them: to take a subset of a primitive's
// triangles, or a level's, as a primitive of its own.
std::vector<uint32_t> compactIndices(const std::vector<uint32_t>& indices, size_t vertexCount,
                                     std::vector<uint32_t>& used);
// src's vertices `vertices` (in that order) with `indices` over them; mode,
// material and attribute layout as src's.
Primitive primitiveOverVertices(const Primitive& src, const std::vector<uint32_t>& vertices,
                                std::vector<uint32_t> indices);

// The triangles of a mesh's triangle primitives as one soup (positions in mesh units).
TriangleSoup triangleSoup(const Mesh& mesh);
TriangleSoup triangleSoup(const Primitive& p);

// Zero-area by the definition above (also used by the tests).
bool isZeroAreaTriangle(const float* a, const float* b, const float* c);

}  // namespace toonbake
