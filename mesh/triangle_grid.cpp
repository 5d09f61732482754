// See triangle_grid.h.
#include "mesh/triangle_grid.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <vector>

namespace toonbake {

using glm::dvec3;

dvec3 soupVertex(const TriangleSoup& s, uint32_t i) {
  return {s.positions[3 * size_t(i)], s.positions[3 * size_t(i) + 1], s.positions[3 * size_t(i) + 2]};
}

namespace {

struct PositionBitsHash {
  size_t operator()(const std::array<uint32_t, 3>& b) const {
    return size_t((uint64_t(b[0]) * 0x9E3779B97F4A7C15ull) ^ (uint64_t(b[1]) * 0xC2B2AE3D27D4EB4Full) ^
                  (uint64_t(b[2]) * 0x165667B19E3779F9ull));
  }
};

double segmentDistanceSq(const dvec3& p, const dvec3& a, const dvec3& b) {
  const dvec3 ab = b - a, ap = p - a;
  const double len = glm::dot(ab, ab);
  double t = len > 0 ? glm::dot(ap, ab) / len : 0;
  t = std::clamp(t, 0.0, 1.0);
  const dvec3 d = ap - t * ab;
  return glm::dot(d, d);
}

}  // namespace

// Squared distance from p to triangle abc (closest point by Voronoi regions,
// after Ericson, Real-Time Collision Detection 5.1.5). Zero-area triangles
// fall back to their edges, where the region test would divide by zero.
namespace {

// Whether triangleDistanceSq takes abc as its edges (zero area up to rounding).
bool edgesOnly(const dvec3& a, const dvec3& b, const dvec3& c) {
  const dvec3 ab = b - a, ac = c - a;
  const dvec3 n = glm::cross(ab, ac);
  const double longest = std::max({glm::dot(ab, ab), glm::dot(ac, ac), glm::dot(c - b, c - b)});
  return glm::dot(n, n) <= 1e-24 * longest * longest;
}

double distanceSq(const dvec3& p, const dvec3& a, const dvec3& b, const dvec3& c, bool asEdges) {
  if (asEdges) return std::min({segmentDistanceSq(p, a, b), segmentDistanceSq(p, b, c), segmentDistanceSq(p, a, c)});
  const dvec3 ab = b - a, ac = c - a;
  const dvec3 ap = p - a;
  const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return glm::dot(ap, ap);
  const dvec3 bp = p - b;
  const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return glm::dot(bp, bp);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return segmentDistanceSq(p, a, b);
  const dvec3 cp = p - c;
  const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return glm::dot(cp, cp);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return segmentDistanceSq(p, a, c);
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return segmentDistanceSq(p, b, c);
  // Inside the face: distance to the plane.
  const dvec3 n = glm::cross(ab, ac);
  const double h = glm::dot(ap, n);
  return h * h / glm::dot(n, n);
}

}  // namespace

double triangleDistanceSq(const dvec3& p, const dvec3& a, const dvec3& b, const dvec3& c) {
  return distanceSq(p, a, b, c, edgesOnly(a, b, c));
}

double gridTriangleDistanceSq(const TriangleGrid& g, size_t t, const dvec3& p) {
  const dvec3* tri = g.triangle(t);
  return distanceSq(p, tri[0], tri[1], tri[2], g.edgesOnly[t] != 0);
}

namespace {

// The weld table's slot for this position (3 floats, by their bits): the
// slot holding the first vertex at it, or the empty slot where it goes.
size_t weldSlot(const TriangleGrid& g, const float* position) {
  std::array<uint32_t, 3> bits;
  std::memcpy(bits.data(), position, sizeof bits);
  const size_t mask = g.weldSlots.size() - 1;
  for (size_t i = PositionBitsHash()(bits) & mask;; i = (i + 1) & mask) {
    const uint32_t v = g.weldSlots[i];
    if (v == UINT32_MAX || std::memcmp(&g.soup->positions[3 * size_t(v)], bits.data(), sizeof bits) == 0) return i;
  }
}

// See TriangleGrid::weld / fanStart. Positions are welded exactly (a hash of
// their bits): seams that split a vertex for its UVs or normals still close
// the fan around it.
void buildVertexFans(TriangleGrid& g) {
  const TriangleSoup& s = *g.soup;
  const size_t vertices = s.positions.size() / 3, triangles = s.triangleCount();
  g.weld.resize(vertices);
  // Open addressing over the positions' bits (no allocation per vertex).
  size_t capacity = 16;
  while (capacity < 2 * vertices) capacity *= 2;
  g.weldSlots.assign(capacity, UINT32_MAX);
  for (size_t v = 0; v < vertices; ++v) {
    uint32_t& slot = g.weldSlots[weldSlot(g, &s.positions[3 * v])];
    if (slot == UINT32_MAX) slot = uint32_t(v);
    g.weld[v] = slot;
  }
  std::vector<uint32_t>& count = g.incidentStart;
  count.assign(vertices + 1, 0);
  for (size_t t = 0; t < triangles; ++t)
    for (size_t k = 0; k < 3; ++k) ++count[g.weld[s.indices[3 * t + k]] + 1];
  for (size_t v = 0; v < vertices; ++v) count[v + 1] += count[v];
  std::vector<uint32_t>& incident = g.incident;
  incident.assign(count[vertices], 0);
  std::vector<uint32_t> fill(count.begin(), count.end() - 1);
  for (size_t t = 0; t < triangles; ++t)
    for (size_t k = 0; k < 3; ++k) incident[fill[g.weld[s.indices[3 * t + k]]]++] = uint32_t(t);
  g.fanStart.assign(vertices + 1, 0);
  g.fanRim.clear();
  g.fanRim.reserve(incident.size());
  g.fanAxis.assign(vertices, dvec3(0.0));
  std::vector<uint32_t> nexts, prevs;
  for (size_t v = 0; v < vertices; ++v) {
    const uint32_t b = count[v], e = count[v + 1];
    // Each incident triangle as (v, next, previous) in its winding: the
    // triangle after it around v is the one whose `next` is its `previous`.
    auto corners = [&](uint32_t t, uint32_t& next, uint32_t& prev) {
      for (size_t k = 0; k < 3; ++k)
        if (g.weld[s.indices[3 * size_t(t) + k]] == v) {
          next = g.weld[s.indices[3 * size_t(t) + (k + 1) % 3]];
          prev = g.weld[s.indices[3 * size_t(t) + (k + 2) % 3]];
          return;
        }
    };
    // Walk from the first triangle: closed when the walk comes back to it
    // after exactly e - b steps (each triangle once), with one successor at
    // every step (none: a border; two: non-manifold). The rim is each
    // triangle's `next`, welded (the same position as the soup vertex).
    const size_t fanFirst = g.fanRim.size();
    bool closed = e - b >= 3;
    // Each incident triangle's (next, previous), looked up once (the walk
    // compares them k times each).
    if (closed) {
      nexts.resize(e - b), prevs.resize(e - b);
      for (uint32_t i = b; i < e; ++i) corners(incident[i], nexts[i - b], prevs[i - b]);
    }
    uint32_t at = 0;  // the walk's triangle: incident[b + at]
    for (uint32_t step = 0; closed && step < e - b; ++step) {
      const uint32_t prev = prevs[at];
      g.fanRim.push_back(nexts[at]);
      uint32_t found = UINT32_MAX;
      for (uint32_t i = 0; i < e - b && closed; ++i) {
        if (nexts[i] != prev) continue;
        closed = found == UINT32_MAX;
        found = i;
      }
      closed = closed && found != UINT32_MAX && (incident[b + found] == incident[b]) == (step + 1 == e - b);
      at = found;
    }
    // The axis; the fan is kept when it projects one to one around it.
    bool oneToOne = closed;
    if (oneToOne) {
      const dvec3 pv = soupVertex(s, uint32_t(v));
      const size_t k = e - b;
      dvec3 axis(0.0);
      for (size_t i = 0; i < k; ++i)
        axis += glm::cross(soupVertex(s, g.fanRim[fanFirst + i]) - pv,
                           soupVertex(s, g.fanRim[fanFirst + (i + 1) % k]) - pv);
      const double length = glm::length(axis);
      oneToOne = length > 0;
      if (oneToOne) {
        axis /= length;
        double turn = 0;
        for (size_t i = 0; i < k && oneToOne; ++i) {
          const dvec3 m0 = glm::cross(axis, soupVertex(s, g.fanRim[fanFirst + i]) - pv);
          const dvec3 m1 = glm::cross(axis, soupVertex(s, g.fanRim[fanFirst + (i + 1) % k]) - pv);
          const double angle = std::atan2(glm::dot(glm::cross(m0, m1), axis), glm::dot(m0, m1));
          oneToOne = angle > 0;
          turn += angle;
        }
        oneToOne = oneToOne && std::abs(turn - 2 * M_PI) <= 1e-6;
      }
      if (oneToOne) g.fanAxis[v] = axis;
    }
    if (!oneToOne) g.fanRim.resize(fanFirst);
    g.fanStart[v + 1] = uint32_t(g.fanRim.size());
  }
}

}  // namespace

uint32_t weldedVertexAt(const TriangleGrid& g, const float* position) {
  return g.weldSlots.empty() ? UINT32_MAX : g.weldSlots[weldSlot(g, position)];
}

TriangleGrid buildTriangleGrid(const TriangleSoup& s) {
  TriangleGrid g;
  g.soup = &s;
  dvec3 lo(HUGE_VAL), hi(-HUGE_VAL);
  for (uint32_t i : s.indices) {
    const dvec3 v = soupVertex(s, i);
    lo = glm::min(lo, v), hi = glm::max(hi, v);
  }
  if (s.indices.empty()) return g;
  const dvec3 ext = hi - lo;
  const double diag = glm::length(ext);
  const double floorExt = std::max(diag * 1e-3, 1e-30);
  const double volume = std::max(ext[0], floorExt) * std::max(ext[1], floorExt) * std::max(ext[2], floorExt);
  // Cells about the size of an average triangle (a surface, not a volume,
  // is binned), but no more than ~4 cells per triangle in total.
  const double target = double(std::max<size_t>(1, s.triangleCount()));
  double area = 0;
  for (size_t t = 0; t < s.triangleCount(); ++t) {
    const dvec3 a = soupVertex(s, s.indices[3 * t]);
    const dvec3 n = glm::cross(soupVertex(s, s.indices[3 * t + 1]) - a, soupVertex(s, s.indices[3 * t + 2]) - a);
    area += glm::length(n) / 2;
  }
  g.meanTriangleArea = area / target;
  g.cell = std::max({std::sqrt(area / target) * 0.7, std::cbrt(volume / (4 * target)), diag / 512.0, 1e-30});
  for (int k = 0; k < 3; ++k) g.dims[size_t(k)] = std::clamp(int(std::ceil(ext[k] / g.cell)), 1, 512);
  g.origin = lo;
  const size_t cells = size_t(g.dims[0]) * size_t(g.dims[1]) * size_t(g.dims[2]);
  g.start.assign(cells + 1, 0);
  g.corners.resize(3 * s.triangleCount());
  for (size_t i = 0; i < 3 * s.triangleCount(); ++i) g.corners[i] = soupVertex(s, s.indices[i]);
  g.edgesOnly.resize(s.triangleCount());
  for (size_t t = 0; t < s.triangleCount(); ++t)
    g.edgesOnly[t] = edgesOnly(g.corners[3 * t], g.corners[3 * t + 1], g.corners[3 * t + 2]) ? 1 : 0;
  g.planes.resize(s.triangleCount());
  for (size_t t = 0; t < s.triangleCount(); ++t) {
    const dvec3* tri = g.triangle(t);
    const dvec3 n = glm::cross(tri[1] - tri[0], tri[2] - tri[0]);
    const double len = glm::length(n);
    // A zero-area triangle (or one whose normal underflows) has no plane: 0, which rejects nothing.
    g.planes[t] = len > 0 && std::isfinite(len) ? glm::dvec4(n / len, -glm::dot(n / len, tri[0])) : glm::dvec4(0.0);
  }
  // The plane distance's rounding: a few ulps of the coordinates' magnitude,
  // far below any distance that matters (a billionth of a cell).
  const double magnitude = std::max(glm::length(lo), glm::length(hi));
  g.planeSlack = 1e-9 * g.cell + 1e-14 * magnitude;
  // A triangle goes into the cells of its box that its plane passes through
  // (a long slanted triangle's box holds many cells it never touches). The
  // test is conservative: a cell the triangle touches is always kept.
  g.boxes.resize(6 * s.triangleCount());
  for (size_t t = 0; t < s.triangleCount(); ++t)
    for (size_t k = 0; k < 3; ++k) {
      const double a = s.positions[3 * size_t(s.indices[3 * t]) + k],
                   b = s.positions[3 * size_t(s.indices[3 * t + 1]) + k],
                   c = s.positions[3 * size_t(s.indices[3 * t + 2]) + k];
      g.boxes[6 * t + k] = std::min({a, b, c});
      g.boxes[6 * t + 3 + k] = std::max({a, b, c});
    }
  auto forCells = [&](size_t t, auto&& fn) {
    const double* box = &g.boxes[6 * t];
    const int x0 = g.clampCell(box[0], 0), x1 = g.clampCell(box[3], 0);
    const int y0 = g.clampCell(box[1], 1), y1 = g.clampCell(box[4], 1);
    const int z0 = g.clampCell(box[2], 2), z1 = g.clampCell(box[5], 2);
    const glm::dvec4& plane = g.planes[t];
    const dvec3 n(plane);
    // Half a cell widened by a millionth (the binning's rounding), projected
    // on the normal, plus the plane's own rounding.
    const double reach = 0.5 * g.cell * (1 + 1e-6) * (std::abs(n.x) + std::abs(n.y) + std::abs(n.z)) + g.planeSlack;
    for (int z = z0; z <= z1; ++z)
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const dvec3 centre = g.origin + (dvec3(x, y, z) + 0.5) * g.cell;
          if (std::abs(glm::dot(n, centre) + plane.w) <= reach) fn(g.cellIndex(x, y, z));
        }
  };
  // The plane tests run once: each triangle's cells are kept for the fill.
  std::vector<uint32_t> cellsOf, cellsStart(s.triangleCount() + 1, 0);
  cellsOf.reserve(2 * s.triangleCount());
  for (size_t t = 0; t < s.triangleCount(); ++t) {
    forCells(t, [&](size_t c) {
      ++g.start[c + 1];
      cellsOf.push_back(uint32_t(c));
    });
    cellsStart[t + 1] = uint32_t(cellsOf.size());
  }
  for (size_t c = 0; c < cells; ++c) g.start[c + 1] += g.start[c];
  g.items.resize(g.start[cells]);
  std::vector<uint32_t> fill(g.start.begin(), g.start.end() - 1);
  for (size_t t = 0; t < s.triangleCount(); ++t)
    for (uint32_t i = cellsStart[t]; i < cellsStart[t + 1]; ++i) g.items[fill[cellsOf[i]]++] = uint32_t(t);
  buildVertexFans(g);
  return g;
}

