#include "hausdorff.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <thread>

namespace toonbake {

namespace {

using Vec3 = std::array<double, 3>;

Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

Vec3 vertex(const TriangleSoup& s, uint32_t i) {
  return {s.positions[3 * size_t(i)], s.positions[3 * size_t(i) + 1], s.positions[3 * size_t(i) + 2]};
}

double segmentDistanceSq(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = sub(b, a), ap = sub(p, a);
  const double len = dot(ab, ab);
  double t = len > 0 ? dot(ap, ab) / len : 0;
  t = std::clamp(t, 0.0, 1.0);
  const Vec3 d = {ap[0] - t * ab[0], ap[1] - t * ab[1], ap[2] - t * ab[2]};
  return dot(d, d);
}

// Squared distance from p to triangle abc (closest point by Voronoi regions,
// after Ericson, Real-Time Collision Detection 5.1.5). Zero-area triangles
// fall back to their edges, where the region test would divide by zero.
double triangleDistanceSq(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = sub(b, a), ac = sub(c, a);
  const Vec3 n = cross(ab, ac);
  const double longest = std::max({dot(ab, ab), dot(ac, ac), dot(sub(c, b), sub(c, b))});
  if (dot(n, n) <= 1e-24 * longest * longest)
    return std::min({segmentDistanceSq(p, a, b), segmentDistanceSq(p, b, c), segmentDistanceSq(p, a, c)});
  const Vec3 ap = sub(p, a);
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return dot(ap, ap);
  const Vec3 bp = sub(p, b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return dot(bp, bp);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return segmentDistanceSq(p, a, b);
  const Vec3 cp = sub(p, c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return dot(cp, cp);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return segmentDistanceSq(p, a, c);
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return segmentDistanceSq(p, b, c);
  // Inside the face: distance to the plane.
  const double h = dot(ap, n);
  return h * h / dot(n, n);
}

// Triangles of one soup binned by bounding box into a uniform grid.
struct TriangleGrid {
  const TriangleSoup* soup = nullptr;
  Vec3 origin{};
  double cell = 1;
  std::array<int, 3> dims{1, 1, 1};
  std::vector<uint32_t> start;  // CSR over cells
  std::vector<uint32_t> items;
  std::vector<double> boxes;  // per triangle: lo xyz, hi xyz (cheap rejection before the exact test)

  size_t cellIndex(int x, int y, int z) const { return (size_t(z) * size_t(dims[1]) + size_t(y)) * size_t(dims[0]) + size_t(x); }
  int clampCell(double v, int axis) const {
    const double c = std::floor((v - origin[size_t(axis)]) / cell);
    return int(std::clamp(c, 0.0, double(dims[size_t(axis)] - 1)));
  }
};

TriangleGrid buildGrid(const TriangleSoup& s) {
  TriangleGrid g;
  g.soup = &s;
  Vec3 lo = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  for (uint32_t i : s.indices) {
    const Vec3 v = vertex(s, i);
    for (size_t k = 0; k < 3; ++k) lo[k] = std::min(lo[k], v[k]), hi[k] = std::max(hi[k], v[k]);
  }
  if (s.indices.empty()) return g;
  const Vec3 ext = sub(hi, lo);
  const double diag = std::sqrt(dot(ext, ext));
  const double floorExt = std::max(diag * 1e-3, 1e-30);
  const double volume = std::max(ext[0], floorExt) * std::max(ext[1], floorExt) * std::max(ext[2], floorExt);
  // Cells about the size of an average triangle (a surface, not a volume,
  // is binned), but no more than ~4 cells per triangle in total.
  const double target = double(std::max<size_t>(1, s.triangleCount()));
  double area = 0;
  for (size_t t = 0; t < s.triangleCount(); ++t) {
    const Vec3 a = vertex(s, s.indices[3 * t]);
    const Vec3 n = cross(sub(vertex(s, s.indices[3 * t + 1]), a), sub(vertex(s, s.indices[3 * t + 2]), a));
    area += std::sqrt(dot(n, n)) / 2;
  }
  g.cell = std::max({std::sqrt(area / target) * 0.7, std::cbrt(volume / (4 * target)), diag / 512.0, 1e-30});
  for (size_t k = 0; k < 3; ++k) g.dims[k] = std::clamp(int(std::ceil(ext[k] / g.cell)), 1, 512);
  g.origin = lo;
  const size_t cells = size_t(g.dims[0]) * size_t(g.dims[1]) * size_t(g.dims[2]);
  g.start.assign(cells + 1, 0);
  auto forCells = [&](size_t t, auto&& fn) {
    Vec3 tlo = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, thi = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    for (size_t c = 0; c < 3; ++c) {
      const Vec3 v = vertex(s, s.indices[3 * t + c]);
      for (size_t k = 0; k < 3; ++k) tlo[k] = std::min(tlo[k], v[k]), thi[k] = std::max(thi[k], v[k]);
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
      const double a = s.positions[3 * size_t(s.indices[3 * t]) + k], b = s.positions[3 * size_t(s.indices[3 * t + 1]) + k],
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
double nearestDistance(const TriangleGrid& g, const Vec3& p, double enough) {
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
            for (size_t a = 0; a < 3; ++a) {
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
    for (size_t k = 0; k < 3; ++k) {
      (void)cellOf;
      if (lo[k] > 0) bound = std::min(bound, p[k] - (g.origin[k] + double(lo[k]) * g.cell));
      if (hi[k] < g.dims[k] - 1) bound = std::min(bound, g.origin[k] + double(hi[k] + 1) * g.cell - p[k]);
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
      const Vec3 a = vertex(from, from.indices[3 * t]), b = vertex(from, from.indices[3 * t + 1]),
                 c = vertex(from, from.indices[3 * t + 2]);
      const double longest = std::sqrt(std::max({dot(sub(b, a), sub(b, a)), dot(sub(c, a), sub(c, a)), dot(sub(c, b), sub(c, b))}));
      const int div = spacing > 0 ? std::clamp(int(std::ceil(longest / spacing)), 1, 8) : 1;
      // Centroid (of triangles not much smaller than the spacing: for tiny
      // ones the corners already sample the surface that finely), then
      // lattice points strictly inside or on edges (corners are the vertex samples).
      if (longest > spacing / 2) {
        const Vec3 centroid = {(a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3, (a[2] + b[2] + c[2]) / 3};
        m = std::max(m, nearestDistance(to, centroid, m)), ++n;
      }
      for (int i = 0; i <= div && div > 1; ++i)
        for (int j = 0; i + j <= div; ++j) {
          const int k = div - i - j;
          if ((i == div) || (j == div) || (k == div)) continue;
          const double u = double(i) / div, v = double(j) / div, wgt = double(k) / div;
          const Vec3 q = {u * a[0] + v * b[0] + wgt * c[0], u * a[1] + v * b[1] + wgt * c[1], u * a[2] + v * b[2] + wgt * c[2]};
          m = std::max(m, nearestDistance(to, q, m)), ++n;
        }
    }
    worst[size_t(w)] = m;
    counts[size_t(w)] = n;
  };
  if (workers == 1) {
    work(0);
  } else {
    std::vector<std::thread> pool;
    for (int w = 0; w < workers; ++w) pool.emplace_back(work, w);
    for (std::thread& t : pool) t.join();
  }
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

HausdorffResult measure(const TriangleSoup& a, const TriangleGrid& gridA, const TriangleSoup& b, double spacing, int threads) {
  HausdorffResult r;
  if (spacing <= 0) {
    Vec3 lo = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    for (uint32_t i : a.indices) {
      const Vec3 v = vertex(a, i);
      for (size_t k = 0; k < 3; ++k) lo[k] = std::min(lo[k], v[k]), hi[k] = std::max(hi[k], v[k]);
    }
    spacing = a.indices.empty() ? 0 : std::sqrt(dot(sub(hi, lo), sub(hi, lo))) / 128.0;
  }
  if (threads <= 0) threads = int(std::max(1u, std::thread::hardware_concurrency()));
  // Lattice points beyond the vertices and centroids: at most ~kLatticeBudget
  // per direction (coarser spacing for meshes of many long triangles).
  constexpr double kLatticeBudget = 2e5;
  auto latticePoints = [&](const TriangleSoup& s, double sp) {
    double n = 0;
    for (size_t t = 0; t < s.triangleCount(); ++t) {
      const Vec3 p0 = vertex(s, s.indices[3 * t]), p1 = vertex(s, s.indices[3 * t + 1]), p2 = vertex(s, s.indices[3 * t + 2]);
      const double longest = std::sqrt(std::max({dot(sub(p1, p0), sub(p1, p0)), dot(sub(p2, p0), sub(p2, p0)), dot(sub(p2, p1), sub(p2, p1))}));
      const int div = std::clamp(int(std::ceil(longest / sp)), 1, 8);
      n += div > 1 ? double((div + 1) * (div + 2) / 2 - 3) : 0.0;
    }
    return n;
  };
  for (int i = 0; i < 20 && spacing > 0 && std::max(latticePoints(a, spacing), latticePoints(b, spacing)) > kLatticeBudget; ++i)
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
