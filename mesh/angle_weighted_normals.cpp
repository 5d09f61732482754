#include "mesh/angle_weighted_normals.h"

#include <algorithm>
#include <cmath>

#include "scene/parallel_for.h"

namespace toonbake {

namespace {

// One triangle's unit normal and corner angles; false when degenerate.
// Pure function of its three positions, so every thread count gives the same
// bits.
inline bool triangleTerms(const float* pa, const float* pb, const float* pc, double n[3], double ang[3]) {
  const double a0 = pa[0], a1 = pa[1], a2 = pa[2];
  const double b0 = pb[0], b1 = pb[1], b2 = pb[2];
  const double c0 = pc[0], c1 = pc[1], c2 = pc[2];
  // Edges (exact in double: differences of floats).
  const double u0 = b0 - a0, u1 = b1 - a1, u2 = b2 - a2;  // a -> b
  const double v0 = c0 - a0, v1 = c1 - a1, v2 = c2 - a2;  // a -> c
  const double w0 = c0 - b0, w1 = c1 - b1, w2 = c2 - b2;  // b -> c
  const double x0 = u1 * v2 - u2 * v1, x1 = u2 * v0 - u0 * v2, x2 = u0 * v1 - u1 * v0;
  const double len2 = x0 * x0 + x1 * x1 + x2 * x2;
  const double uu = u0 * u0 + u1 * u1 + u2 * u2;
  const double vv = v0 * v0 + v1 * v1 + v2 * v2;
  const double ww = w0 * w0 + w1 * w1 + w2 * w2;
  const double longest = std::max({uu, vv, ww});
  // Also false for NaN/Inf anywhere (every comparison with NaN is false).
  if (!(len2 > 1e-24 * longest * longest) || !(len2 < INFINITY) || !(uu > 0 && vv > 0 && ww > 0)) return false;
  const double len = std::sqrt(len2);
  const double inv = 1 / len;
  n[0] = x0 * inv;
  n[1] = x1 * inv;
  n[2] = x2 * inv;
  // |u x v| is the same at every corner (twice the area).
  ang[0] = angleFromSinCos(len, u0 * v0 + u1 * v1 + u2 * v2);
  ang[1] = angleFromSinCos(len, -(u0 * w0 + u1 * w1 + u2 * w2));
  ang[2] = angleFromSinCos(len, v0 * w0 + v1 * w1 + v2 * w2);
  return true;
}

inline void addCorner(double* sum, double* weight, uint32_t v, const double n[3], double angle) {
  sum[3 * size_t(v) + 0] += angle * n[0];
  sum[3 * size_t(v) + 1] += angle * n[1];
  sum[3 * size_t(v) + 2] += angle * n[2];
  weight[v] += angle;
}

}  // namespace

AngleWeightedSums angleWeightedSums(const float* xyz, size_t vertexCount, const uint32_t* triangles,
                                    size_t triangleCount, int threads) {
  AngleWeightedSums r;
  r.sum.assign(3 * vertexCount, 0.0);
  r.weight.assign(vertexCount, 0.0);
  double* sum = r.sum.data();
  double* weight = r.weight.data();

  if (threads <= 0) threads = hardwareThreads();
  constexpr size_t kBlock = 1 << 16;  // triangles per parallel block
  if (threads == 1 || triangleCount < 2 * kBlock) {
    for (size_t t = 0; t < triangleCount; ++t) {
      const uint32_t* tri = triangles + 3 * t;
      double n[3], ang[3];
      if (!triangleTerms(xyz + 3 * size_t(tri[0]), xyz + 3 * size_t(tri[1]), xyz + 3 * size_t(tri[2]), n, ang)) {
        ++r.degenerateTriangles;
        continue;
      }
      for (int k = 0; k < 3; ++k) addCorner(sum, weight, tri[k], n, ang[k]);
    }
    return r;
  }

  // Parallel: per block, every thread computes the terms of its slice into a
  // buffer; then this thread adds them in triangle order (same bits as above).
  struct Terms {
    double n[3];
    double ang[3];
    bool ok;
  };
  std::vector<Terms> buffer(kBlock);
  for (size_t begin = 0; begin < triangleCount; begin += kBlock) {
    const size_t end = std::min(triangleCount, begin + kBlock);
    auto compute = [&](size_t from, size_t to) {
      for (size_t t = from; t < to; ++t) {
        const uint32_t* tri = triangles + 3 * t;
        Terms& x = buffer[t - begin];
        x.ok = triangleTerms(xyz + 3 * size_t(tri[0]), xyz + 3 * size_t(tri[1]), xyz + 3 * size_t(tri[2]), x.n, x.ang);
      }
    };
    const size_t slice = (end - begin + size_t(threads) - 1) / size_t(threads);
    const size_t slices = (end - begin + slice - 1) / slice;
    parallelFor(slices, threads, [&](size_t w) {
      const size_t from = begin + w * slice;
      compute(from, std::min(end, from + slice));
    });
    for (size_t t = begin; t < end; ++t) {
      const Terms& x = buffer[t - begin];
      if (!x.ok) {
        ++r.degenerateTriangles;
        continue;
      }
      const uint32_t* tri = triangles + 3 * t;
      for (int k = 0; k < 3; ++k) addCorner(sum, weight, tri[k], x.n, x.ang[k]);
    }
  }
  return r;
}

}  // namespace toonbake
