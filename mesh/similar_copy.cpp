// See similar_copy.h.
#include "mesh/similar_copy.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "scene/fnv1a.h"
#include "scene/math.h"

namespace toonbake {

using glm::dvec3;

namespace {

bool isDirection(const Attribute& a) {
  return (a.semantic == "NORMAL" || a.semantic == "TANGENT" || a.semantic == "_OUTLINE_NORMAL") && a.components >= 3;
}

dvec3 vec(const Attribute& a, size_t v) {
  const size_t c = size_t(a.components);
  return {a.data[c * v], a.data[c * v + 1], a.data[c * v + 2]};
}

// An orthonormal frame from three points (nullopt when they are too close to
// a line to span one).
std::optional<glm::dmat3> frameOf(const dvec3& a, const dvec3& b, const dvec3& c, double extent) {
  const dvec3 u = b - a;
  const double lu = glm::length(u);
  if (!(lu > 1e-6 * extent)) return std::nullopt;
  const dvec3 e1 = u / lu;
  dvec3 w = (c - a) - glm::dot(c - a, e1) * e1;
  const double lw = glm::length(w);
  if (!(lw > 1e-6 * extent)) return std::nullopt;
  const dvec3 e2 = w / lw;
  return glm::dmat3(e1, e2, glm::cross(e1, e2));
}

}  // namespace

uint64_t similarShapeHash(const Mesh& mesh) {
  uint64_t h = fnv1a64Words(mesh.weights.data(), mesh.weights.size() * sizeof(float));
  for (const Primitive& p : mesh.primitives) {
    const uint64_t shape[4] = {uint64_t(p.mode), uint64_t(p.hasIndices), p.attributes.size(), p.targets.size()};
    h = fnv1a64(shape, sizeof shape, h);
    h = fnv1a64Words(p.indices.data(), p.indices.size() * sizeof(uint32_t), h);
    for (const Attribute& a : p.attributes) {
      h = fnv1a64(a.semantic.data(), a.semantic.size(), h);
      const uint64_t size[2] = {uint64_t(a.components), a.data.size()};
      h = fnv1a64(size, sizeof size, h);
      if (a.semantic != "POSITION" && !isDirection(a))
        h = fnv1a64Words(a.data.data(), a.data.size() * sizeof(float), h);
    }
  }
  return h;
}

std::optional<SimilarCopy> similarCopy(const Mesh& original, const Mesh& copy, double tolerance) {
  if (original.primitives.size() != copy.primitives.size() || original.weights != copy.weights) return std::nullopt;
  const Attribute* firstA = nullptr;
  const Attribute* firstB = nullptr;
  for (size_t i = 0; i < original.primitives.size(); ++i) {
    const Primitive& p = original.primitives[i];
    const Primitive& q = copy.primitives[i];
    if (p.mode != q.mode || p.hasIndices != q.hasIndices || p.indices != q.indices || !p.targets.empty() ||
        !q.targets.empty() || p.attributes.size() != q.attributes.size())
      return std::nullopt;
    for (size_t k = 0; k < p.attributes.size(); ++k) {
      const Attribute& a = p.attributes[k];
      const Attribute& b = q.attributes[k];
      if (a.semantic != b.semantic || a.components != b.components || a.data.size() != b.data.size())
        return std::nullopt;
      if (a.semantic == "POSITION") {
        if (a.components != 3) return std::nullopt;
        if (!firstA && !a.data.empty()) firstA = &a, firstB = &b;
      } else if (!isDirection(a) &&
                 (!a.data.empty() && std::memcmp(a.data.data(), b.data.data(), a.data.size() * sizeof(float)) != 0)) {
        return std::nullopt;
      }
    }
  }
  if (!firstA) return std::nullopt;

  // The frames: the first vertex, the one farthest from it, and the one
  // farthest from the line through those two (of the first primitive).
  const size_t n = firstA->count();
  const dvec3 a0 = vec(*firstA, 0);
  size_t i1 = 0, i2 = 0;
  double far1 = -1, far2 = -1;
  for (size_t v = 0; v < n; ++v) {
    const double d = glm::length(vec(*firstA, v) - a0);
    if (d > far1) far1 = d, i1 = v;
  }
  const dvec3 axis = far1 > 0 ? (vec(*firstA, i1) - a0) / far1 : dvec3(0.0);
  for (size_t v = 0; v < n; ++v) {
    const dvec3 d = vec(*firstA, v) - a0;
    const double off = glm::length(d - glm::dot(d, axis) * axis);
    if (off > far2) far2 = off, i2 = v;
  }
  const std::optional<glm::dmat3> fa = frameOf(a0, vec(*firstA, i1), vec(*firstA, i2), far1);
  const double farB = glm::length(vec(*firstB, i1) - vec(*firstB, 0));
  const std::optional<glm::dmat3> fb = frameOf(vec(*firstB, 0), vec(*firstB, i1), vec(*firstB, i2), farB);
  if (!fa || !fb || !(far1 > 0)) return std::nullopt;
  const glm::dmat3 r = *fb * glm::transpose(*fa);
  const double scale = farB / far1;
  const dvec3 t = vec(*firstB, 0) - scale * (r * a0);

  double deviation = 0, extent = glm::length(t);
  for (size_t i = 0; i < original.primitives.size(); ++i) {
    const Primitive& p = original.primitives[i];
    const Primitive& q = copy.primitives[i];
    for (size_t k = 0; k < p.attributes.size(); ++k) {
      const Attribute& a = p.attributes[k];
      const Attribute& b = q.attributes[k];
      if (a.semantic == "POSITION") {
        for (size_t v = 0; v < a.count(); ++v) {
          const dvec3 pa = vec(a, v);
          deviation = std::max(deviation, glm::length(vec(b, v) - (scale * (r * pa) + t)));
          extent = std::max(extent, glm::length(pa));
        }
        if (!(deviation <= tolerance)) return std::nullopt;
      } else if (isDirection(a)) {
        for (size_t v = 0; v < a.count(); ++v)
          if (!(glm::length(vec(b, v) - r * vec(a, v)) <= 1e-3)) return std::nullopt;
      }
    }
  }
  // Plus the rounding of the double arithmetic above (relative 1e-15 of
  // the coordinates; 1e-12 of them is far above it).
  deviation += 1e-12 * (1 + extent * std::max(1.0, scale) + farB);
  if (!(deviation <= tolerance)) return std::nullopt;
  return SimilarCopy{scale, deviation};
}

}  // namespace toonbake
