// Small triangle soups the nearest-triangle search and the Hausdorff bound
// are tested on (tests/triangle_grid_test.cpp, tests/hausdorff_bound_test.cpp).
#pragma once

#include <cstdint>

#include "mesh/triangle_grid.h"

namespace toonbake {

inline void addVertex(TriangleSoup& s, double x, double y, double z) {
  s.positions.insert(s.positions.end(), {float(x), float(y), float(z)});
}

// An n x n grid over [0, size]^2 in xy, z = height(x, y), each cell split
// along the same diagonal; vertex (i, j) is j * (n + 1) + i.
template <class Height>
TriangleSoup heightFieldSoup(int n, double size, Height height) {
  TriangleSoup s;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = size * i / n, y = size * j / n;
      addVertex(s, x, y, height(x, y));
    }
  for (uint32_t j = 0; j < uint32_t(n); ++j)
    for (uint32_t i = 0; i < uint32_t(n); ++i) {
      const uint32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      s.indices.insert(s.indices.end(), {a, b, d, a, d, c});
    }
  return s;
}

}  // namespace toonbake
