// See hausdorff_bound.h.
#include "mesh/hausdorff_bound.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "mesh/convex_clip.h"
#include "mesh/vertical_bound.h"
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
constexpr size_t kBlock = 256;                  // vertices or triangles per parallel work item
constexpr size_t kWave = 32;                    // triangles refined against one lower bound (phase 2)

// A (sub-)triangle with what its corners' searches found (kept, so that a
// split searches only the three new midpoints and the four centroids).
struct Corner {
  dvec3 p;
  NearestTriangle nearest;
};

struct Node {
  Corner c[3];
  double upper = 0;  // max over the node of the distance to the surface, bounded above
  uint32_t inner = UINT32_MAX;  // the triangle found for the centroid, if searched: a hint for the children
};

struct Search {
  const TriangleGrid& to;
  double enough;  // early exit of the searches (0.5 x the lower bound given): deterministic
  double tolerance = 0, absolute = 0;
  size_t points = 0;
  double lower = 0;  // the largest exact distance seen

  // A bound at or below this settles a node: the dearer bounds are not tried.
  double settled() const { return lower * (1 + tolerance) + absolute; }

  // hints: the triangles found for the corners p lies between.
  Corner corner(const dvec3& p, std::initializer_list<uint32_t> hints) {
    Corner c{p, nearestTriangle(to, p, enough, hints)};
    ++points;
    // A distance at most `enough` may be to a triangle that is not the
    // nearest; it is below the lower bound in force and changes no maximum.
    if (c.nearest.distanceSq > enough * enough) lower = std::max(lower, std::sqrt(c.nearest.distanceSq));
    return c;
  }

  // Upper bounds on the node's max of d(., S), the smallest kept: the
  // distance from one fixed triangle of the surface is convex, so its maximum
  // over the node is at a corner (tight where one surface triangle covers the
  // node; candidates: the triangles found for the corners and the centroid);
  // the same over the two halves of the node cut where two adjacent
  // candidates meet (hingeBound: tight across the surface's edges, where no
  // single candidate is); and d(., S) is 1-Lipschitz (tight for small nodes).
  Node bound(const Corner& a, const Corner& b, const Corner& c) {
    Node n{{a, b, c}, HUGE_VAL};
    // The centroid is searched only when the corners' candidates do not
    // settle the node already (most nodes near the surface).
    Corner m;
    const Corner* pts[4] = {&n.c[0], &n.c[1], &n.c[2], &m};
    const TriangleSoup& s = *to.soup;
    uint32_t candidates[4];
    int count = 0;
    for (int k = 0; k < 4; ++k) {
      if (k == 3) {
        if (n.upper <= settled()) return n;
        m = corner((a.p + b.p + c.p) / 3.0, {a.nearest.triangle, b.nearest.triangle, c.nearest.triangle});
        n.inner = m.nearest.triangle;
      }
      // d(pts[k], S) is at most the distance to the triangle found for it.
      double reach = 0;
      for (int j = 0; j < 3; ++j) reach = std::max(reach, glm::length(n.c[j].p - pts[k]->p));
      n.upper = std::min(n.upper, std::sqrt(pts[k]->nearest.distanceSq) + reach);
      const uint32_t t = pts[k]->nearest.triangle;
      bool seen = t == UINT32_MAX;
      for (int j = 0; j < count && !seen; ++j) seen = candidates[j] == t;
      if (seen) continue;
      candidates[count++] = t;
      double u = 0;
      for (int j = 0; j < 3 && u < n.upper; ++j) u = std::max(u, std::sqrt(gridTriangleDistanceSq(to, t, n.c[j].p)));
      n.upper = std::min(n.upper, u);
    }
    for (int i = 0; i < count && n.upper > settled(); ++i)
      for (int j = i + 1; j < count && n.upper > settled(); ++j)
        n.upper = std::min(n.upper, hingeBound(n, candidates[i], candidates[j], n.upper));
    if (n.upper <= settled()) return n;
    // A vertex two candidates share: the fan of triangles around it.
    uint32_t tried[6];
    int triedCount = 0;
    for (int i = 0; i < count; ++i)
      for (int j = i + 1; j < count; ++j)
        for (size_t ci = 0; ci < 3; ++ci) {
          const uint32_t v = to.weld.empty() ? UINT32_MAX : to.weld[s.indices[3 * size_t(candidates[i]) + ci]];
          bool shared = false;
          for (size_t cj = 0; cj < 3 && !shared; ++cj) shared = to.weld[s.indices[3 * size_t(candidates[j]) + cj]] == v;
          if (!shared || std::find(tried, tried + triedCount, v) != tried + triedCount || triedCount == 6) continue;
          tried[triedCount++] = v;
          n.upper = std::min(n.upper, fanBound(n, v, n.upper));
          if (n.upper <= settled()) return n;
        }
    return n;
  }

