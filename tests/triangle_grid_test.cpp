// The nearest-triangle search (mesh/triangle_grid.h) against comparing every
// triangle: the same distance for points on, near and far from a bumpy
// surface crossed by long slanted slivers (whose boxes hold many cells they
// do not touch) and a zero-area triangle, with and without hints, and the
// early answer within `enough` when one exists.
#include "mesh/triangle_grid.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/triangle_soups.h"

namespace toonbake {
namespace {

// A 40 x 40 height field z = 0.3 sin(x) cos(y) over [0, 10]^2, 12 slivers
// from one corner of the box to the other, and a triangle with one corner
// repeated (zero area: it counts as its edges).
TriangleSoup bumpySurfaceWithSlivers() {
  TriangleSoup s = heightFieldSoup(40, 10.0, [](double x, double y) { return 0.3 * std::sin(x) * std::cos(y); });
  for (int k = 0; k < 12; ++k) {
    const uint32_t base = uint32_t(s.positions.size() / 3);
    const double o = 0.7 * k;
    addVertex(s, o, 0, -2);
    addVertex(s, o + 0.05, 0, -2);
    addVertex(s, 10 - o, 10, 3);
    s.indices.insert(s.indices.end(), {base, base + 1, base + 2});
  }
  const uint32_t base = uint32_t(s.positions.size() / 3);
  addVertex(s, 2, 8, 1);
  addVertex(s, 7, 3, 1.5);
  s.indices.insert(s.indices.end(), {base, base + 1, base + 1});
  return s;
}

double bruteForceSq(const TriangleSoup& s, const glm::dvec3& p) {
  double best = HUGE_VAL;
  for (size_t t = 0; t < s.triangleCount(); ++t)
    best = std::min(best, triangleDistanceSq(p, soupVertex(s, s.indices[3 * t]), soupVertex(s, s.indices[3 * t + 1]),
                                             soupVertex(s, s.indices[3 * t + 2])));
  return best;
}

// Points from a fixed linear congruential sequence: every third one next to
// the height field, the others over the box grown by half its size on each
// side (some far outside the surface's grid).
std::vector<glm::dvec3> queryPoints(size_t count) {
  uint64_t state = 12345;
  auto next = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return double(state >> 11) / double(1ull << 53);
  };
  std::vector<glm::dvec3> points;
  for (size_t i = 0; i < count; ++i) {
    if (i % 3 == 0) {  // within a millimetre of the height field
      const double x = 10 * next(), y = 10 * next();
      points.push_back({x, y, 0.3 * std::sin(x) * std::cos(y) + 1e-3 * (next() - 0.5)});
      continue;
    }
    points.push_back({-5 + 20 * next(), -5 + 20 * next(), -4.5 + 10 * next()});
  }
  return points;
}

TEST(TriangleGrid, NearestIsTheClosestOfAllTriangles) {
  const TriangleSoup s = bumpySurfaceWithSlivers();
  const TriangleGrid g = buildTriangleGrid(s);
  size_t farOutside = 0;
  for (const glm::dvec3& p : queryPoints(3000)) {
    const double brute = bruteForceSq(s, p);
    const NearestTriangle found = nearestTriangle(g, p, 0);
    ASSERT_LT(found.triangle, s.triangleCount());
    EXPECT_NEAR(found.distanceSq, brute, 1e-12 * brute) << p.x << " " << p.y << " " << p.z;
    // The distance returned is the triangle's own.
    const glm::dvec3* tri = g.triangle(found.triangle);
    EXPECT_EQ(found.distanceSq, triangleDistanceSq(p, tri[0], tri[1], tri[2]));
    farOutside += p.x < -2 || p.x > 12 || p.y < -2 || p.y > 12;
  }
  EXPECT_GT(farOutside, 500u);  // the grid's outside is searched too
}

TEST(TriangleGrid, HintsChangeNoDistance) {
  const TriangleSoup s = bumpySurfaceWithSlivers();
  const TriangleGrid g = buildTriangleGrid(s);
  const std::vector<glm::dvec3> points = queryPoints(1000);
  for (size_t i = 0; i < points.size(); ++i) {
    const uint32_t far = uint32_t(s.triangleCount() - 1 - i % 7), near = nearestTriangle(g, points[i], 0).triangle;
    const double plain = nearestTriangle(g, points[i], 0).distanceSq;
    EXPECT_EQ(nearestTriangle(g, points[i], 0, {far}).distanceSq, plain);
    EXPECT_EQ(nearestTriangle(g, points[i], 0, {far, near, UINT32_MAX}).distanceSq, plain);
  }
}

TEST(TriangleGrid, EnoughAnswersWithATriangleThatClose) {
  const TriangleSoup s = bumpySurfaceWithSlivers();
  const TriangleGrid g = buildTriangleGrid(s);
  size_t early = 0;
  for (const glm::dvec3& p : queryPoints(2000)) {
    const double brute = bruteForceSq(s, p), enough = 0.2;
    const NearestTriangle found = nearestTriangle(g, p, enough, {0});
    if (brute <= enough * enough) {
      EXPECT_LE(found.distanceSq, enough * enough);
      ++early;
    } else {
      EXPECT_NEAR(found.distanceSq, brute, 1e-12 * brute);
    }
  }
  EXPECT_GT(early, 600u);  // the points put on the surface, at least
}

}  // namespace
}  // namespace toonbake
