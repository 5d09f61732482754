// The cel band error (mesh/cel_band_error.h) skips a light whose largest
// possible displacement on a triangle, 1 - |shortest interpolated normal|
// over the gradient of N·L, cannot pass the maximum found so far. Skipping
// must not change the maximum: the same mesh with its triangles in reverse
// order, where other lights are skipped, gives the same bits. Triangles are
// visited longest edge first and the rest skipped once no edge left is
// longer than the maximum: a mesh split in two gives the larger part's bits.
#include "mesh/cel_band_error.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "scene/math.h"

namespace toonbake {
namespace {

// A UV sphere with smooth normals (a coarse band of rings, then fine ones:
// triangles of many sizes) and a few quads whose corner normals disagree
// strongly (where the displacement is largest).
Mesh sphereWithCreases() {
  Primitive p;
  p.hasIndices = true;
  Attribute pos{"POSITION", 3, {}}, nrm{"NORMAL", 3, {}};
  const int rings = 24, segments = 32;
  for (int r = 0; r <= rings; ++r) {
    const double t = r < 6 ? 0.5 * r / 6 : 0.5 + 2.64 * (r - 6) / (rings - 6);  // coarse cap, then fine
    const double v = std::min(t, 3.14159265358979);
    for (int s = 0; s <= segments; ++s) {
      const double u = 2 * 3.14159265358979 * s / segments;
      const float n[3] = {float(std::sin(v) * std::cos(u)), float(std::cos(v)), float(std::sin(v) * std::sin(u))};
      pos.data.insert(pos.data.end(), {2 * n[0], 2 * n[1], 2 * n[2]});
      nrm.data.insert(nrm.data.end(), {n[0], n[1], n[2]});
    }
  }
  for (uint32_t r = 0; r < uint32_t(rings); ++r)
    for (uint32_t s = 0; s < uint32_t(segments); ++s) {
      const uint32_t a = r * (segments + 1) + s, b = a + 1, c = a + segments + 1, d = c + 1;
      p.indices.insert(p.indices.end(), {a, c, b, b, c, d});
    }
  for (int q = 0; q < 4; ++q) {
    const uint32_t base = uint32_t(pos.data.size() / 3);
    const float x = 3.0f + float(q);
    pos.data.insert(pos.data.end(), {x, 0, 0, x + 0.5f, 0, 0, x, 0.5f, 0});
    nrm.data.insert(nrm.data.end(), {0, 0, 1, 0.7071f, 0, 0.7071f, 0, 0.6f + 0.1f * float(q), 0.8f - 0.1f * float(q)});
    p.indices.insert(p.indices.end(), {base, base + 1, base + 2});
  }
  p.attributes = {pos, nrm};
  Mesh m;
  m.primitives.push_back(std::move(p));
  return m;
}

Mesh reversed(Mesh m) {
  std::vector<uint32_t>& idx = m.primitives[0].indices;
  std::vector<uint32_t> out;
  for (size_t t = idx.size() / 3; t-- > 0;) out.insert(out.end(), {idx[3 * t], idx[3 * t + 1], idx[3 * t + 2]});
  idx = out;
  return m;
}

TEST(CelBandError, TheMaximumDoesNotDependOnTriangleOrder) {
  const Mesh m = sphereWithCreases();
  const std::vector<Direction> lights = sphereDirections(32);
  for (int subdivision : {2, 4, 8}) {
    const BandError forward = celBandError(m, lights, {1.0 / 3, 2.0 / 3}, subdivision, 1e12);
    const BandError backward = celBandError(reversed(m), lights, {1.0 / 3, 2.0 / 3}, subdivision, 1e12);
    ASSERT_TRUE(forward.hasNormals);
    EXPECT_GT(forward.displacement, 0.01);
    EXPECT_EQ(forward.displacement, backward.displacement) << "subdivision " << subdivision;
    // Every lattice point of every light is counted, evaluated or skipped.
    EXPECT_EQ(forward.samples, backward.samples);
  }
}

// The first part keeps the creased quads (the largest displacement, capped
// near their edges' length), the second only the sphere's small triangles,
// all skipped once the quads are visited first in the whole mesh.
TEST(CelBandError, AMeshGivesTheLargerOfItsPartsDisplacements) {
  const Mesh whole = sphereWithCreases();
  const std::vector<uint32_t>& idx = whole.primitives[0].indices;
  const size_t sphere = idx.size() - 12;  // the creased quads are the last 4 triangles
  Mesh fine = whole, creases = whole;
  fine.primitives[0].indices.assign(idx.begin() + ptrdiff_t(sphere / 2), idx.begin() + ptrdiff_t(sphere));
  creases.primitives[0].indices.erase(creases.primitives[0].indices.begin() + ptrdiff_t(sphere / 2),
                                      creases.primitives[0].indices.begin() + ptrdiff_t(sphere));
  const std::vector<Direction> lights = sphereDirections(32);
  for (int subdivision : {2, 4, 8}) {
    const BandError all = celBandError(whole, lights, {1.0 / 3, 2.0 / 3}, subdivision, 1e12);
    const BandError a = celBandError(creases, lights, {1.0 / 3, 2.0 / 3}, subdivision, 1e12);
    const BandError b = celBandError(fine, lights, {1.0 / 3, 2.0 / 3}, subdivision, 1e12);
    EXPECT_GT(a.displacement, b.displacement) << "subdivision " << subdivision;
    EXPECT_GT(b.displacement, 0) << "subdivision " << subdivision;
    EXPECT_EQ(all.displacement, std::max(a.displacement, b.displacement)) << "subdivision " << subdivision;
    EXPECT_EQ(all.samples, a.samples + b.samples) << "subdivision " << subdivision;
  }
}

// Only the sphere: smooth everywhere, its displacement is small but not zero.
TEST(CelBandError, ASmoothSphereMovesItsBandsLittle) {
  Mesh m = sphereWithCreases();
  m.primitives[0].indices.resize(m.primitives[0].indices.size() - 12);
  const BandError smooth = celBandError(m, sphereDirections(32), {1.0 / 3, 2.0 / 3}, 4, 1e12);
  const BandError creased = celBandError(sphereWithCreases(), sphereDirections(32), {1.0 / 3, 2.0 / 3}, 4, 1e12);
  EXPECT_GT(smooth.displacement, 0);
  EXPECT_LT(smooth.displacement, creased.displacement);
  EXPECT_EQ(celBandError(reversed(m), sphereDirections(32), {1.0 / 3, 2.0 / 3}, 4, 1e12).displacement,
            smooth.displacement);
}

// Flat shading (one normal at a face's three corners, as the fixture's
// props have): per pixel and per vertex N·L agree, no band moves, and every
// lattice point of every light is counted.
TEST(CelBandError, AFlatShadedMeshMovesNoBand) {
  Mesh m = sphereWithCreases();
  Primitive& p = m.primitives[0];
  Attribute flatPos{"POSITION", 3, {}}, flatNrm{"NORMAL", 3, {}};
  const std::vector<float>& pos = p.attributes[0].data;
  for (size_t t = 0; t + 2 < p.indices.size(); t += 3) {
    float c[3][3];
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j) c[k][j] = pos[3 * size_t(p.indices[t + size_t(k)]) + size_t(j)];
    const glm::dvec3 n = glm::normalize(glm::cross(glm::dvec3(c[1][0] - c[0][0], c[1][1] - c[0][1], c[1][2] - c[0][2]),
                                                   glm::dvec3(c[2][0] - c[0][0], c[2][1] - c[0][1], c[2][2] - c[0][2])));
    for (int k = 0; k < 3; ++k) {
      flatPos.data.insert(flatPos.data.end(), {c[k][0], c[k][1], c[k][2]});
      flatNrm.data.insert(flatNrm.data.end(), {float(n.x), float(n.y), float(n.z)});
    }
  }
  const size_t triangles = p.indices.size() / 3;
  p.attributes = {flatPos, flatNrm};
  p.indices.resize(3 * triangles);
  std::iota(p.indices.begin(), p.indices.end(), 0u);
  const BandError flat = celBandError(m, sphereDirections(32), {1.0 / 3, 2.0 / 3}, 4, 1e12);
  ASSERT_TRUE(flat.hasNormals);
  EXPECT_EQ(flat.displacement, 0.0);
  EXPECT_EQ(flat.samples, triangles * 12 * 32);  // (4 + 1)(4 + 2) / 2 - 3 lattice points, 32 lights
}

}  // namespace
}  // namespace toonbake
