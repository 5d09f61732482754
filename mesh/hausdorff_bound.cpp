// See hausdorff_bound.h.
#include "mesh/hausdorff_bound.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "scene/parallel_for.h"

namespace toonbake {

namespace {

using glm::dvec3;

// Sub-triangles per triangle of the measured mesh: 256, and 8 more per
// surface triangle of the other mesh its area could cover (a long level
// triangle over a finely tessellated curve needs nodes of their size), at
// most 65,536.
constexpr size_t kNodeBudget = 256, kNodeBudgetPerCovered = 8, kNodeBudgetMax = 65536;
constexpr double kFallbackSpacing = 1.0 / 512;  // of the bounding-box diagonal: the fallback lattice
constexpr size_t kBlock = 256;        // triangles per parallel work item

// A (sub-)triangle with what its corners' searches found (kept, so that a
// split searches only the three new midpoints and the four centroids).
struct Corner {
  dvec3 p;
  NearestTriangle nearest;
};

struct Node {
  Corner c[3];
  double upper = 0;  // max over the node of the distance to the surface, bounded above
};

struct Search {
  const TriangleGrid& to;
  double enough;  // early exit of the searches (0.5 x the lower bound given): deterministic
  size_t points = 0;
  double lower = 0;  // the largest exact distance seen

  Corner corner(const dvec3& p) {
    Corner c{p, nearestTriangle(to, p, enough)};
    ++points;
    // A distance at most `enough` may be to a triangle that is not the
    // nearest; it is below the lower bound in force and changes no maximum.
    if (c.nearest.distanceSq > enough * enough) lower = std::max(lower, std::sqrt(c.nearest.distanceSq));
    return c;
  }

