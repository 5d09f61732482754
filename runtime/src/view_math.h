// View and culling math shared by the two frame paths (frame.cpp, the
// CPU-culled draw list; gpu_driven.cpp, culling in a compute pass): the same
// matrices, planes and box test, so both paths see the same frustum.
#pragma once

#include <array>
#include <cmath>

#include <glm/gtc/matrix_access.hpp>

#include "glm_math.h"

namespace toonbake::rt {

using Planes = std::array<glm::vec4, 6>;  // a, b, c, d with ax+by+cz+d >= 0 inside

// a / |a| (divided, as the runtime always has, not glm::normalize's inversesqrt), +Z for a zero vector.
inline glm::vec3 normalizeOr(const glm::vec3& a) {
  const float l = glm::length(a);
  return l > 0 ? a / l : glm::vec3(0, 0, 1);
}

// Right-handed view matrix: glm::lookAtRH's layout, with normalizeOr and +Z as
// the fallback up when the view direction is parallel to upHint.
inline glm::mat4 lookAt(const glm::vec3& eye, const glm::vec3& target, const glm::vec3& upHint) {
  const glm::vec3 f = normalizeOr(target - eye);
  glm::vec3 s = glm::cross(f, upHint);
  if (glm::dot(s, s) < 1e-12f) s = glm::cross(f, glm::vec3(0, 0, 1));
  s = normalizeOr(s);
  const glm::vec3 u = glm::cross(s, f);
  glm::mat4 m(glm::transpose(glm::mat3(s, u, -f)));  // rows s, u, -f
  m[3] = glm::vec4(-glm::dot(s, eye), -glm::dot(u, eye), glm::dot(f, eye), 1);
  return m;
}

// Right-handed, depth 0 (near) .. 1 (far); the viewport's negative height flips y.
// (glm::perspectiveRH_ZO computes the same entries with other roundings.)
inline glm::mat4 perspective(float fovY, float aspect, float n, float f) {
  const float t = 1.0f / std::tan(fovY / 2);
  glm::mat4 m(0.0f);
  m[0][0] = t / aspect;
  m[1][1] = t;
  m[2][2] = f / (n - f);
  m[2][3] = -1;
  m[3][2] = n * f / (n - f);
  return m;
}

// Inverse transpose of the upper 3x3 (the shaders' normal matrix): the cofactor
// columns, each the cross product of the other two columns, over the determinant.
inline glm::mat4 normalMatrix(const glm::mat4& m) {
  const glm::vec3 c0(m[0]), c1(m[1]), c2(m[2]);
  const float d = glm::determinant(glm::mat3(m));
  const float k = std::fabs(d) > 1e-30f ? 1.0f / d : 0.0f;
  return glm::mat4(glm::mat3(glm::cross(c1, c2) * k, glm::cross(c2, c0) * k, glm::cross(c0, c1) * k));
}

// Frustum planes of a view-projection matrix (Gribb/Hartmann, from its rows).
inline Planes frustumPlanes(const glm::mat4& vp) {
  const glm::vec4 r0 = glm::row(vp, 0), r1 = glm::row(vp, 1), r2 = glm::row(vp, 2), r3 = glm::row(vp, 3);
  return {r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2 /* depth 0..1: near is z >= 0 */, r3 - r2};
}

// Whether the box lies wholly on the outer side of one of the planes (its
// corner furthest along the plane normal is outside).
inline bool boxOutside(const Planes& planes, const glm::vec3& lo, const glm::vec3& hi) {
  for (const glm::vec4& p : planes) {
    const glm::vec3 v{p.x >= 0 ? hi.x : lo.x, p.y >= 0 ? hi.y : lo.y, p.z >= 0 ? hi.z : lo.z};
    if (glm::dot(glm::vec3(p), v) + p.w < 0) return true;
  }
  return false;
}

// T(-origin) × m for an affine m: the translation subtracted in double before
// anything is rounded to float (camera-relative rendering, see cameraViews).
inline glm::mat4 cameraRelative(const glm::dmat4& m, const glm::dvec3& origin) {
  glm::mat4 r(m);
  r[3] = glm::vec4(glm::vec3(glm::dvec3(m[3]) - origin), r[3].w);
  return r;
}

}  // namespace toonbake::rt
