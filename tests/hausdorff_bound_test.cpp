// The certified Hausdorff bound (mesh/hausdorff_bound.h): never below the
// true distance, within its tolerance above it, on cases whose distance is
// known exactly, on long thin triangles, and the same for any thread count.
#include "mesh/hausdorff_bound.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "mesh/lod_simplify.h"
#include "scene/loader.h"
#include "tests/test_util.h"
#include "tests/triangle_soups.h"

namespace toonbake {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A strip of `segments` quads on the circle of radius r between angles
// -half and +half (in the xy plane), extruded along z over [0, length]; a
// vertex at angle 0 when segments is even.
TriangleSoup arcStrip(double r, double half, int segments, double length) {
  TriangleSoup s;
  for (int i = 0; i <= segments; ++i) {
    const double a = -half + 2 * half * i / segments;
    addVertex(s, r * std::sin(a), r * std::cos(a), 0);
    addVertex(s, r * std::sin(a), r * std::cos(a), length);
  }
  for (uint32_t i = 0; i < uint32_t(segments); ++i) {
    const uint32_t a = 2 * i, b = 2 * i + 1, c = 2 * i + 2, d = 2 * i + 3;
    s.indices.insert(s.indices.end(), {a, c, b, b, c, d});
  }
  return s;
}

// The chord plane between the arc's ends, cut into `slivers` triangles per
// side that each run the whole length (long and thin on purpose).
TriangleSoup chordSlivers(double r, double half, int slivers, double length) {
  TriangleSoup s;
  const double x = r * std::sin(half), y = r * std::cos(half);
  for (int i = 0; i <= slivers; ++i) {
    const double u = -x + 2 * x * i / slivers;
    addVertex(s, u, y, 0);
    addVertex(s, u, y, length);
  }
  for (uint32_t i = 0; i < uint32_t(slivers); ++i) {
    const uint32_t a = 2 * i, b = 2 * i + 1, c = 2 * i + 2, d = 2 * i + 3;
    s.indices.insert(s.indices.end(), {a, c, b, b, c, d});
  }
  return s;
}

// A chord across a finely tessellated arc: the farthest points are the
// arc's middle vertex and the chord's middle line, r (1 - cos half) apart.
TEST(HausdorffBound, ChordAcrossAFineArcIsBoundedWithinOnePercent) {
  const double r = 10, half = kPi / 6, length = 75;
  const double truth = r * (1 - std::cos(half));
  for (int slivers : {1, 7, 50}) {
    const TriangleSoup arc = arcStrip(r, half, 400, length), chord = chordSlivers(r, half, slivers, length);
    const HausdorffBound h = hausdorffBound(arc, chord, 0.01, 2);
    const double slack = 1e-6 * std::hypot(2 * r * std::sin(half), length, r);
    EXPECT_GE(h.upper, truth * (1 - 1e-6)) << slivers;  // float positions: 1e-6 relative
    EXPECT_LE(h.upper, truth * 1.01 + slack) << slivers;
    EXPECT_LE(h.lower, truth * (1 + 1e-6)) << slivers;
    EXPECT_GE(h.lower, truth * (1 - 1e-6)) << slivers;  // the middle vertex is a sample
    EXPECT_EQ(h.unrefined, 0u) << slivers;
  }
}

// A 100 x 100 square at z = 0, two triangles.
TriangleSoup square() {
  TriangleSoup plane;
  addVertex(plane, 0, 0, 0);
  addVertex(plane, 100, 0, 0);
  addVertex(plane, 0, 100, 0);
  addVertex(plane, 100, 100, 0);
  plane.indices = {0, 1, 2, 2, 1, 3};
  return plane;
}

// Two parallel planes 0.25 apart; and a long sliver rising off a coarse
// plane: its far end, 0.5 above, is the farthest of its points.
TEST(HausdorffBound, ParallelPlanesAndAnOffsetSliver) {
  const TriangleSoup plane = square();
  TriangleSoup lifted = plane;
  for (size_t i = 2; i < lifted.positions.size(); i += 3) lifted.positions[i] = 0.25f;
  const HausdorffBound h = hausdorffBound(plane, lifted, 0.01, 1);
  EXPECT_NEAR(h.upper, 0.25, 1e-7);
  EXPECT_NEAR(h.lower, 0.25, 1e-7);

  // A sliver 90 long rising from 0 to 0.5 above the plane, 0.01 wide.
  TriangleSoup sliver;
  addVertex(sliver, 5, 50, 0);
  addVertex(sliver, 95, 50, 0.5);
  addVertex(sliver, 5, 50.01, 0);
  sliver.indices = {0, 1, 2};
  // The sliver's side is measured first (a's points to b): bounded to 1 %
  // of its own distance. The plane's side, far larger, is the symmetric one.
  const HausdorffBound s = hausdorffBound(sliver, plane, 0.01, 1);
  EXPECT_GE(s.forward, 0.5 * (1 - 1e-6));
  EXPECT_LE(s.forward, 0.5 * 1.01 + 1e-6 * 150);
  EXPECT_GE(s.upper, s.backward);
  EXPECT_GT(s.backward, 40);  // the plane's far corners, tens of units from the sliver
  // Measured the other way round, the sliver's side comes second and need
  // only be bounded to the tolerance of the plane's side: it is still an
  // upper bound, no longer a tight one.
  const HausdorffBound r = hausdorffBound(plane, sliver, 0.01, 1);
  EXPECT_GE(r.backward, 0.5 * (1 - 1e-6));
  EXPECT_LE(r.backward, r.forward * 1.01 + 1e-6 * 150);
  EXPECT_NEAR(r.upper, s.upper, 0.01 * s.upper);
}

// A 20 x 20 grid with one vertex raised 0.5 against the same grid flat: all
// but the six triangles around that vertex are the same in both, bit for bit
// (as most of a level is its LOD0's), and settle by the shortcut (a vertex at
// a vertex of the other surface is at distance 0, a triangle equal to one of
// the other's is on it). The farthest point is the raised vertex, 0.5 above
// the flat grid; the bound must find it however little else it searches.
TEST(HausdorffBound, TrianglesBothSurfacesShareSettleAndTheChangeIsFound) {
  const int n = 20;
  const TriangleSoup flat = heightFieldSoup(n, n, [](double, double) { return 0.0; });
  TriangleSoup bump = flat;
  bump.positions[3 * (10 * (n + 1) + 10) + 2] = 0.5f;
  for (const HausdorffBound& h : {hausdorffBound(bump, flat, 0.01, 1), hausdorffBound(flat, bump, 0.01, 2)}) {
    EXPECT_GE(h.upper, 0.5);
    EXPECT_LE(h.upper, 0.5 * 1.01);
    EXPECT_NEAR(h.lower, 0.5, 1e-12);
    // Every vertex is searched or matched, and only the six changed
    // triangles in each direction need more than their root bound.
    EXPECT_LE(h.cells, 2 * size_t(2 * n * n) + 2 * 6 * 64);
  }
  // The flat grid against itself: everything shared, distance 0.
  const HausdorffBound same = hausdorffBound(flat, flat, 0.01, 1);
  EXPECT_EQ(same.upper, 0);
  EXPECT_EQ(same.lower, 0);
}

// A vertex no triangle uses (here the last one: its incident list is empty
// and ends the array) has no fan; the bound is that of the used ones. Under
// ASan this read one element past the incident list (CI, 2026-12-22).
TEST(HausdorffBound, AVertexNoTriangleUsesHasNoFan) {
  TriangleSoup plane = square();
  addVertex(plane, 500, 500, 500);  // unused
  TriangleSoup lifted = plane;
  for (size_t i = 2; i < lifted.positions.size(); i += 3) lifted.positions[i] += 0.25f;
  const TriangleGrid grid = buildTriangleGrid(plane);
  EXPECT_EQ(grid.fanStart[5], grid.fanStart[4]);  // vertex 4: no fan
  const HausdorffBound h = hausdorffBound(plane, lifted, 0.01, 1);
  EXPECT_NEAR(h.upper, 0.25, 1e-7);
  EXPECT_NEAR(h.lower, 0.25, 1e-7);
}

// Two parallel squares 0.25 apart, split along opposite diagonals: every
// triangle of each lies over an edge of the other, where no one triangle of
// the other is nearest to all of it. The hinge bound (the two triangles
// meeting at that edge, each over its own side) settles each triangle at
// once; without it, nodes along the diagonal had to shrink towards a tenth of
// the distance before one candidate bounded them.
TEST(HausdorffBound, TrianglesAcrossAnEdgeOfTheOtherSurfaceSettleAtOnce) {
  TriangleSoup below, above;
  for (TriangleSoup* s : {&below, &above}) {
    const float z = s == &below ? 0.0f : 0.25f;
    addVertex(*s, 0, 0, z);
    addVertex(*s, 10, 0, z);
    addVertex(*s, 0, 10, z);
    addVertex(*s, 10, 10, z);
  }
  below.indices = {0, 1, 2, 2, 1, 3};  // diagonal 1-2
  above.indices = {0, 1, 3, 0, 3, 2};  // diagonal 0-3
  const HausdorffBound h = hausdorffBound(below, above, 0.01, 1);
  EXPECT_NEAR(h.upper, 0.25, 1e-7);
  EXPECT_NEAR(h.lower, 0.25, 1e-7);
  EXPECT_EQ(h.unrefined, 0u);
  EXPECT_EQ(h.cells, 4u);  // the four root triangles, none split
}

// A flat hexagon fanned around its centre, and the same hexagon 0.25 above
// it fanned from one rim vertex: the centre vertex lies under the inside of
// an upper triangle, where six lower triangles meet and no one or two of them
// bound all of it. The fan bound (the six, each over its own sector around
// the centre) settles the two directions in 50 (sub-)triangles; without it
// the nodes around the centre shrink further: 150.
TEST(HausdorffBound, AVertexWhereSixTrianglesMeetUnderAnotherTriangleSettlesQuickly) {
  TriangleSoup fanned, fromRim;
  addVertex(fanned, 0.7, 0.9, 0);  // off the upper triangles' edges and their midpoints
  for (int i = 0; i < 6; ++i) {
    const double a = kPi / 3 * i;
    addVertex(fanned, 4 * std::cos(a), 4 * std::sin(a), 0);
    addVertex(fromRim, 4 * std::cos(a), 4 * std::sin(a), 0.25);
  }
  for (uint32_t i = 0; i < 6; ++i) fanned.indices.insert(fanned.indices.end(), {0, 1 + i, 1 + (i + 1) % 6});
  fromRim.indices = {0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 5};
  const HausdorffBound h = hausdorffBound(fromRim, fanned, 0.01, 1);
  EXPECT_NEAR(h.upper, 0.25, 0.25 * 0.01 + 1e-6 * 8);
  EXPECT_GE(h.upper, 0.25 * (1 - 1e-6));
  EXPECT_EQ(h.unrefined, 0u);
  EXPECT_LE(h.cells, 60u) << "50 with the fan bound, 150 without";
}

// Bit-identical for 1, 2 and 4 threads on a mesh of many triangles.
TEST(HausdorffBound, TheSameForAnyThreadCount) {
  const TriangleSoup arc = arcStrip(10, kPi / 3, 3000, 20), chord = chordSlivers(10, kPi / 3, 9, 20);
  const HausdorffBound one = hausdorffBound(arc, chord, 0.01, 1);
  for (int threads : {2, 4}) {
    const HausdorffBound h = hausdorffBound(arc, chord, 0.01, threads);
    EXPECT_EQ(h.upper, one.upper) << threads;
    EXPECT_EQ(h.lower, one.lower) << threads;
    EXPECT_EQ(h.cells, one.cells) << threads;
  }
}

}  // namespace
}  // namespace toonbake