  // Two upper bounds on the node's max of d(., S), the smaller kept: the
  // distance from one fixed triangle of the surface is convex, so its maximum
  // over the node is at a corner (tight where one surface triangle covers the
  // node; candidates: the triangles found for the corners and the centroid);
  // and d(., S) is 1-Lipschitz (tight for small nodes).
  Node bound(const Corner& a, const Corner& b, const Corner& c) {
    Node n{{a, b, c}, HUGE_VAL};
    const Corner m = corner((a.p + b.p + c.p) / 3.0);
    const Corner* pts[4] = {&n.c[0], &n.c[1], &n.c[2], &m};
    const TriangleSoup& s = *to.soup;
    for (int k = 0; k < 4; ++k) {
      // d(pts[k], S) is at most the distance to the triangle found for it.
      double reach = 0;
      for (int j = 0; j < 3; ++j) reach = std::max(reach, glm::length(n.c[j].p - pts[k]->p));
      n.upper = std::min(n.upper, std::sqrt(pts[k]->nearest.distanceSq) + reach);
      const uint32_t t = pts[k]->nearest.triangle;
      bool seen = t == UINT32_MAX;
      for (int j = 0; j < k && !seen; ++j) seen = pts[j]->nearest.triangle == t;
      if (seen) continue;
      const dvec3 p0 = soupVertex(s, s.indices[3 * size_t(t)]), p1 = soupVertex(s, s.indices[3 * size_t(t) + 1]),
                  p2 = soupVertex(s, s.indices[3 * size_t(t) + 2]);
      double u = 0;
      for (int j = 0; j < 3 && u < n.upper; ++j) u = std::max(u, std::sqrt(triangleDistanceSq(n.c[j].p, p0, p1, p2)));
      n.upper = std::min(n.upper, u);
    }
    return n;
  }
};

struct TriangleBound {
  double upper = 0, lower = 0;
  size_t points = 0, cells = 0, unrefined = 0, flush = 0;
};

// The farthest lattice point of the triangle (n = ceil(longest edge /
// spacing) subdivisions, no cap): exact with the running maximum's early exit.
double latticeMax(const dvec3 (&tri)[3], const TriangleGrid& to, double spacing, size_t& points) {
  const double longest = std::max({glm::length(tri[1] - tri[0]), glm::length(tri[2] - tri[1]),
                                   glm::length(tri[0] - tri[2])});
  const int n = std::max(1, int(std::ceil(longest / std::max(spacing, 1e-300))));
  double m = 0;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; i + j <= n; ++j) {
      const dvec3 q = (double(i) * tri[0] + double(j) * tri[1] + double(n - i - j) * tri[2]) / double(n);
      m = std::max(m, std::sqrt(nearestTriangle(to, q, m).distanceSq));
      ++points;
    }
  return m;
}

// Best-first branch and bound over one triangle: the node of the largest
// bound is split until every bound is within the tolerance of the lower
// bound or the budget is spent (then the largest bound left stands).
TriangleBound boundOne(const dvec3 (&tri)[3], const TriangleGrid& to, double lower0, double tolerance,
                       double absolute, double diagonal, double meanArea) {
  const double area = glm::length(glm::cross(tri[1] - tri[0], tri[2] - tri[0])) / 2;
  const size_t budget = size_t(std::min(
      double(kNodeBudgetMax), double(kNodeBudget) + double(kNodeBudgetPerCovered) * area / std::max(meanArea, 1e-300)));
  Search search{to, 0.5 * lower0};
  search.lower = lower0;
  auto byUpper = [](const Node& x, const Node& y) { return x.upper < y.upper; };
  std::vector<Node> heap;
  heap.push_back(search.bound(search.corner(tri[0]), search.corner(tri[1]), search.corner(tri[2])));
  TriangleBound out;
  out.cells = 1;
  // Flush with the surface: corners, centroid and edge midpoints all on it
  // (a level lying in its LOD0's plane). No single candidate covers a node
  // of such a triangle and the Lipschitz bound would need nodes of the
  // tolerance's size, so it is taken as on the surface, as the sampled
  // lattice found it (a hole in the surface under it would be missed), and counted.
  {
    const Node& root = heap.front();
    bool flush = true;
    for (int k = 0; k < 3 && flush; ++k) flush = root.c[k].nearest.distanceSq <= absolute * absolute;
    for (int k = 0; k < 3 && flush; ++k)
      flush = search.corner((root.c[k].p + root.c[(k + 1) % 3].p) / 2.0).nearest.distanceSq <= absolute * absolute;
    if (flush && root.upper > search.lower * (1 + tolerance) + absolute) {
      const Corner m = search.corner((tri[0] + tri[1] + tri[2]) / 3.0);
      if (m.nearest.distanceSq <= absolute * absolute) {
        out.flush = 1;
        out.upper = out.lower = search.lower;
        out.points = search.points;
        return out;
      }
    }
  }
  while (true) {
    const Node& top = heap.front();
    if (top.upper <= search.lower * (1 + tolerance) + absolute) break;
    if (out.cells + 4 > budget) {
      // Not settled within the budget (typically a level lying in its
      // LOD0's plane over many small triangles: no one candidate covers a
      // node, and the Lipschitz bound needs nodes of the tolerance's size).
      // The triangle is sampled instead, on a lattice whose gap is bounded
      // (no cap on the subdivisions), and counted as not certified.
      out.unrefined = 1;
      out.upper = std::max(search.lower, latticeMax(tri, to, diagonal * kFallbackSpacing, search.points));
      out.lower = search.lower;
      out.points = search.points;
      return out;
    }
    std::pop_heap(heap.begin(), heap.end(), byUpper);
    const Node n = heap.back();
    heap.pop_back();
    const Corner ab = search.corner((n.c[0].p + n.c[1].p) / 2.0), bc = search.corner((n.c[1].p + n.c[2].p) / 2.0),
                 ca = search.corner((n.c[2].p + n.c[0].p) / 2.0);
    for (const Node& child : {search.bound(n.c[0], ab, ca), search.bound(ab, n.c[1], bc), search.bound(ca, bc, n.c[2]),
                              search.bound(ab, bc, ca)}) {
      heap.push_back(child);
      std::push_heap(heap.begin(), heap.end(), byUpper);
    }
    out.cells += 4;
  }
  out.upper = heap.front().upper;
  out.lower = search.lower;
  out.points = search.points;
  return out;
}

void triangleOf(const TriangleSoup& s, size_t t, dvec3 (&out)[3]) {
  for (size_t k = 0; k < 3; ++k) out[k] = soupVertex(s, s.indices[3 * t + k]);
}

struct Directed {
  double upper = 0, lower = 0;
  size_t points = 0, cells = 0, unrefined = 0, flush = 0;
};

// sampled: the sampled directed distance (hausdorff.h), a lower bound that
// lets most triangles be settled at once.
Directed directedBound(const TriangleSoup& from, const TriangleGrid& to, double sampled, double tolerance,
                       double diagonal, int threads) {
  const double absolute = 1e-6 * diagonal;
  Directed d;
  if (from.triangleCount() == 0) return d;
  if (to.soup->triangleCount() == 0) {
    d.upper = d.lower = HUGE_VAL;
    return d;
  }
  d.lower = sampled;
  const double meanArea = to.meanTriangleArea;
  const size_t blocks = (from.triangleCount() + kBlock - 1) / kBlock;
  std::vector<TriangleBound> perBlock(blocks);
  parallelFor(blocks, threads, [&](size_t blk) {
    TriangleBound acc;
    for (size_t t = blk * kBlock; t < std::min(from.triangleCount(), (blk + 1) * kBlock); ++t) {
      dvec3 tri[3];
      triangleOf(from, t, tri);
      const TriangleBound b = boundOne(tri, to, d.lower, tolerance, absolute, diagonal, meanArea);
      acc.upper = std::max(acc.upper, b.upper);
      acc.lower = std::max(acc.lower, b.lower);
      acc.points += b.points, acc.cells += b.cells, acc.unrefined += b.unrefined, acc.flush += b.flush;
    }
    perBlock[blk] = acc;
  });
  for (const TriangleBound& b : perBlock) {
    d.upper = std::max(d.upper, b.upper);
    d.lower = std::max(d.lower, b.lower);
    d.points += b.points, d.cells += b.cells, d.unrefined += b.unrefined, d.flush += b.flush;
  }
  d.upper = std::max(d.upper, d.lower);
  return d;
}

double boxDiagonal(const TriangleSoup& a, const TriangleSoup& b) {
  dvec3 lo(HUGE_VAL), hi(-HUGE_VAL);
  for (const TriangleSoup* s : {&a, &b})
    for (uint32_t i : s->indices) {
      const dvec3 v = soupVertex(*s, i);
      lo = glm::min(lo, v), hi = glm::max(hi, v);
    }
  return lo.x <= hi.x ? glm::length(hi - lo) : 0.0;
}

HausdorffBound bound(const PreparedSurface& a, const TriangleSoup& b, double tolerance, int threads) {
  if (threads <= 0) threads = hardwareThreads();
  const double diagonal = boxDiagonal(*a.soup, b);
  const auto preparedB = prepareSurface(b);
  const HausdorffResult sampled = sampledHausdorff(a, *preparedB, 0, threads);
  const TriangleGrid& gridB = preparedB->grid;
  const Directed f = directedBound(*a.soup, gridB, sampled.forward, tolerance, diagonal, threads);
  const Directed r = directedBound(b, a.grid, sampled.backward, tolerance, diagonal, threads);
  HausdorffBound h;
  h.forward = f.upper;
  h.backward = r.upper;
  h.upper = std::max(f.upper, r.upper);
  h.lower = std::max(f.lower, r.lower);
  h.points = sampled.samples + f.points + r.points;
  h.cells = f.cells + r.cells;
  h.unrefined = f.unrefined + r.unrefined;
  h.flush = f.flush + r.flush;
  return h;
}

}  // namespace

HausdorffBound hausdorffBound(const PreparedSurface& a, const TriangleSoup& b, double tolerance, int threads) {
  return bound(a, b, tolerance, threads);
}

HausdorffBound hausdorffBound(const TriangleSoup& a, const TriangleSoup& b, double tolerance, int threads) {
  return bound(*prepareSurface(a), b, tolerance, threads);
}

}  // namespace toonbake
