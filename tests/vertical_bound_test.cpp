// The bound along a triangle's normal (mesh/vertical_bound.h): at or above
// the densely sampled maximum and within a fraction of a percent of it on a
// sphere's chord; nothing where the surface under the triangle does not
// cover it (a hole, a border it overhangs, a triangle facing away). Only
// the surface's triangles under the triangle itself are walked, not all of
// those under its bounding box.
#include "mesh/vertical_bound.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/triangle_soups.h"

namespace toonbake {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The unit sphere as nu x nv quads (caps as triangles), outward facing;
// vertex (i, j) is j * (nu + 1) + i (the seam's column repeated).
TriangleSoup uvSphere(int nu, int nv) {
  TriangleSoup s;
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i) {
      const double th = kPi * j / nv, ph = 2 * kPi * (i % nu) / nu;
      addVertex(s, std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
    }
  for (uint32_t j = 0; j < uint32_t(nv); ++j)
    for (uint32_t i = 0; i < uint32_t(nu); ++i) {
      const uint32_t a = j * (nu + 1) + i, b = a + 1, c = a + nu + 1, d = c + 1;
      if (j > 0) s.indices.insert(s.indices.end(), {a, c, b});
      if (j + 1 < uint32_t(nv)) s.indices.insert(s.indices.end(), {b, c, d});
    }
  return s;
}

glm::dvec3 at(const TriangleSoup& s, uint32_t v) { return soupVertex(s, v); }

// The largest distance to the surface over a lattice of n subdivisions of t:
// a lower bound of the true maximum.
double sampledMax(const glm::dvec3 (&t)[3], const TriangleGrid& g, int n) {
  double best = 0;
  for (int a = 0; a <= n; ++a)
    for (int b = 0; a + b <= n; ++b) {
      const glm::dvec3 p = t[0] + (t[1] - t[0]) * (double(a) / n) + (t[2] - t[0]) * (double(b) / n);
      best = std::max(best, std::sqrt(nearestTriangle(g, p, 0).distanceSq));
    }
  return best;
}

std::optional<VerticalBound> boundOver(const glm::dvec3 (&t)[3], const TriangleGrid& g, double reach) {
  const glm::dvec3 centre = (t[0] + t[1] + t[2]) / 3.0;
  return verticalBound(t, g, reach,
                       {nearestTriangle(g, centre, 0).triangle, nearestTriangle(g, t[0], 0).triangle,
                        nearestTriangle(g, t[1], 0).triangle, nearestTriangle(g, t[2], 0).triangle});
}

TEST(VerticalBound, ASphereChordIsBoundedWithinHalfAPercent) {
  const int nu = 160, nv = 80;
  const TriangleSoup sphere = uvSphere(nu, nv);
  const TriangleGrid grid = buildTriangleGrid(sphere);
  auto vertex = [&](int i, int j) { return at(sphere, uint32_t(j * (nu + 1) + i)); };
  // Chords over 6 x 6 cells (72 triangles) at three latitudes, the last
  // across the seam (its columns welded by position).
  for (const auto& [i, j] : {std::pair{10, 30}, std::pair{40, 12}, std::pair{157, 50}}) {
    const glm::dvec3 t[3] = {vertex(i, j), vertex(i, j + 6), vertex((i + 6) % nu, j)};
    const std::optional<VerticalBound> v = boundOver(t, grid, 0.05);
    ASSERT_TRUE(v.has_value()) << i << "," << j;
    const double sampled = sampledMax(t, grid, 200);
    EXPECT_GE(v->upper, sampled);
    EXPECT_LE(v->upper, sampled * 1.005);
    // The probe point is where the maximum is: its distance, a lower bound,
    // is within the same half percent.
    const double probe = std::sqrt(nearestTriangle(grid, v->farthest, 0).distanceSq);
    EXPECT_LE(probe, v->upper);
    EXPECT_GE(probe, v->upper / 1.005);
  }
}

TEST(VerticalBound, AnOpenBorderAlongTheTrianglesEdgeIsCovered) {
  // A 10 x 10 grid bent into a shallow trough along y; the triangle's edge
  // lies on the grid's straight border (y = 0), as a level's locked border
  // over a straight LOD0 border does.
  const TriangleSoup trough = heightFieldSoup(10, 10.0, [](double, double y) { return 0.01 * (y - 5) * (y - 5); });
  const TriangleGrid grid = buildTriangleGrid(trough);
  const glm::dvec3 t[3] = {at(trough, 0), at(trough, 10), at(trough, 5 * 11 + 5)};
  const std::optional<VerticalBound> v = boundOver(t, grid, 1.0);
  ASSERT_TRUE(v.has_value());
  EXPECT_GE(v->upper, sampledMax(t, grid, 100));
  // Bent along x instead, the border sags below the triangle's edge, and
  // the strip between is over nothing.
  const TriangleSoup sag = heightFieldSoup(10, 10.0, [](double x, double) { return 0.01 * (x - 5) * (x - 5); });
  const glm::dvec3 u[3] = {at(sag, 0), at(sag, 10), at(sag, 5 * 11 + 5)};
  EXPECT_FALSE(boundOver(u, buildTriangleGrid(sag), 1.0).has_value());
}

TEST(VerticalBound, AHoleABorderOverhungOrATriangleFacingAwayIsNotCovered) {
  const TriangleSoup flat = heightFieldSoup(10, 10.0, [](double, double) { return 0.0; });
  const glm::dvec3 t[3] = {{1, 1, 0.2}, {9, 1, 0.2}, {1, 9, 0.2}};
  {
    const TriangleGrid grid = buildTriangleGrid(flat);
    const std::optional<VerticalBound> v = boundOver(t, grid, 1.0);
    ASSERT_TRUE(v.has_value());
    // 0.2 plus the reach of the coverage margin (1e-9 of the extent, over
    // the sine of half the 45-degree corners: 2.4e-8).
    EXPECT_GE(v->upper, 0.2 + 2.3e-8);
    EXPECT_LE(v->upper, 0.2 + 2.5e-8);
  }
  // Two triangles of cell (3, 3) removed: a hole under t.
  TriangleSoup hole = flat;
  const size_t cell = 2 * (3 * 10 + 3);
  hole.indices.erase(hole.indices.begin() + ptrdiff_t(3 * cell), hole.indices.begin() + ptrdiff_t(3 * cell + 6));
  EXPECT_FALSE(boundOver(t, buildTriangleGrid(hole), 1.0).has_value());
  // One triangle of that cell turned over.
  TriangleSoup turned = flat;
  std::swap(turned.indices[3 * cell + 1], turned.indices[3 * cell + 2]);
  EXPECT_FALSE(boundOver(t, buildTriangleGrid(turned), 1.0).has_value());
  // Overhanging the border at x = 10.
  const glm::dvec3 over[3] = {{5, 1, 0.2}, {11, 1, 0.2}, {5, 9, 0.2}};
  EXPECT_FALSE(boundOver(over, buildTriangleGrid(flat), 1.0).has_value());
}

// A right triangle over a 20 x 20 grid: the box of its projection (along
// its first edge) holds about 650 of the grid's triangles, the triangle
// itself lies over about half of them. With at most 500 triangles allowed,
// it is bounded (the walk keeps to the triangles under it), and a hole
// inside its box but off the triangle changes nothing.
TEST(VerticalBound, OnlyTheTrianglesUnderTheTriangleAreWalked) {
  const TriangleSoup flat = heightFieldSoup(20, 20.0, [](double, double) { return 0.0; });
  const glm::dvec3 t[3] = {{1, 1, 0.1}, {19, 1, 0.1}, {1, 19, 0.1}};
  auto bounded = [&](const TriangleSoup& s) {
    const TriangleGrid grid = buildTriangleGrid(s);
    const glm::dvec3 centre = (t[0] + t[1] + t[2]) / 3.0;
    return verticalBound(t, grid, 1.0,
                         {nearestTriangle(grid, centre, 0).triangle, nearestTriangle(grid, t[0], 0).triangle,
                          nearestTriangle(grid, t[1], 0).triangle, nearestTriangle(grid, t[2], 0).triangle},
                         500);
  };
  const std::optional<VerticalBound> v = bounded(flat);
  ASSERT_TRUE(v.has_value());
  EXPECT_GE(v->upper, 0.1);
  EXPECT_LE(v->upper, 0.1 + 1e-7);  // and the coverage margin's reach
  // Cell (16, 16), beyond the hypotenuse, removed.
  TriangleSoup hole = flat;
  const size_t cell = 2 * (16 * 20 + 16);
  hole.indices.erase(hole.indices.begin() + ptrdiff_t(3 * cell), hole.indices.begin() + ptrdiff_t(3 * cell + 6));
  const std::optional<VerticalBound> w = bounded(hole);
  ASSERT_TRUE(w.has_value());
  EXPECT_EQ(w->upper, v->upper);
}

}  // namespace
}  // namespace toonbake
