#include "mesh/hausdorff.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "scene/math.h"
#include "scene/parallel_for.h"

namespace toonbake {

namespace {

using glm::dvec3;

dvec3 vertex(const TriangleSoup& s, uint32_t i) {
  return {s.positions[3 * size_t(i)], s.positions[3 * size_t(i) + 1], s.positions[3 * size_t(i) + 2]};
}

double segmentDistanceSq(const dvec3& p, const dvec3& a, const dvec3& b) {
  const dvec3 ab = b - a, ap = p - a;
  const double len = glm::dot(ab, ab);
  double t = len > 0 ? glm::dot(ap, ab) / len : 0;
  t = std::clamp(t, 0.0, 1.0);
  const dvec3 d = ap - t * ab;
  return glm::dot(d, d);
}

// Squared distance from p to triangle abc (closest point by Voronoi regions,
// after Ericson, Real-Time Collision Detection 5.1.5). Zero-area triangles
// fall back to their edges, where the region test would divide by zero.
double triangleDistanceSq(const dvec3& p, const dvec3& a, const dvec3& b, const dvec3& c) {
  const dvec3 ab = b - a, ac = c - a;
  const dvec3 n = glm::cross(ab, ac);
  const double longest = std::max({glm::dot(ab, ab), glm::dot(ac, ac), glm::dot(c - b, c - b)});
  if (glm::dot(n, n) <= 1e-24 * longest * longest)
    return std::min({segmentDistanceSq(p, a, b), segmentDistanceSq(p, b, c), segmentDistanceSq(p, a, c)});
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
  const double h = glm::dot(ap, n);
  return h * h / glm::dot(n, n);
}

// Triangles of one soup binned by bounding box into a uniform grid.
struct TriangleGrid {
  const TriangleSoup* soup = nullptr;
  dvec3 origin{0.0};
  double cell = 1;
  std::array<int, 3> dims{1, 1, 1};
  std::vector<uint32_t> start;  // CSR over cells
  std::vector<uint32_t> items;
  std::vector<double> boxes;  // per triangle: lo xyz, hi xyz (cheap rejection before the exact test)

