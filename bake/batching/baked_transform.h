// Baking a node transform into primitive geometry, for batching.
//
// POSITION goes through the full matrix (in double, so a far-from-origin world
// transform minus the cluster origin keeps float precision); NORMAL and
// _OUTLINE_NORMAL through the inverse transpose of its 3x3 part, renormalised;
// TANGENT.xyz through the 3x3 part, renormalised, with TANGENT.w multiplied by
// the sign of the determinant so the bitangent keeps its handedness. A negative
// determinant (a mirror) also flips the triangle winding, so the baked copy is
// not inside out. Every other attribute is copied unchanged.
#pragma once

#include <array>
#include <optional>

#include "scene/math.h"
#include "scene/scene.h"

namespace toonbake {

// POSITION bounds of a primitive (empty when it has none).
Aabb positionBounds(const Primitive& p);
// The bounds of `box` after the affine transform m (its 8 corners).
Aabb transformBounds(const Aabb& box, const Mat4& m);

// Translation matrix by -origin, times m: a world transform made relative to
// a cluster's local origin.
Mat4 relativeTo(const std::array<double, 3>& origin, const Mat4& m);

// Appends `src` transformed by m to `dst`, whose attribute list fixes the
// layout (the same semantics and component counts as `src`, except that a
// COLOR_0 missing from `src` is filled with white and a VEC3 one widened).
// Indices (generated 0..n-1 for a non-indexed source) are offset and, for a
// negative determinant, wound the other way. Callers appending many sources
// reserve `dst` once (appending grows it geometrically otherwise).
void appendTransformed(const Primitive& src, const Mat4& m, Primitive& dst);

// Rotation and scale of an affine transform without shear or mirroring, for
// EXT_mesh_gpu_instancing; nullopt when it has either.
struct Trs {
  std::array<double, 3> translation;
  std::array<double, 4> rotation;  // x, y, z, w
  std::array<double, 3> scale;
};
std::optional<Trs> decomposeTrs(const Mat4& m);

}  // namespace toonbake
