// Sutherland-Hodgman clipping of a small convex polygon by a half-space,
// shared by the Hausdorff bound's fan bound and its vertical bound.
#pragma once

#include "scene/math.h"

namespace toonbake {

// The convex polygon poly[0, size) clipped to dot(p - origin, normal) >= 0,
// in place; returns its new size (a triangle clipped three times has at
// most 6 corners; poly holds 8).
inline int clipToHalfSpace(glm::dvec3 (&poly)[8], int size, const glm::dvec3& origin, const glm::dvec3& normal) {
  glm::dvec3 out[8];
  int outSize = 0;
  for (int a = 0; a < size; ++a) {
    const glm::dvec3& p = poly[a];
    const glm::dvec3& q = poly[(a + 1) % size];
    const double sp = glm::dot(p - origin, normal), sq = glm::dot(q - origin, normal);
    if (sp >= 0) out[outSize++] = p;
    if ((sp >= 0) != (sq >= 0)) out[outSize++] = p + (sp / (sp - sq)) * (q - p);
  }
  for (int a = 0; a < outSize; ++a) poly[a] = out[a];
  return outSize;
}

}  // namespace toonbake