namespace {

// Squared distance from p to the slab of cells `index` along `axis`, the
// slab widened by a millionth of a cell on each side: a triangle is binned
// by floor((v - origin) / cell), whose rounding may put a corner a few ulps
// outside the slab computed here.
double axisGap(const TriangleGrid& g, const dvec3& p, int axis, int index) {
  const double margin = 1e-6 * g.cell;
  const double lo = g.origin[axis] + double(index) * g.cell - margin, hi = lo + g.cell + 2 * margin;
  const double d = p[axis] < lo ? lo - p[axis] : (p[axis] > hi ? p[axis] - hi : 0.0);
  return d * d;
}

}  // namespace

// Distance from p to the nearest triangle of the grid's soup: rings of cells
// around p's cell until the nearest unvisited cell is farther than the best.
// A directed Hausdorff distance is a max over samples, so a sample only
// matters if it is farther than the max so far (`enough`): the search stops at
// the first triangle within `enough` and returns that (<= enough) distance.
// The max comes out bit-identical to exact searches, in a fraction of the time
// (most samples lie on or next to the other surface).
NearestTriangle nearestTriangle(const TriangleGrid& g, const dvec3& p, double enough,
                                std::initializer_list<uint32_t> hints) {
  const double enoughSq = enough * enough;
  const TriangleSoup& s = *g.soup;
  if (s.indices.empty()) return {};
  double best = HUGE_VAL;
  uint32_t bestTriangle = UINT32_MAX;
  for (uint32_t t : hints) {
    if (t >= s.triangleCount() || t == bestTriangle) continue;
    const double d = gridTriangleDistanceSq(g, t, p);
    if (d < best) best = d, bestTriangle = t;
    if (best <= enoughSq) return {best, bestTriangle};
  }
  const int cx = g.clampCell(p[0], 0), cy = g.clampCell(p[1], 1), cz = g.clampCell(p[2], 2);
  for (int r = 0;; ++r) {
    const int x0 = cx - r, x1 = cx + r, y0 = cy - r, y1 = cy + r, z0 = cz - r, z1 = cz + r;
    // Only the shell of Chebyshev radius r: whole faces at z0/z1 and y0/y1,
    // the two x columns in between.
    for (int z = std::max(z0, 0); z <= std::min(z1, g.dims[2] - 1); ++z) {
      const double dz = axisGap(g, p, 2, z);
      if (dz >= best) continue;
      for (int y = std::max(y0, 0); y <= std::min(y1, g.dims[1] - 1); ++y) {
        const double dyz = dz + axisGap(g, p, 1, y);
        if (dyz >= best) continue;
        const bool face = z == z0 || z == z1 || y == y0 || y == y1;
        const int step = face ? 1 : std::max(1, x1 - x0);
        for (int x = x0; x <= x1; x += step) {
          if (x < 0 || x >= g.dims[0]) continue;
          // A cell no nearer than the best so far holds no nearer triangle:
          // a triangle's nearest point to p lies in its box, so in one of
          // its cells, and that cell is no farther than the point.
          if (dyz + axisGap(g, p, 0, x) >= best) continue;
          const size_t c = g.cellIndex(x, y, z);
          for (uint32_t k = g.start[c]; k < g.start[c + 1]; ++k) {
            const size_t t = g.items[k];
            const double* box = &g.boxes[6 * t];
            double boxDist = 0;
            for (int a = 0; a < 3; ++a) {
              const double d = std::max({box[a] - p[a], p[a] - box[3 + a], 0.0});
              boxDist += d * d;
            }
            if (boxDist >= best) continue;
            // The distance to the triangle's plane bounds it from below too
            // (tighter than the box for a slanted triangle), less the slack
            // its rounding needs.
            const glm::dvec4& plane = g.planes[t];
            const double h = std::abs(plane.x * p[0] + plane.y * p[1] + plane.z * p[2] + plane.w) - g.planeSlack;
            if (h > 0 && h * h >= best) continue;
            const double d = gridTriangleDistanceSq(g, t, p);
            if (d < best) best = d, bestTriangle = uint32_t(t);
            if (best <= enoughSq) return {best, bestTriangle};
          }
        }
      }
    }
    // Lower bound on the distance to any cell outside rings 0..r.
    double bound = HUGE_VAL;
    const std::array<int, 3> lo = {x0, y0, z0}, hi = {x1, y1, z1}, cellOf = {cx, cy, cz};
    for (int k = 0; k < 3; ++k) {
      (void)cellOf;
      const size_t K = size_t(k);
      if (lo[K] > 0) bound = std::min(bound, p[k] - (g.origin[k] + double(lo[K]) * g.cell));
      if (hi[K] < g.dims[K] - 1) bound = std::min(bound, g.origin[k] + double(hi[K] + 1) * g.cell - p[k]);
    }
    if (bound == HUGE_VAL) break;  // every cell visited
    if (best < HUGE_VAL && bound > 0 && bound * bound >= best) break;
  }
  return {best, bestTriangle};
}

}  // namespace toonbake
