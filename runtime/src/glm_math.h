// The runtime's vector and matrix math on GLM, private to the library: the
// public headers keep their std::array types (Vec3, Mat4f, Mat4d, column-major
// like glm), so a game linking the installed runtime needs no GLM.
//
// Results are bit for bit what the hand-written math gave. glm::dot, cross,
// length, determinant(mat3) and mat3_cast(quat) are the same formulas in the
// same order; where glm sums in another order (mat4 × vec4 adds
// (x + y) + (z + w); mat4 × mat4 starts from the first product instead of +0)
// the operation is written out below on glm types. glm::normalize multiplies
// by inversesqrt: the runtime divides by the length (normalizeOr in frame.cpp).
#pragma once

#include <cstring>

#include <glm/glm.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "toonbake/baked_scene.h"

namespace toonbake::rt {

// --- between the public std::array types and glm
inline glm::vec3 toGlm(const Vec3& v) { return glm::make_vec3(v.data()); }
inline glm::mat4 toGlm(const Mat4f& m) { return glm::make_mat4(m.data()); }
inline glm::dmat4 toGlm(const Mat4d& m) { return glm::make_mat4(m.data()); }
inline Vec3 fromGlm(const glm::vec3& v) { return {v.x, v.y, v.z}; }
inline Mat4f fromGlm(const glm::mat4& m) {
  Mat4f r;
  std::memcpy(r.data(), glm::value_ptr(m), sizeof r);
  return r;
}
inline Mat4d fromGlm(const glm::dmat4& m) {
  Mat4d r;
  std::memcpy(r.data(), glm::value_ptr(m), sizeof r);
  return r;
}

// a × b, each result column summed from +0 over k = 0..3 (glm's operator*
// starts from the k = 0 product, which turns an all -0 sum into -0, not +0).
template <typename T>
glm::mat<4, 4, T> product(const glm::mat<4, 4, T>& a, const glm::mat<4, 4, T>& b) {
  glm::mat<4, 4, T> r;
  for (int c = 0; c < 4; ++c)
    r[c] = glm::vec<4, T>(0) + a[0] * b[c][0] + a[1] * b[c][1] + a[2] * b[c][2] + a[3] * b[c][3];
  return r;
}

// m × (p, 1) for an affine m, summed x, y, z, then the translation.
template <typename T>
glm::vec<3, T> transformPoint(const glm::mat<4, 4, T>& m, const glm::vec<3, T>& p) {
  return glm::vec<3, T>(m[0]) * p.x + glm::vec<3, T>(m[1]) * p.y + glm::vec<3, T>(m[2]) * p.z + glm::vec<3, T>(m[3]);
}

// A float point placed by a double matrix: computed in double, rounded to float once.
inline glm::vec3 transformToFloat(const glm::dmat4& m, const glm::vec3& p) {
  return glm::vec3(transformPoint(m, glm::dvec3(p)));
}

// Corner i of the box lo..hi: bit 0 picks hi.x, bit 1 hi.y, bit 2 hi.z.
inline glm::vec3 boxCorner(const glm::vec3& lo, const glm::vec3& hi, int i) {
  return {i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z};
}

// Component-wise min / max into lo / hi. On a tie (-0 against +0) the value
// already there stays, and a NaN component of p is skipped: what the runtime's
// std::fmin(p, lo) / std::fmax(p, hi) compiled to (glibc returns the second
// argument on a tie). Comparisons, because fmin is commutative to GCC, which
// orders its arguments (and so picks the zero) as it likes: glm::fmin, or the
// same std::fmin loop on glm types, gave the other zero.
inline void growMin(glm::vec3& lo, const glm::vec3& p) {
  for (int c = 0; c < 3; ++c) lo[c] = p[c] < lo[c] ? p[c] : lo[c];
}
inline void growMax(glm::vec3& hi, const glm::vec3& p) {
  for (int c = 0; c < 3; ++c) hi[c] = p[c] > hi[c] ? p[c] : hi[c];
}
inline void growBox(glm::vec3& lo, glm::vec3& hi, const glm::vec3& p) {
  growMin(lo, p);
  growMax(hi, p);
}

// Grows lo..hi (float) by the eight corners of the box a..b transformed by m
// (computed in T, rounded to float once): node, instance and scene bounds.
template <typename T>
void growByTransformedBox(const glm::mat<4, 4, T>& m, const glm::vec3& a, const glm::vec3& b, glm::vec3& lo,
                          glm::vec3& hi) {
  for (int corner = 0; corner < 8; ++corner)
    growBox(lo, hi, glm::vec3(transformPoint(m, glm::vec<3, T>(boxCorner(a, b, corner)))));
}

}  // namespace toonbake::rt
