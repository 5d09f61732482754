// A mesh that holds a similar copy (similar_copy.h) of a whole earlier mesh
// among other triangles: a batching cluster drawing the same parts as
// another cluster, plus a few of its own (the asset yard's engine cluster
// that also holds the milk truck's windows: 64,230 triangles the same as the
// next cluster's under one similarity, 3,242 others).
//
// The original's connected components (by vertex index, per primitive) must
// appear in the mesh in the same order, each with the original's index list
// shifted by one offset (batching appends each member's vertices and
// triangles as a block, and a cluster's members keep their order), their
// vertices then passing similarCopy against the original as a whole. The
// mesh's other triangles are the extra ones.
//
// What it is for (lod_chain.h, carryChainToPart): the Hausdorff distance of
// a union is at most the larger of its parts' (each point of one side is
// within a part's distance of that part on the other side), so the mesh's
// level can be the original's level carried over plus its extra triangles
// simplified on their own, and its error the larger of the two.
#pragma once

#include <optional>
#include <vector>

#include "mesh/similar_copy.h"
#include "scene/scene.h"

namespace toonbake {

struct SimilarPart {
  SimilarCopy copy;  // the similarity's scale and the copy's deviation
  // Per primitive: the original's vertex -> the mesh's vertex (UINT32_MAX
  // for a vertex no triangle uses).
  std::vector<std::vector<uint32_t>> vertexOf;
  // Per primitive: the mesh's triangles outside the copy, as index triples.
  std::vector<std::vector<uint32_t>> extra;
  size_t extraTriangles = 0;
};

// A mesh's connected components, per primitive, in the order of their
// first triangles: each one's triangles (ascending), smallest vertex index,
// and a hash of its index list less that index (equal for shifted copies).
// Made once per mesh: a mesh is compared with many.
struct PrimitiveComponents {
  std::vector<uint32_t> start;      // component c's triangles: triangles[start[c], start[c + 1])
  std::vector<uint32_t> triangles;  // triangle numbers
  std::vector<uint32_t> lowest;
  std::vector<uint64_t> shape;
};
using MeshComponents = std::vector<PrimitiveComponents>;
MeshComponents meshComponents(const Mesh& mesh);

// nullopt when `mesh` holds no similar copy of all of `original` within
// `tolerance` (mesh units of `mesh`), or holds nothing else (that is
// similarCopy's case), or a primitive is not an indexed triangle list.
std::optional<SimilarPart> similarPart(const Mesh& original, const MeshComponents& originalComponents,
                                       const Mesh& mesh, const MeshComponents& meshComponents, double tolerance);
std::optional<SimilarPart> similarPart(const Mesh& original, const Mesh& mesh, double tolerance);

}  // namespace toonbake