  // The closed fan of surface triangles around vertex v (TriangleGrid):
  // around the axis through v along the fan's mean normal, the planes
  // through the axis and each fan edge cut space into sectors, one per fan
  // triangle. Each sector's piece of the node is convex, and over it the
  // distance to that sector's triangle peaks at the piece's vertices. The
  // max over the pieces bounds the node (tight near a vertex where the
  // surface is nearly flat, where no one or two candidates are).
  // HUGE_VAL: no closed fan, or one that does not project one-to-one around
  // its axis (a sector of 180 degrees or more, or edges out of order).
  double fanBound(const Node& n, uint32_t v, double stopAbove) const {
    if (v == UINT32_MAX || size_t(v) + 1 >= to.fanStart.size()) return HUGE_VAL;
    const uint32_t b = to.fanStart[v], e = to.fanStart[v + 1];
    const size_t k = e - b;
    if (k < 3 || k > 16) return HUGE_VAL;
    const TriangleSoup& s = *to.soup;
    const dvec3 pv = soupVertex(s, v);
    const dvec3 axis = to.fanAxis[v];
    // Fan triangle i is (v, rim[i], rim[i + 1]); sector i is
    // dot(p - v, m[i]) >= 0 and dot(p - v, m[i + 1]) <= 0, m[i] = axis x
    // (rim[i] - v) (the grid checked that the sectors turn once around).
    dvec3 rim[17], m[17];
    for (size_t i = 0; i < k; ++i) rim[i] = soupVertex(s, to.fanRim[b + i]);
    rim[k] = rim[0];
    for (size_t i = 0; i <= k; ++i) m[i] = glm::cross(axis, rim[i] - pv);
    double worst = 0;
    for (size_t i = 0; i < k; ++i) {
      // The node clipped to sector i.
      dvec3 poly[8] = {n.c[0].p, n.c[1].p, n.c[2].p};
      int size = clipToHalfSpace(poly, 3, pv, m[i]);
      size = clipToHalfSpace(poly, size, pv, -m[i + 1]);
      for (int a = 0; a < size; ++a) {
        worst = std::max(worst, std::sqrt(triangleDistanceSq(poly[a], pv, rim[i], rim[i + 1])));
        if (worst > stopAbove) return HUGE_VAL;
      }
    }
    return worst;
  }

