// Angle-weighted vertex normals (Thürmer & Wüthrich 1998) over an indexed
// triangle list: for every vertex, the sum over its incident triangles of the
// corner angle times the unit face normal, accumulated in double precision.
//
// Changes nothing in the Scene. Corner angles are atan2(|u x v|, u . v) (angleFromSinCos), which
// stays accurate near 0 and pi where acos does not. A triangle contributes
// nothing when it is degenerate: a non-finite or repeated vertex, a zero-length
// edge, or |u x v| below 1e-12 of its longest squared edge (zero area or a
// sliver too thin to have a numerically meaningful normal); those are counted.
// The result is deterministic: the same input gives the same bits whatever the
// thread count (per-triangle work may run in parallel; sums are always added
// in triangle order).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace toonbake {

struct AngleWeightedSums {
  std::vector<double> sum;     // 3 per vertex: sum of angle * unit face normal
  std::vector<double> weight;  // per vertex: sum of the corner angles
  size_t degenerateTriangles = 0;
};

// xyz: 3 floats per vertex (vertexCount of them); triangles: 3 indices each,
// all < vertexCount. threads: 1 = this thread only, 0 = all hardware threads.
AngleWeightedSums angleWeightedSums(const float* xyz, size_t vertexCount, const uint32_t* triangles,
                                    size_t triangleCount, int threads = 1);

// atan2(s, c) for s >= 0 (result in [0, pi]), from IEEE basic operations
// only, so it gives the same bits on every machine and libm: reduced to
// |x| <= tan(pi/8), then the alternating Taylor series of atan to x^23
// (truncation error below x^25/25 < 2e-11 rad). s == c == 0 gives 0.
inline double angleFromSinCos(double s, double c) {
  constexpr double kPi = 3.14159265358979323846, kQuarter = kPi / 4, kHalf = kPi / 2;
  constexpr double kTanEighth = 0.41421356237309503;  // tan(pi/8), rounded up
  const double a = c < 0 ? -c : c;
  double x, base, sign;
  if (s <= a) {  // [0, pi/4]
    if (s <= kTanEighth * a) x = a > 0 ? s / a : 0, base = 0, sign = 1;
    else x = (s - a) / (s + a), base = kQuarter, sign = 1;
  } else {  // (pi/4, pi/2]
    if (a <= kTanEighth * s) x = a / s, base = kHalf, sign = -1;
    else x = (a - s) / (a + s), base = kQuarter, sign = -1;
  }
  const double x2 = x * x;
  double p = 1.0 / 23;
  p = 1.0 / 21 - x2 * p;
  p = 1.0 / 19 - x2 * p;
  p = 1.0 / 17 - x2 * p;
  p = 1.0 / 15 - x2 * p;
  p = 1.0 / 13 - x2 * p;
  p = 1.0 / 11 - x2 * p;
  p = 1.0 / 9 - x2 * p;
  p = 1.0 / 7 - x2 * p;
  p = 1.0 / 5 - x2 * p;
  p = 1.0 / 3 - x2 * p;
  p = 1.0 - x2 * p;
  const double angle = base + sign * (x * p);
  return c < 0 ? kPi - angle : angle;
}

// The sum is usable when it does not (nearly) cancel: |sum| > 1e-6 * weight.
// Back-to-back sheets and fins cancel; their vertices need a fallback.
inline bool sumIsUsable(const double* s, double weight) {
  const double len2 = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
  return weight > 0 && len2 > 1e-12 * weight * weight;
}

}  // namespace toonbake
