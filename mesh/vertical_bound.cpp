// See vertical_bound.h.
#include "mesh/vertical_bound.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "mesh/convex_clip.h"

namespace toonbake {

using glm::dvec3;

namespace {

// Whether segment ab, projected along n, enters triangle t (projected too)
// deeper than `margin`, in t's plane: a, b are moved into it along n, then
// the segment is clipped by the triangle's three edge half-planes, each moved
// inward by the margin. (A segment along t's edge, such as S's open border
// under a level's locked border, does not enter it.)
bool segmentEntersTriangle(const dvec3& a, const dvec3& b, const dvec3 (&t)[3], const dvec3& n, double margin) {
  const dvec3 pa = a - glm::dot(a - t[0], n) * n, pb = b - glm::dot(b - t[0], n) * n;
  double lo = 0, hi = 1;
  for (int k = 0; k < 3; ++k) {
    const dvec3& u = t[k];
    const dvec3& v = t[(k + 1) % 3];
    dvec3 inward = glm::cross(n, v - u);
    const double len = glm::length(inward);
    if (!(len > 0)) return true;
    inward /= len;
    if (glm::dot(t[(k + 2) % 3] - u, inward) < 0) inward = -inward;
    // dot(p(s) - u, inward) - margin > 0 for s in [lo, hi]
    const double fa = glm::dot(pa - u, inward) - margin, fb = glm::dot(pb - u, inward) - margin;
    if (fa <= 0 && fb <= 0) return false;
    if (fa <= 0) lo = std::max(lo, fa / (fa - fb));
    else if (fb <= 0) hi = std::min(hi, fa / (fa - fb));
    if (lo >= hi) return false;
  }
  return true;
}

}  // namespace

std::optional<VerticalBound> verticalBound(const dvec3 (&t)[3], const TriangleGrid& s, double reach,
                                           std::initializer_list<uint32_t> seeds, size_t maxTriangles) {
  const TriangleSoup& soup = *s.soup;
  if (s.weld.size() != soup.positions.size() / 3 || !(reach >= 0) || !std::isfinite(reach)) return std::nullopt;
  dvec3 n = glm::cross(t[1] - t[0], t[2] - t[0]);
  const double area2 = glm::length(n);
  if (!(area2 > 0) || !std::isfinite(area2)) return std::nullopt;
  n /= area2;
  // T's projection's box, in T's plane coordinates (e1, e2), widened by a
  // margin well above the boundary test's.
  const dvec3 e1 = (t[1] - t[0]) / glm::length(t[1] - t[0]), e2 = glm::cross(n, e1);
  double lo1 = HUGE_VAL, hi1 = -HUGE_VAL, lo2 = HUGE_VAL, hi2 = -HUGE_VAL;
  for (const dvec3& p : t) {
    const double a = glm::dot(p - t[0], e1), b = glm::dot(p - t[0], e2);
    lo1 = std::min(lo1, a), hi1 = std::max(hi1, a), lo2 = std::min(lo2, b), hi2 = std::max(hi2, b);
  }
  const double extent = std::max(hi1 - lo1, hi2 - lo2) + reach;
  // The layer under T: up to T's size plus `reach` from its plane (S's
  // triangles along T's edges bend away from the chord; a far layer, the
  // other side of a shell, is farther or faces away).
  const double layer = extent;
  const double widen = 1e-6 * extent;
  lo1 -= widen, hi1 += widen, lo2 -= widen, hi2 += widen;
  // Used: S's triangles facing n (cosine > 0.1: positive orientation in
  // projection), within `reach` of T's plane, whose projection's box meets
  // T's; found by walking S's triangles from the seeds across shared
  // vertices, only through used ones.
  // T's corners in plane coordinates, for the overlap test below.
  glm::dvec2 tp[3];
  for (int k = 0; k < 3; ++k) tp[k] = {glm::dot(t[k] - t[0], e1), glm::dot(t[k] - t[0], e2)};
  auto usable = [&](uint32_t tri) {
    const glm::dvec4& plane = s.planes[tri];
    if (!(glm::dot(dvec3(plane), n) > 0.1)) return false;
    const dvec3* c = s.triangle(tri);
    double a0 = HUGE_VAL, a1 = -HUGE_VAL, b0 = HUGE_VAL, b1 = -HUGE_VAL;
    glm::dvec2 cp[3];
    for (int k = 0; k < 3; ++k) {
      const dvec3 d = c[k] - t[0];
      if (std::abs(glm::dot(d, n)) > layer) return false;
      const double a = glm::dot(d, e1), b = glm::dot(d, e2);
      cp[k] = {a, b};
      a0 = std::min(a0, a), a1 = std::max(a1, a), b0 = std::min(b0, b), b1 = std::max(b1, b);
    }
    if (!(a0 <= hi1 && a1 >= lo1 && b0 <= hi2 && b1 >= lo2)) return false;
    // The projections themselves overlap (within `widen`): no edge of
    // either separates them. A triangle that only meets T's box has an
    // empty piece of T in its prism and adds nothing to the bound; one
    // beside T whose edge enters T by more than the boundary test's margin
    // overlaps it and is kept, so the coverage test below stays certain.
    auto separates = [&](const glm::dvec2* p, const glm::dvec2* q) {
      for (int k = 0; k < 3; ++k) {
        const glm::dvec2 e = p[(k + 1) % 3] - p[k];
        glm::dvec2 axis(-e.y, e.x);
        const double len = glm::length(axis);
        if (!(len > 0)) continue;
        axis /= len;
        const double side = glm::dot(p[(k + 2) % 3] - p[k], axis);
        if (side < 0) axis = -axis;
        double qmax = -HUGE_VAL;
        for (int j = 0; j < 3; ++j) qmax = std::max(qmax, glm::dot(q[j] - p[k], axis));
        if (qmax < -widen) return true;  // q lies wholly outside p's edge k
      }
      return false;
    };
    return !separates(tp, cp) && !separates(cp, tp);
  };
  // Per triangle of S the last walk that saw it and the last that used it
  // (stamps: no clearing between calls).
  thread_local std::vector<uint32_t> seenIn, usedIn;
  thread_local uint32_t walk = 0;
  if (seenIn.size() != soup.triangleCount() || ++walk == 0)
    seenIn.assign(soup.triangleCount(), 0), usedIn.assign(soup.triangleCount(), 0), walk = 1;
  std::vector<uint32_t> near, queue;
  for (uint32_t seed : seeds)
    if (seed < soup.triangleCount() && seenIn[seed] != walk) {
      seenIn[seed] = walk;
      if (usable(seed)) queue.push_back(seed);
    }
  while (!queue.empty()) {
    const uint32_t tri = queue.back();
    queue.pop_back();
    near.push_back(tri);
    usedIn[tri] = walk;
    if (near.size() > maxTriangles) return std::nullopt;
    for (size_t k = 0; k < 3; ++k) {
      const uint32_t v = s.weld[soup.indices[3 * size_t(tri) + k]];
      for (uint32_t i = s.incidentStart[v]; i < s.incidentStart[v + 1]; ++i) {
        const uint32_t other = s.incident[i];
        if (seenIn[other] == walk) continue;
        seenIn[other] = walk;
        if (usable(other)) queue.push_back(other);
      }
    }
  }
  if (near.empty()) return std::nullopt;
  const dvec3 lo = glm::min(glm::min(t[0], t[1]), t[2]), hi = glm::max(glm::max(t[0], t[1]), t[2]);

  // Coverage: the boundary chain of the triangles used (their edges by
  // welded vertex, u -> v counted +1 and v -> u -1, that do not cancel) must
  // not enter T's projection (deeper than a margin: the strip of that width
  // along T's edges may be uncovered, and its points are at most reachIn
  // from covered ones, added to the bound), and T's centroid must lie in one
  // of their prisms. Each edge's count from the used triangles at its first
  // vertex, tested once (from the smallest such triangle).
  auto corner = [&](uint32_t tri, size_t k) { return s.weld[soup.indices[3 * size_t(tri) + k % 3]]; };
  const double margin = 1e-9 * extent;
  // T shrunk by the margin (each edge moved in by it) keeps the centroid,
  // and every point of T is within `reachIn` of it: margin / sin(half the
  // corner's angle) at a corner.
  double reachIn = 0;
  for (int k = 0; k < 3; ++k) {
    const dvec3 u = glm::normalize(t[(k + 1) % 3] - t[k]), v = glm::normalize(t[(k + 2) % 3] - t[k]);
    const double halfSine = std::sin(0.5 * std::acos(std::clamp(glm::dot(u, v), -1.0, 1.0)));
    if (!(halfSine > 1e-6)) return std::nullopt;
    reachIn = std::max(reachIn, margin / halfSine);
    const dvec3 edge = t[(k + 1) % 3] - t[k];
    const double height = area2 / glm::length(edge);  // of the opposite corner over this edge
    if (!(height > 3 * margin)) return std::nullopt;
  }
  // The used triangles' edges sorted by welded vertex pair: an edge's
  // count is the sum of its orientations, and it is tested once, in the
  // orientation of the first (lowest) triangle that has it.
  struct EdgeUse {
    uint32_t lo, hi, tri;
    int sign;
    uint32_t k;
  };
  thread_local std::vector<EdgeUse> edges;
  edges.clear();
  for (uint32_t tri : near)
    for (uint32_t k = 0; k < 3; ++k) {
      const uint32_t u = corner(tri, k), v = corner(tri, k + 1);
      edges.push_back({std::min(u, v), std::max(u, v), tri, u <= v ? 1 : -1, k});
    }
  std::sort(edges.begin(), edges.end(), [](const EdgeUse& a, const EdgeUse& b) {
    return a.lo != b.lo ? a.lo < b.lo : a.hi != b.hi ? a.hi < b.hi : a.tri < b.tri;
  });
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    int count = 0;
    for (; j < edges.size() && edges[j].lo == edges[i].lo && edges[j].hi == edges[i].hi; ++j) count += edges[j].sign;
    const uint32_t u = corner(edges[i].tri, edges[i].k), v = corner(edges[i].tri, edges[i].k + 1);
    if (count != 0 && segmentEntersTriangle(soupVertex(soup, u), soupVertex(soup, v), t, n, margin))
      return std::nullopt;
    i = j;
  }