  // Two surface triangles t1, t2 that share an edge (by position): the plane
  // through that edge halfway between the two triangles' directions away
  // from it cuts the node into two convex pieces; over the piece on t1's side
  // d(., t1) peaks at the piece's vertices, and likewise for t2. Their max
  // bounds the node. HUGE_VAL when t1 and t2 share no edge.
  double hingeBound(const Node& n, uint32_t t1, uint32_t t2, double stopAbove) const {
    const dvec3* v1 = to.triangle(t1);
    const dvec3* v2 = to.triangle(t2);
    int shared1[2], shared2[2], found = 0;
    for (int i = 0; i < 3 && found < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (v1[i] == v2[j]) {
          if (found < 2) shared1[found] = i, shared2[found] = j;
          ++found;
          break;
        }
    if (found != 2) return HUGE_VAL;
    const dvec3 e0 = v1[shared1[0]], e = v1[shared1[1]] - e0;
    const double len2 = glm::dot(e, e);
    if (!(len2 > 0)) return HUGE_VAL;
    // Each triangle's third corner, made perpendicular to the edge: the
    // direction the triangle extends in from it.
    auto away = [&](const dvec3* v, const int* shared) {
      const dvec3 w = v[3 - shared[0] - shared[1]] - e0;
      const dvec3 d = w - e * (glm::dot(w, e) / len2);
      const double l = glm::length(d);
      return l > 0 ? d / l : dvec3(0.0);
    };
    const dvec3 u1 = away(v1, shared1), u2 = away(v2, shared2);
    const dvec3 normal = u1 - u2;  // t1's side: dot(p - e0, normal) >= 0
    if (!(glm::dot(normal, normal) > 1e-24)) return HUGE_VAL;
    double side[3];
    for (int k = 0; k < 3; ++k) side[k] = glm::dot(n.c[k].p - e0, normal);
    double worst = 0;
    auto at = [&](const dvec3& p, uint32_t t) {
      worst = std::max(worst, std::sqrt(gridTriangleDistanceSq(to, t, p)));
      return worst <= stopAbove;
    };
    // Corners to their side's triangle; the cut points on crossing edges to both.
    for (int k = 0; k < 3; ++k)
      if (!at(n.c[k].p, side[k] >= 0 ? t1 : t2)) return HUGE_VAL;
    for (int k = 0; k < 3; ++k) {
      const int l = (k + 1) % 3;
      if ((side[k] >= 0) == (side[l] >= 0)) continue;
      const double f = side[k] / (side[k] - side[l]);
      const dvec3 q = n.c[k].p + f * (n.c[l].p - n.c[k].p);
      if (!at(q, t1) || !at(q, t2)) return HUGE_VAL;
    }
    return worst;
  }
};

struct TriangleBound {
  double upper = 0, lower = 0;
  size_t points = 0, cells = 0, unrefined = 0, flush = 0;
};

// The farthest lattice point of the triangle (n = ceil(longest edge /
// spacing) subdivisions, no cap): exact with the running maximum's early exit.
double latticeMax(const dvec3 (&tri)[3], const TriangleGrid& to, double spacing, size_t& points) {
  const double longest =
      std::max({glm::length(tri[1] - tri[0]), glm::length(tri[2] - tri[1]), glm::length(tri[0] - tri[2])});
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

// The triangle of the other surface with exactly these three corners
// (welded vertices of `to`, any order), or UINT32_MAX.
uint32_t sameTriangle(const TriangleGrid& to, const uint32_t (&w)[3]) {
  uint32_t want[3] = {w[0], w[1], w[2]};
  std::sort(want, want + 3);
  const std::vector<uint32_t>& idx = to.soup->indices;
  for (uint32_t i = to.incidentStart[w[0]]; i < to.incidentStart[w[0] + 1]; ++i) {
    const size_t t = to.incident[i];
    uint32_t have[3] = {to.weld[idx[3 * t]], to.weld[idx[3 * t + 1]], to.weld[idx[3 * t + 2]]};
    std::sort(have, have + 3);
    if (have[0] == want[0] && have[1] == want[1] && have[2] == want[2]) return uint32_t(t);
  }
  return UINT32_MAX;
}

// The root node of a triangle: corners from the per-vertex searches, the
// centroid searched here if they do not settle it. onOther[v]: the welded
// vertex of `to` at v's position (UINT32_MAX: none). A triangle the
// simplification left as it was lies on the other surface:
// its corners' candidate is that triangle, at distance 0, which settles it
// at once.
Node rootNode(const TriangleSoup& from, size_t t, const std::vector<NearestTriangle>& vertexNearest,
              const std::vector<uint32_t>& onOther, Search& search) {
  Corner c[3];
  uint32_t w[3];
  bool allOn = true;
  for (size_t k = 0; k < 3; ++k) {
    const uint32_t v = from.indices[3 * t + k];
    c[k] = Corner{soupVertex(from, v), vertexNearest[v]};
    w[k] = onOther[v];
    allOn = allOn && w[k] != UINT32_MAX;
  }
  if (allOn)
    if (const uint32_t same = sameTriangle(search.to, w); same != UINT32_MAX) {
      for (Corner& corner : c) corner.nearest = NearestTriangle{0.0, same};
      return search.bound(c[0], c[1], c[2]);
    }
  // A corner on a vertex of the other surface is at distance 0 from each of
  // that vertex's triangles; the candidate it brings is the one nearest to
  // the triangle's inside next to that corner (the other surface's triangle
  // under it there), not the vertex's first triangle.
  const dvec3 centroid = (c[0].p + c[1].p + c[2].p) / 3.0;
  for (size_t k = 0; k < 3; ++k) {
    if (w[k] == UINT32_MAX) continue;
    const dvec3 inside = c[k].p + 0.25 * (centroid - c[k].p);
    double best = HUGE_VAL;
    for (uint32_t i = search.to.incidentStart[w[k]]; i < search.to.incidentStart[w[k] + 1]; ++i) {
      const uint32_t candidate = search.to.incident[i];
      const double d = gridTriangleDistanceSq(search.to, candidate, inside);
      if (d < best) best = d, c[k].nearest.triangle = candidate;
    }
  }
  return search.bound(c[0], c[1], c[2]);
}

// Best-first branch and bound over one triangle from its root node: the
// node of the largest bound is split until every bound is within the
// tolerance of the lower bound or the budget is spent (then the largest bound
// left stands).
TriangleBound refineOne(const Node& root, const TriangleGrid& to, double lower0, double tolerance, double absolute,
                        double diagonal, double meanArea) {
  const dvec3 tri[3] = {root.c[0].p, root.c[1].p, root.c[2].p};
  const double area = glm::length(glm::cross(tri[1] - tri[0], tri[2] - tri[0])) / 2;
  const size_t budget = size_t(std::min(
      double(kNodeBudgetMax), double(kNodeBudget) + double(kNodeBudgetPerCovered) * area / std::max(meanArea, 1e-300)));
  Search search{to, 0.5 * lower0, tolerance, absolute};
  search.lower = lower0;
  auto byUpper = [](const Node& x, const Node& y) { return x.upper < y.upper; };
  std::vector<Node> heap = {root};
  TriangleBound out;
  out.cells = 1;
  // Flush with the surface: corners, centroid and edge midpoints all on it
  // (a level lying in its LOD0's plane). No single candidate covers a node
  // of such a triangle and the Lipschitz bound would need nodes of the
  // tolerance's size, so it is taken as on the surface, as the sampled
  // lattice found it (a hole in the surface under it would be missed), and counted.
  {
    bool flush = true;
    for (int k = 0; k < 3 && flush; ++k) flush = root.c[k].nearest.distanceSq <= absolute * absolute;
    for (int k = 0; k < 3 && flush; ++k)
      flush = search.corner((root.c[k].p + root.c[(k + 1) % 3].p) / 2.0,
                            {root.c[k].nearest.triangle, root.c[(k + 1) % 3].nearest.triangle})
                  .nearest.distanceSq <= absolute * absolute;
    if (flush) {
      const Corner m = search.corner((tri[0] + tri[1] + tri[2]) / 3.0, {root.c[0].nearest.triangle,
                                                                         root.c[1].nearest.triangle,
                                                                         root.c[2].nearest.triangle});
      if (m.nearest.distanceSq <= absolute * absolute) {
        out.flush = 1;
        out.upper = out.lower = search.lower;
        out.points = search.points;
        return out;
      }
    }
  }
  // A coarse triangle over a finely tessellated curved patch: the distance
  // along its normal (vertical_bound.h) often settles it at once, where the
  // bounds below would cut it to the patch's triangles' size first.
  if (heap.front().upper > search.settled() && area > 4 * meanArea) {
    const std::initializer_list<uint32_t> near = {root.inner, root.c[0].nearest.triangle, root.c[1].nearest.triangle,
                                                  root.c[2].nearest.triangle};
    if (const std::optional<VerticalBound> v = verticalBound(tri, to, root.upper, near);
        v && v->upper < heap.front().upper) {
      heap.front().upper = v->upper;
      search.corner(v->farthest, near);
    }
  }
  while (true) {
    const Node& top = heap.front();
    if (top.upper <= search.settled()) break;
    if (out.cells + 4 > budget) {
      // Not settled within the budget (typically a level lying in its
      // LOD0's plane over many small triangles: no one candidate covers a
      // node, and the Lipschitz bound needs nodes of the tolerance's size).
      // What is left unsettled is sampled instead, on a lattice whose gap is
      // bounded (no cap on the subdivisions), and the triangle counted as not
      // certified; the settled nodes keep their bounds. (Sampling only those
      // nodes, not the whole triangle: the same gap for a fraction of the
      // points, as the settled ones are most of its area.)
      out.unrefined = 1;
      const double settled = search.settled();
      double upper = search.lower;
      for (const Node& node : heap) {
        if (node.upper <= settled) {
          upper = std::max(upper, node.upper);
          continue;
        }
        const dvec3 corners[3] = {node.c[0].p, node.c[1].p, node.c[2].p};
        upper = std::max(upper, latticeMax(corners, to, diagonal * kFallbackSpacing, search.points));
      }
      out.upper = upper;
      out.lower = search.lower;
      out.points = search.points;
      return out;
    }
    std::pop_heap(heap.begin(), heap.end(), byUpper);
    const Node n = heap.back();
    heap.pop_back();
    const Corner ab = search.corner((n.c[0].p + n.c[1].p) / 2.0,
                                    {n.inner, n.c[0].nearest.triangle, n.c[1].nearest.triangle}),
                 bc = search.corner((n.c[1].p + n.c[2].p) / 2.0,
                                    {n.inner, n.c[1].nearest.triangle, n.c[2].nearest.triangle}),
                 ca = search.corner((n.c[2].p + n.c[0].p) / 2.0,
                                    {n.inner, n.c[2].nearest.triangle, n.c[0].nearest.triangle});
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

struct Directed {
  double upper = 0, lower = 0;
  size_t points = 0, cells = 0, unrefined = 0, flush = 0;
};

// Two phases, each deterministic for any thread count:
// 1. Every referenced vertex's nearest triangle, exactly (a vertex is a
//    corner of several triangles: searched once), then every triangle's root
//    bound (its centroid searched, early exit at half the vertices' maximum).
//    The largest exact distance seen is the first lower bound.
// 2. Triangles by root bound, largest first, in waves of kWave: a triangle
//    whose root bound exceeds the lower bound (plus the tolerance) is refined
//    against the lower bound at the start of its wave; the wave's lower
//    bounds raise it for the next. The first triangle settled by its root
//    settles every one after it. So only the triangles that could hold the
//    maximum are refined, and the lower bound that settles the rest comes
//    from the refinement of the farthest ones.
Directed directedBound(const TriangleSoup& from, const TriangleGrid& to, double tolerance, double absolute,
                       double diagonal, int threads, double seed) {
  Directed d;
  const size_t triangles = from.triangleCount();
  if (triangles == 0) return d;
  if (to.soup->triangleCount() == 0) {
    d.upper = d.lower = HUGE_VAL;
    return d;
  }
  const size_t vertexCount = from.positions.size() / 3;
  std::vector<uint8_t> referenced(vertexCount, 0);
  for (uint32_t i : from.indices) referenced[i] = 1;
  std::vector<NearestTriangle> vertexNearest(vertexCount);
  const size_t vertexBlocks = (vertexCount + kBlock - 1) / kBlock;
  std::vector<double> blockLower(std::max(vertexBlocks, (triangles + kBlock - 1) / kBlock), 0.0);
  // A vertex at exactly the position of one of the other surface's (every
  // level vertex is an LOD0 vertex bit for bit, and most LOD0 vertices stay
  // in the level) is at distance 0 from that vertex's triangles: no search.
  std::vector<uint32_t> onOther(vertexCount, UINT32_MAX);
  parallelFor(vertexBlocks, threads, [&](size_t blk) {
    double m = 0;
    // The previous vertex's triangle starts each search (consecutive
    // vertices are mostly neighbours): its distance prunes the grid's
    // triangles; the nearest distance found is the same.
    uint32_t previous = UINT32_MAX;
    for (size_t v = blk * kBlock; v < std::min(vertexCount, (blk + 1) * kBlock); ++v)
      if (referenced[v]) {
        const uint32_t w = weldedVertexAt(to, &from.positions[3 * v]);
        if (w != UINT32_MAX && to.incidentStart[w] < to.incidentStart[w + 1]) {
          onOther[v] = w;
          vertexNearest[v] = NearestTriangle{0.0, to.incident[to.incidentStart[w]]};
          continue;
        }
        vertexNearest[v] = nearestTriangle(to, soupVertex(from, uint32_t(v)), 0, {previous});
        previous = vertexNearest[v].triangle;
        m = std::max(m, vertexNearest[v].distanceSq);
      }
    blockLower[blk] = std::sqrt(m);
  });
  double vertexLower = seed;
  for (size_t b = 0; b < vertexBlocks; ++b) vertexLower = std::max(vertexLower, blockLower[b]);
  d.points = std::count(referenced.begin(), referenced.end(), uint8_t(1));

  const size_t blocks = (triangles + kBlock - 1) / kBlock;
  std::vector<Node> roots(triangles);
  std::vector<size_t> blockPoints(blocks, 0);
  std::fill(blockLower.begin(), blockLower.end(), 0.0);
  parallelFor(blocks, threads, [&](size_t blk) {
    Search search{to, 0.5 * vertexLower, tolerance, absolute};
    search.lower = vertexLower;
    for (size_t t = blk * kBlock; t < std::min(triangles, (blk + 1) * kBlock); ++t)
      roots[t] = rootNode(from, t, vertexNearest, onOther, search);
    blockLower[blk] = search.lower;
    blockPoints[blk] = search.points;
  });
  double lower = vertexLower;
  for (size_t b = 0; b < blocks; ++b) lower = std::max(lower, blockLower[b]), d.points += blockPoints[b];
  d.cells = triangles;

  // Roots settled already only raise the result; the others, largest first.
  auto settledBelow = [&] { return lower * (1 + tolerance) + absolute; };  // Search::settled() for this lower
  double upper = 0;
  std::vector<uint32_t> order;
  for (uint32_t t = 0; t < uint32_t(triangles); ++t)
    if (roots[t].upper > settledBelow()) order.push_back(t);
    else upper = std::max(upper, roots[t].upper);
  std::sort(order.begin(), order.end(), [&](uint32_t x, uint32_t y) {
    return roots[x].upper > roots[y].upper || (roots[x].upper == roots[y].upper && x < y);
  });
  const double meanArea = to.meanTriangleArea;
  const size_t unsettled = order.size();
  std::vector<TriangleBound> wave;
  for (size_t i = 0; i < unsettled; i += kWave) {
    const double settled = settledBelow();
    if (roots[order[i]].upper <= settled) {
      upper = std::max(upper, roots[order[i]].upper);  // and every later root is lower
      break;
    }
    const size_t n = std::min(kWave, unsettled - i);
    wave.assign(n, TriangleBound{});
    parallelFor(n, threads, [&](size_t k) {
      const Node& root = roots[order[i + k]];
      if (root.upper <= settled) {
        wave[k].upper = root.upper;
        return;
      }
      wave[k] = refineOne(root, to, lower, tolerance, absolute, diagonal, meanArea);
      wave[k].cells -= 1;  // the root is counted already
    });
    for (const TriangleBound& b : wave) {
      upper = std::max(upper, b.upper);
      lower = std::max(lower, b.lower);
      d.points += b.points, d.cells += b.cells, d.unrefined += b.unrefined, d.flush += b.flush;
    }
  }
  d.lower = lower;
  d.upper = std::max(upper, lower);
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

HausdorffBound bound(const PreparedSurface& a, const TriangleSoup& b, double tolerance, int threads,
                     double absoluteGiven) {
  if (threads <= 0) threads = hardwareThreads();
  const double diagonal = boxDiagonal(*a.soup, b);
  const double absolute = std::max(1e-6 * diagonal, absoluteGiven);
  const TriangleGrid gridB = buildTriangleGrid(b);
  // The symmetric distance is the larger direction's, so the second
  // direction need only be bounded to the tolerance of the first one's lower
  // bound where it is below it: its nodes settle against that, and its
  // searches stop early at half of it (before, the level's side started from
  // 0, every level vertex being on LOD0, and searched every centroid exactly).
  const Directed f = directedBound(*a.soup, gridB, tolerance, absolute, diagonal, threads, 0);
  const Directed r = directedBound(b, a.grid, tolerance, absolute, diagonal, threads, f.lower);
  HausdorffBound h;
  h.forward = f.upper;
  h.backward = r.upper;
  h.upper = std::max(f.upper, r.upper);
  h.lower = std::max(f.lower, r.lower);
  h.points = f.points + r.points;
  h.cells = f.cells + r.cells;
  h.unrefined = f.unrefined + r.unrefined;
  h.flush = f.flush + r.flush;
  return h;
}

}  // namespace

HausdorffBound hausdorffBound(const PreparedSurface& a, const TriangleSoup& b, double tolerance, int threads,
                              double absolute) {
  return bound(a, b, tolerance, threads, absolute);
}

HausdorffBound hausdorffBound(const TriangleSoup& a, const TriangleSoup& b, double tolerance, int threads,
                              double absolute) {
  return bound(*prepareSurface(a), b, tolerance, threads, absolute);
}

}  // namespace toonbake
