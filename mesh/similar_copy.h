// Meshes that are one mesh turned, moved and scaled uniformly: a part copied
// into several clusters, where batching bakes each copy's node transform into
// its vertices (the asset yard's trees, helmets and motorbikes, each placed
// at its own angle and size), so the copies are no longer equal bit for bit
// but still one shape.
//
// A copy has the original's index lists and its non-direction attributes
// (texture coordinates, colours, joints, weights) bit for bit; its positions
// are the original's under one similarity x -> s R x + t (R a rotation, s > 0)
// within `tolerance`, and its normals, tangents and outline normals the
// original's turned by R (within 1e-3: the same hard edges and seams). R and
// s come from two orthonormal frames spanned by the same three far-apart
// vertices of each, so R is a rotation (a mirrored copy does not fit: its
// deviation is large).
//
// What it is for (lod_chain.h, carryChain): every point of a copy's level is
// within the deviation of the image of the original's level's corresponding
// point (an affine map keeps barycentric coordinates), and likewise for LOD0,
// so the copy's Hausdorff error is at most s times the original's plus twice
// the deviation.
#pragma once

#include <optional>

#include "scene/scene.h"

namespace toonbake {

struct SimilarCopy {
  double scale = 1;      // s
  double deviation = 0;  // the largest distance of a copy's vertex from the image of the original's (mesh units)
};

// nullopt when `copy` is not `original` under one similarity within
// `tolerance` (mesh units of the copy).
std::optional<SimilarCopy> similarCopy(const Mesh& original, const Mesh& copy, double tolerance);

// Equal for a mesh and its similar copies (index lists, attribute shapes and
// the non-direction attributes' bits): candidates to test.
uint64_t similarShapeHash(const Mesh& mesh);

}  // namespace toonbake
