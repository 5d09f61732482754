// GLM glue shared by the passes: the Scene's matrices as glm::dmat4, points
// through an affine transform, the affine inverse, and the one axis-aligned
// box type. Header-only (toonbake_scene links glm::glm publicly).
//
// Baked output must not change by a bit, so every helper here evaluates in
// exactly the order of the hand-written code it replaced, and some of GLM's
// own operations are avoided on purpose:
//   - dmat4 * dvec4 adds the column products pairwise, (c0 x + c1 y) + (c2 z + c3 w);
//     transformPoint() sums left to right, ((c0 x + c1 y) + c2 z) + c3.
//   - glm::normalize(v) is v * inversesqrt(dot(v, v)); the passes divide by
//     the length: v / glm::length(v).
//   - glm::inverse() multiplies by 1 / det; inverseAffine() divides by det.
//   - dmat3 * dmat3 and dmat4 * dmat4 sum from the first term, a loop from
//     `s = 0` does not (an entry of three -0 terms: -0 against +0).
//   - unary minus of a dvec4 is 0 - v (+0 where -v gives -0); a dvec3's is -v.
//   - a default-constructed glm vector or matrix is uninitialised.
// What GLM computes in the same order (and is used): dot ((x + y) + z), cross,
// length (sqrt(dot)), min/max (same as std::min/std::max, NaN and -0
// included), dmat3 * dvec3 (left to right per row), determinant of a dmat3
// (the same expression as determinant3x3() in scene_ops.h).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>
#include <glm/vec3.hpp>

#include "scene/scene.h"

namespace toonbake {

// Mat4 and glm::dmat4 are both column-major: a copy either way.
inline glm::dmat4 toGlm(const Mat4& m) { return glm::make_mat4(m.data()); }
inline Mat4 fromGlm(const glm::dmat4& g) {
  Mat4 m;
  const double* p = glm::value_ptr(g);
  for (size_t i = 0; i < 16; ++i) m[i] = p[i];
  return m;
}

// m * (p, 1), each coordinate summed left to right (see above: not m * dvec4).
inline glm::dvec3 transformPoint(const glm::dmat4& m, const glm::dvec3& p) {
  return glm::dvec3(m[0]) * p.x + glm::dvec3(m[1]) * p.y + glm::dvec3(m[2]) * p.z + glm::dvec3(m[3]);
}
inline glm::dvec3 transformPoint(const Mat4& m, const glm::dvec3& p) { return transformPoint(toGlm(m), p); }

// Inverse of an affine matrix (last row 0 0 0 1) by the adjugate, each entry
// divided by the determinant; identity if singular (|det| <= 1e-300 or NaN).
inline glm::dmat4 inverseAffine(const glm::dmat4& m) {
  const double det = glm::determinant(glm::dmat3(m));
  if (!(std::abs(det) > 1e-300)) return glm::dmat4(1.0);
  // 2x2 minor of rows r0, r1 and columns c0, c1 (GLM indexes [column][row]).
  auto cof = [&](int r0, int r1, int c0, int c1) { return m[c0][r0] * m[c1][r1] - m[c1][r0] * m[c0][r1]; };
  // inverse(A) = adj(A) / det, adj = transpose of cofactors; inv[row][col].
  const double inv[3][3] = {{cof(1, 2, 1, 2), -cof(0, 2, 1, 2), cof(0, 1, 1, 2)},
                            {-cof(1, 2, 0, 2), cof(0, 2, 0, 2), -cof(0, 1, 0, 2)},
                            {cof(1, 2, 0, 1), -cof(0, 2, 0, 1), cof(0, 1, 0, 1)}};
  glm::dmat4 r(1.0);
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 3; ++col) r[col][row] = inv[row][col] / det;
  r[3] = glm::dvec4(-(glm::dmat3(r) * glm::dvec3(m[3])), 1.0);
  return r;
}

// Largest length of the matrix's three axis columns: metres per local unit.
inline double maxAxisScale(const Mat4& m) {
  const glm::dmat4 g = toGlm(m);
  double s = 0;
  for (int c = 0; c < 3; ++c) s = std::max(s, glm::length(glm::dvec3(g[c])));
  return s;
}

// Axis-aligned box. Starts empty at +-1e300 (so an empty box's centre is 0,
// not NaN); a box may also be built from explicit corners, {min, max}.
struct Aabb {
  glm::dvec3 min = glm::dvec3(1e300);
  glm::dvec3 max = glm::dvec3(-1e300);

  bool empty() const { return min.x > max.x; }
  void add(const glm::dvec3& p) {
    min = glm::min(min, p);
    max = glm::max(max, p);
  }
  void add(const Aabb& b) {
    if (b.empty()) return;
    add(b.min);
    add(b.max);
  }
  glm::dvec3 center() const { return (min + max) * 0.5; }
  glm::dvec3 size() const { return max - min; }
  // Corner i takes max on x for bit 0, on y for bit 1, on z for bit 2.
  glm::dvec3 corner(int i) const { return {i & 1 ? max.x : min.x, i & 2 ? max.y : min.y, i & 4 ? max.z : min.z}; }
  std::array<glm::dvec3, 8> corners() const {
    std::array<glm::dvec3, 8> c;
    for (int i = 0; i < 8; ++i) c[size_t(i)] = corner(i);
    return c;
  }
};

}  // namespace toonbake
