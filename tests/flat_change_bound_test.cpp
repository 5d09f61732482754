// The bound for flat re-triangulations (mesh/flat_change_bound.h): certified
// where both sides cover the same planes, crease vertices dropped included;
// nothing where they do not (a hole, a bump, an overlap, a fold, a
// displaced crease vertex, a zero-area triangle); never below the searched
// bound's lower end.
#include "mesh/flat_change_bound.h"

#include <gtest/gtest.h>

#include <cmath>

#include "mesh/hausdorff_bound.h"
#include "tests/triangle_soups.h"

namespace toonbake {
namespace {

constexpr double kSlack = 1e-5;

// The n x n grid's four corners as two triangles, along the grid's own
// diagonal (vertex ids as in heightFieldSoup).
TriangleSoup twoTriangleSquare(double size) {
  TriangleSoup s;
  addVertex(s, 0, 0, 0);
  addVertex(s, size, 0, 0);
  addVertex(s, 0, size, 0);
  addVertex(s, size, size, 0);
  s.indices = {0, 1, 3, 0, 3, 2};
  return s;
}

// The cube [0, 4]^3 with every face an n x n grid, outward facing, each
// face with vertices of its own (welded by position: integer coordinates
// are exact). `rotate`: turned 30 degrees about (1, 2, 3) and moved, in
// float, so that the faces are planes only up to rounding.
TriangleSoup gridCube(int n, bool rotate = false) {
  struct Face {
    glm::dvec3 o, u, v;
  };
  const glm::dvec3 x(4, 0, 0), y(0, 4, 0), z(0, 0, 4), zero(0.0);
  const Face faces[] = {{zero, y, x}, {z, x, y}, {zero, x, z}, {y, z, x}, {zero, z, y}, {x, y, z}};
  const glm::dvec3 axis = glm::normalize(glm::dvec3(1, 2, 3));
  const double angle = 30 * 3.14159265358979323846 / 180;
  TriangleSoup s;
  for (const Face& f : faces) {
    const uint32_t base = uint32_t(s.positions.size() / 3);
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        glm::dvec3 p = f.o + f.u * (double(i) / n) + f.v * (double(j) / n);
        if (rotate) {
          // Rodrigues' rotation, then a move away from the origin.
          p = p * std::cos(angle) + glm::cross(axis, p) * std::sin(angle) +
              axis * glm::dot(axis, p) * (1 - std::cos(angle)) + glm::dvec3(10.5, -3.25, 7);
        }
        addVertex(s, p.x, p.y, p.z);
      }
    for (uint32_t j = 0; j < uint32_t(n); ++j)
      for (uint32_t i = 0; i < uint32_t(n); ++i) {
        const uint32_t a = base + j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
        s.indices.insert(s.indices.end(), {a, b, d, a, d, c});
      }
  }
  return s;
}

TEST(FlatChangeBound, AGridAndItsCornersAsTwoTrianglesCoverTheSameSquare) {
  const int n = 20;
  const TriangleSoup grid = heightFieldSoup(n, 2.0, [](double, double) { return 0.0; });
  const TriangleSoup two = twoTriangleSquare(2.0);
  const std::optional<FlatChangeBound> f = flatChangeBound(grid, two, kSlack);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->changedA, size_t(2 * n * n));
  EXPECT_EQ(f->changedB, 2u);
  EXPECT_EQ(f->groups, 1u);
  // The square's four edges, each split at the 19 grid vertices on it; the
  // grid's own border edges have none on them, and interior edges cancel
  // before any splitting.
  EXPECT_EQ(f->edgeSplits, size_t(4 * (n - 1)));
  EXPECT_LE(f->bound, 1e-11);
  // The other way round: the same bound.
  const std::optional<FlatChangeBound> back = flatChangeBound(two, grid, kSlack);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->bound, f->bound);
}

TEST(FlatChangeBound, IdenticalSurfacesAreAtZero) {
  const TriangleSoup grid = heightFieldSoup(8, 1.0, [](double, double) { return 0.0; });
  const std::optional<FlatChangeBound> f = flatChangeBound(grid, grid, kSlack);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->bound, 0);
  EXPECT_EQ(f->changedA + f->changedB, 0u);
}