  size_t cellIndex(int x, int y, int z) const {
    return (size_t(z) * size_t(dims[1]) + size_t(y)) * size_t(dims[0]) + size_t(x);
  }
  int clampCell(double v, int axis) const {
    const double c = std::floor((v - origin[axis]) / cell);
    return int(std::clamp(c, 0.0, double(dims[size_t(axis)] - 1)));
  }
};

TriangleGrid buildGrid(const TriangleSoup& s) {
  TriangleGrid g;
  g.soup = &s;
  dvec3 lo(HUGE_VAL), hi(-HUGE_VAL);
  for (uint32_t i : s.indices) {
    const dvec3 v = vertex(s, i);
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
    const dvec3 a = vertex(s, s.indices[3 * t]);
    const dvec3 n = glm::cross(vertex(s, s.indices[3 * t + 1]) - a, vertex(s, s.indices[3 * t + 2]) - a);
    area += glm::length(n) / 2;
  }
  g.cell = std::max({std::sqrt(area / target) * 0.7, std::cbrt(volume / (4 * target)), diag / 512.0, 1e-30});
  for (int k = 0; k < 3; ++k) g.dims[size_t(k)] = std::clamp(int(std::ceil(ext[k] / g.cell)), 1, 512);
  g.origin = lo;
  const size_t cells = size_t(g.dims[0]) * size_t(g.dims[1]) * size_t(g.dims[2]);
  g.start.assign(cells + 1, 0);
  auto forCells = [&](size_t t, auto&& fn) {
    dvec3 tlo(HUGE_VAL), thi(-HUGE_VAL);
    for (size_t c = 0; c < 3; ++c) {
      const dvec3 v = vertex(s, s.indices[3 * t + c]);
      tlo = glm::min(tlo, v), thi = glm::max(thi, v);
    }
    const int x0 = g.clampCell(tlo[0], 0), x1 = g.clampCell(thi[0], 0);
    const int y0 = g.clampCell(tlo[1], 1), y1 = g.clampCell(thi[1], 1);
    const int z0 = g.clampCell(tlo[2], 2), z1 = g.clampCell(thi[2], 2);
    for (int z = z0; z <= z1; ++z)
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) fn(g.cellIndex(x, y, z));
  };
  g.boxes.resize(6 * s.triangleCount());
  for (size_t t = 0; t < s.triangleCount(); ++t)
    for (size_t k = 0; k < 3; ++k) {
      const double a = s.positions[3 * size_t(s.indices[3 * t]) + k],
                   b = s.positions[3 * size_t(s.indices[3 * t + 1]) + k],
                   c = s.positions[3 * size_t(s.indices[3 * t + 2]) + k];
      g.boxes[6 * t + k] = std::min({a, b, c});
      g.boxes[6 * t + 3 + k] = std::max({a, b, c});
    }
  for (size_t t = 0; t < s.triangleCount(); ++t) forCells(t, [&](size_t c) { ++g.start[c + 1]; });
  for (size_t c = 0; c < cells; ++c) g.start[c + 1] += g.start[c];
  g.items.resize(g.start[cells]);
  std::vector<uint32_t> fill(g.start.begin(), g.start.end() - 1);
  for (size_t t = 0; t < s.triangleCount(); ++t) forCells(t, [&](size_t c) { g.items[fill[c]++] = uint32_t(t); });
  return g;
}

// Distance from p to the nearest triangle of the grid's soup: rings of cells
// around p's cell until the nearest unvisited cell is farther than the best.
// A directed Hausdorff distance is a max over samples, so a sample only
// matters if it is farther than the max so far (`enough`): the search stops at
// the first triangle within `enough` and returns that (<= enough) distance.
// The max comes out bit-identical to exact searches, in a fraction of the time
// (most samples lie on or next to the other surface).
double nearestDistance(const TriangleGrid& g, const dvec3& p, double enough) {
  const double enoughSq = enough * enough;
  const TriangleSoup& s = *g.soup;
  if (s.indices.empty()) return HUGE_VAL;
  const int cx = g.clampCell(p[0], 0), cy = g.clampCell(p[1], 1), cz = g.clampCell(p[2], 2);
  double best = HUGE_VAL;
  for (int r = 0;; ++r) {
    const int x0 = cx - r, x1 = cx + r, y0 = cy - r, y1 = cy + r, z0 = cz - r, z1 = cz + r;
    // Only the shell of Chebyshev radius r: whole faces at z0/z1 and y0/y1,
    // the two x columns in between.
    for (int z = std::max(z0, 0); z <= std::min(z1, g.dims[2] - 1); ++z)
      for (int y = std::max(y0, 0); y <= std::min(y1, g.dims[1] - 1); ++y) {
        const bool face = z == z0 || z == z1 || y == y0 || y == y1;
        const int step = face ? 1 : std::max(1, x1 - x0);
        for (int x = x0; x <= x1; x += step) {
          if (x < 0 || x >= g.dims[0]) continue;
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
            best = std::min(best, triangleDistanceSq(p, vertex(s, s.indices[3 * t]), vertex(s, s.indices[3 * t + 1]),
                                                     vertex(s, s.indices[3 * t + 2])));
            if (best <= enoughSq) return std::sqrt(best);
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
  return std::sqrt(best);
}

// Max over the samples of `from` of the distance to the grid's soup.
double directedMax(const TriangleSoup& from, const TriangleGrid& to, double spacing, int threads, size_t& samples) {
  const size_t triangles = from.triangleCount();
  const size_t vertexCount = from.positions.size() / 3;
  std::vector<uint8_t> referenced(vertexCount, 0);
  for (uint32_t i : from.indices) referenced[i] = 1;
  const int workers = std::max(1, threads);
  std::vector<double> worst(size_t(workers), 0);
  std::vector<size_t> counts(size_t(workers), 0);
  auto work = [&](int w) {
    double m = 0;
    size_t n = 0;
    const size_t v0 = vertexCount * size_t(w) / size_t(workers), v1 = vertexCount * size_t(w + 1) / size_t(workers);
    for (size_t v = v0; v < v1; ++v)
      if (referenced[v]) m = std::max(m, nearestDistance(to, vertex(from, uint32_t(v)), m)), ++n;
    const size_t t0 = triangles * size_t(w) / size_t(workers), t1 = triangles * size_t(w + 1) / size_t(workers);
    for (size_t t = t0; t < t1; ++t) {
      const dvec3 a = vertex(from, from.indices[3 * t]), b = vertex(from, from.indices[3 * t + 1]),
                  c = vertex(from, from.indices[3 * t + 2]);
      const double longest =
          std::sqrt(std::max({glm::dot(b - a, b - a), glm::dot(c - a, c - a), glm::dot(c - b, c - b)}));
      const int div = spacing > 0 ? std::clamp(int(std::ceil(longest / spacing)), 1, 8) : 1;
      // Centroid (of triangles not much smaller than the spacing: for tiny
      // ones the corners already sample the surface that finely), then
      // lattice points strictly inside or on edges (corners are the vertex samples).
      if (longest > spacing / 2) {
        const dvec3 centroid = (a + b + c) / 3.0;
        m = std::max(m, nearestDistance(to, centroid, m)), ++n;
      }
      for (int i = 0; i <= div && div > 1; ++i)
        for (int j = 0; i + j <= div; ++j) {
          const int k = div - i - j;
          if ((i == div) || (j == div) || (k == div)) continue;
          const double u = double(i) / div, v = double(j) / div, wgt = double(k) / div;
          const dvec3 q = u * a + v * b + wgt * c;
          m = std::max(m, nearestDistance(to, q, m)), ++n;
        }
    }
    worst[size_t(w)] = m;
    counts[size_t(w)] = n;
  };
  // One slice per worker: each slice keeps its own running max (the early
  // exit), and a max over slices is the same whatever ran where.
  parallelFor(size_t(workers), workers, [&](size_t w) { work(int(w)); });
  double m = 0;
  for (int w = 0; w < workers; ++w) m = std::max(m, worst[size_t(w)]), samples += counts[size_t(w)];
  return m;
}

}  // namespace

struct PreparedSurface {
  const TriangleSoup* soup = nullptr;
  TriangleGrid grid;
};

void PreparedSurfaceDeleter::operator()(PreparedSurface* p) const { delete p; }

std::unique_ptr<PreparedSurface, PreparedSurfaceDeleter> prepareSurface(const TriangleSoup& a) {
  std::unique_ptr<PreparedSurface, PreparedSurfaceDeleter> p(new PreparedSurface);
  p->soup = &a;
  p->grid = buildGrid(a);
  return p;
}

namespace {

HausdorffResult measure(const TriangleSoup& a, const TriangleGrid& gridA, const TriangleSoup& b, double spacing,
                        int threads) {
  HausdorffResult r;
  if (spacing <= 0) {
    dvec3 lo(HUGE_VAL), hi(-HUGE_VAL);
    for (uint32_t i : a.indices) {
      const dvec3 v = vertex(a, i);
      lo = glm::min(lo, v), hi = glm::max(hi, v);
    }
    spacing = a.indices.empty() ? 0 : glm::length(hi - lo) / 128.0;
  }
  if (threads <= 0) threads = hardwareThreads();
  // Lattice points beyond the vertices and centroids: at most ~kLatticeBudget
  // per direction (coarser spacing for meshes of many long triangles).
  constexpr double kLatticeBudget = 2e5;
  auto latticePoints = [&](const TriangleSoup& s, double sp) {
    double n = 0;
    for (size_t t = 0; t < s.triangleCount(); ++t) {
      const dvec3 p0 = vertex(s, s.indices[3 * t]), p1 = vertex(s, s.indices[3 * t + 1]),
                  p2 = vertex(s, s.indices[3 * t + 2]);
      const double longest =
          std::sqrt(std::max({glm::dot(p1 - p0, p1 - p0), glm::dot(p2 - p0, p2 - p0), glm::dot(p2 - p1, p2 - p1)}));
      const int div = std::clamp(int(std::ceil(longest / sp)), 1, 8);
      n += div > 1 ? double((div + 1) * (div + 2) / 2 - 3) : 0.0;
    }
    return n;
  };
  for (int i = 0;
       i < 20 && spacing > 0 && std::max(latticePoints(a, spacing), latticePoints(b, spacing)) > kLatticeBudget; ++i)
    spacing *= 1.5;
  const TriangleGrid gridB = buildGrid(b);
  r.forward = directedMax(a, gridB, spacing, threads, r.samples);
  r.backward = directedMax(b, gridA, spacing, threads, r.samples);
  r.distance = std::max(r.forward, r.backward);
  return r;
}

}  // namespace

HausdorffResult sampledHausdorff(const TriangleSoup& a, const TriangleSoup& b, double spacing, int threads) {
  return measure(a, buildGrid(a), b, spacing, threads);
}

HausdorffResult sampledHausdorff(const PreparedSurface& a, const TriangleSoup& b, double spacing, int threads) {
  return measure(*a.soup, a.grid, b, spacing, threads);
}

}  // namespace toonbake