  // Per triangle of S its prism's piece of T, and |s| at the piece's corners.
  VerticalBound out;
  out.upper = -1;
  const dvec3 centroid = (t[0] + t[1] + t[2]) / 3.0;
  bool centroidCovered = false;
  for (uint32_t tri : near) {
    const dvec3* c = s.triangle(tri);
    const glm::dvec4& plane = s.planes[tri];
    const dvec3 m(plane);
    const double cosine = glm::dot(m, n);
    dvec3 poly[8] = {t[0], t[1], t[2]};
    int size = 3;
    bool holdsCentroid = true;
    for (int k = 0; k < 3 && size > 0; ++k) {
      dvec3 inward = glm::cross(n, c[(k + 1) % 3] - c[k]);
      if (glm::dot(c[(k + 2) % 3] - c[k], inward) < 0) inward = -inward;
      holdsCentroid = holdsCentroid && glm::dot(centroid - c[k], inward) >= 0;
      size = clipToHalfSpace(poly, size, c[k], inward);
    }
    centroidCovered = centroidCovered || holdsCentroid;
    for (int a = 0; a < size; ++a) {
      const double along = std::abs(glm::dot(m, poly[a]) + plane.w) / cosine;
      if (along > out.upper) out.upper = along, out.farthest = poly[a];
    }
  }
  if (!centroidCovered || out.upper < 0) return std::nullopt;
  // The strip along T's edges (reachIn), and the clipped corners' rounding (double arithmetic on the
  // order of the extent: far below 1e-12 of it).
  out.upper += reachIn + 1e-12 * (extent + glm::length(centroid) + glm::length(hi - lo));
  return out;
}

}  // namespace toonbake
