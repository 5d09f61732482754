#include "mesh/hausdorff.h"

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>

#include "scene/math.h"
#include "scene/parallel_for.h"

namespace toonbake {

namespace {

using glm::dvec3;

double nearestDistance(const TriangleGrid& g, const dvec3& p, double enough) {
  return std::sqrt(nearestTriangle(g, p, enough).distanceSq);
}

// Max over the samples of `from` of the distance to the grid's soup.
double directedMax(const TriangleSoup& from, const TriangleGrid& to, double spacing, int maxDiv, int threads,
                   size_t& samples) {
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
      if (referenced[v]) m = std::max(m, nearestDistance(to, soupVertex(from, uint32_t(v)), m)), ++n;
    const size_t t0 = triangles * size_t(w) / size_t(workers), t1 = triangles * size_t(w + 1) / size_t(workers);
    for (size_t t = t0; t < t1; ++t) {
      const dvec3 a = soupVertex(from, from.indices[3 * t]), b = soupVertex(from, from.indices[3 * t + 1]),
                  c = soupVertex(from, from.indices[3 * t + 2]);
      const double longest =
          std::sqrt(std::max({glm::dot(b - a, b - a), glm::dot(c - a, c - a), glm::dot(c - b, c - b)}));
      const int div = spacing > 0 ? std::clamp(int(std::ceil(longest / spacing)), 1, maxDiv) : 1;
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

void PreparedSurfaceDeleter::operator()(PreparedSurface* p) const { delete p; }

std::unique_ptr<PreparedSurface, PreparedSurfaceDeleter> prepareSurface(const TriangleSoup& a) {
  std::unique_ptr<PreparedSurface, PreparedSurfaceDeleter> p(new PreparedSurface);
  p->soup = &a;
  p->grid = buildTriangleGrid(a);
  return p;
}

namespace {

// maxDiv: the lattice's subdivision cap per triangle and, when capped, the
// global lattice budget; INT_MAX: neither (every triangle at `spacing`).
HausdorffResult measure(const TriangleSoup& a, const TriangleGrid& gridA, const TriangleSoup& b,
                        const TriangleGrid& gridB, double spacing, int threads, int maxDiv) {
  HausdorffResult r;
  if (spacing <= 0) {
    dvec3 lo(HUGE_VAL), hi(-HUGE_VAL);
    for (uint32_t i : a.indices) {
      const dvec3 v = soupVertex(a, i);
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
      const dvec3 p0 = soupVertex(s, s.indices[3 * t]), p1 = soupVertex(s, s.indices[3 * t + 1]),
                  p2 = soupVertex(s, s.indices[3 * t + 2]);
      const double longest =
          std::sqrt(std::max({glm::dot(p1 - p0, p1 - p0), glm::dot(p2 - p0, p2 - p0), glm::dot(p2 - p1, p2 - p1)}));
      const int div = std::clamp(int(std::ceil(longest / sp)), 1, maxDiv);
      n += div > 1 ? double((div + 1) * (div + 2) / 2 - 3) : 0.0;
    }
    return n;
  };
  for (int i = 0;
       i < 20 && maxDiv != INT_MAX && spacing > 0 &&
       std::max(latticePoints(a, spacing), latticePoints(b, spacing)) > kLatticeBudget;
       ++i)
    spacing *= 1.5;
  r.forward = directedMax(a, gridB, spacing, maxDiv, threads, r.samples);
  r.backward = directedMax(b, gridA, spacing, maxDiv, threads, r.samples);
  r.distance = std::max(r.forward, r.backward);
  return r;
}

}  // namespace

HausdorffResult sampledHausdorff(const TriangleSoup& a, const TriangleSoup& b, double spacing, int threads) {
  return measure(a, buildTriangleGrid(a), b, buildTriangleGrid(b), spacing, threads, 8);
}

HausdorffResult sampledHausdorff(const PreparedSurface& a, const TriangleSoup& b, double spacing, int threads) {
  return measure(*a.soup, a.grid, b, buildTriangleGrid(b), spacing, threads, 8);
}

HausdorffResult sampledHausdorff(const PreparedSurface& a, const PreparedSurface& b, double spacing, int threads) {
  return measure(*a.soup, a.grid, *b.soup, b.grid, spacing, threads, 8);
}

HausdorffResult denseSampledHausdorff(const TriangleSoup& a, const TriangleSoup& b, double spacing, int threads) {
  return measure(a, buildTriangleGrid(a), b, buildTriangleGrid(b), spacing, threads, INT_MAX);
}

}  // namespace toonbake