// The case that defeated grouping by shared corners alone: the coarse cube
// dropped every vertex on its edges, the creases between two planes, so
// each face's triangles are bounded by edges u -> w where the fine cube has
// u -> v -> w.
TEST(FlatChangeBound, ACubeThatDroppedItsCreaseVerticesIsCertified) {
  const TriangleSoup fine = gridCube(4), coarse = gridCube(1);
  const std::optional<FlatChangeBound> f = flatChangeBound(fine, coarse, kSlack);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->changedA, size_t(6 * 2 * 16));
  EXPECT_EQ(f->changedB, 12u);
  EXPECT_EQ(f->groups, 6u);
  // Each of the 12 cube edges is an open edge of the two faces meeting
  // there, on both sides; the coarse one is split at its 3 inner vertices.
  EXPECT_EQ(f->edgeSplits, size_t(12 * 2 * 3));
  EXPECT_LE(f->bound, 1e-11);
}

// Rotated in float, the faces are planes up to rounding: still certified,
// with a bound that covers what the searches find.
TEST(FlatChangeBound, ARotatedCubeIsBoundedAboveTheSearchedDistance) {
  const TriangleSoup fine = gridCube(4, true), coarse = gridCube(1, true);
  const std::optional<FlatChangeBound> f = flatChangeBound(fine, coarse, kSlack);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->groups, 6u);
  EXPECT_GT(f->bound, 0);
  EXPECT_LE(f->bound, 1e-5);
  const HausdorffBound searched = hausdorffBound(fine, coarse, 0.01, 1);
  EXPECT_GE(f->bound, searched.lower);
}

TEST(FlatChangeBound, AHoleABumpAnOverlapOrAFoldIsLeftToTheSearches) {
  const int n = 20;
  const TriangleSoup grid = heightFieldSoup(n, 2.0, [](double, double) { return 0.0; });
  TriangleSoup hole = twoTriangleSquare(2.0);
  hole.indices.resize(3);
  EXPECT_FALSE(flatChangeBound(grid, hole, kSlack).has_value());
  // A bump of 1 mm in the grid's middle: not flat.
  TriangleSoup bump = grid;
  bump.positions[3 * (10 * (n + 1) + 10) + 2] = 0.001f;
  EXPECT_FALSE(flatChangeBound(bump, twoTriangleSquare(2.0), kSlack).has_value());
  // Covered twice: the two triangles and a fan around the centre (a grid
  // vertex) over the same square.
  TriangleSoup twice = twoTriangleSquare(2.0);
  addVertex(twice, 1, 1, 0);
  twice.indices.insert(twice.indices.end(), {0, 1, 4, 1, 3, 4, 3, 2, 4, 2, 0, 4});
  EXPECT_FALSE(flatChangeBound(grid, twice, kSlack).has_value());
  // Larger than the grid.
  EXPECT_FALSE(flatChangeBound(grid, twoTriangleSquare(2.5), kSlack).has_value());
  // One triangle turned over: the same corners, so the point set is the
  // same, but together with a third it folds.
  TriangleSoup fold = twoTriangleSquare(2.0);
  fold.indices.insert(fold.indices.end(), {0, 2, 3});
  EXPECT_FALSE(flatChangeBound(grid, fold, kSlack).has_value());
}

TEST(FlatChangeBound, ACreaseVertexOffTheCreaseOrAZeroAreaTriangleIsLeftToTheSearches) {
  // The fine cube's first face: vertex (1, 0) lies on the cube edge along y
  // = 0; moved 1 mm out (z = -0.001) it no longer does.
  TriangleSoup bent = gridCube(4);
  bent.positions[3 * 1 + 2] = -0.001f;
  EXPECT_FALSE(flatChangeBound(bent, gridCube(1), kSlack).has_value());
  // Moved by 1e-7, within a quarter of the slack: certified, the bound
  // covers it.
  TriangleSoup nudged = gridCube(4);
  nudged.positions[3 * 1 + 2] = -1e-7f;
  const std::optional<FlatChangeBound> f = flatChangeBound(nudged, gridCube(1), kSlack);
  ASSERT_TRUE(f.has_value());
  EXPECT_GE(f->bound, 1e-7);
  EXPECT_LE(f->bound, kSlack);
  EXPECT_GE(f->bound, hausdorffBound(nudged, gridCube(1), 0.01, 1).lower);
  // A zero-area triangle among the changed ones covers a segment the
  // winding argument does not see.
  TriangleSoup sliver = twoTriangleSquare(2.0);
  sliver.indices.insert(sliver.indices.end(), {0, 3, 3});
  const TriangleSoup grid = heightFieldSoup(20, 2.0, [](double, double) { return 0.0; });
  EXPECT_FALSE(flatChangeBound(grid, sliver, kSlack).has_value());
}

}  // namespace
}  // namespace toonbake
