// Similar parts (mesh/similar_part.h): a mesh holding a turned, moved and
// scaled copy of all of another mesh's components, among triangles of its
// own and in the same order, is found with the copy's scale, each original
// vertex's place and the extra triangles; parts arranged differently, a
// missing component or no extra triangles are not.
#include "mesh/similar_part.h"

#include <gtest/gtest.h>

#include <cmath>

#include "scene/math.h"

namespace toonbake {
namespace {

// An n x n sheet bent by `bend`, at x offset `at`, as vertices and triangles
// appended to p (positions, normals up, texture coordinates).
void appendSheet(Primitive& p, int n, double at, double bend) {
  Attribute& pos = p.attributes[0];
  Attribute& nrm = p.attributes[1];
  Attribute& uv = p.attributes[2];
  const uint32_t base = uint32_t(pos.count());
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      pos.data.insert(pos.data.end(), {float(at + i), float(j), float(bend * i * i)});
      nrm.data.insert(nrm.data.end(), {0, 0, 1});
      uv.data.insert(uv.data.end(), {float(i) / float(n), float(j) / float(n)});
    }
  const uint32_t row = uint32_t(n) + 1;
  for (uint32_t j = 0; j < uint32_t(n); ++j)
    for (uint32_t i = 0; i < uint32_t(n); ++i) {
      const uint32_t a = base + j * row + i, b = a + 1, c = a + row, d = c + 1;
      p.indices.insert(p.indices.end(), {a, b, d, a, d, c});
    }
}

Primitive emptyPrimitive() {
  Primitive p;
  p.hasIndices = true;
  p.attributes = {{"POSITION", 3, {}}, {"NORMAL", 3, {}}, {"TEXCOORD_0", 2, {}}};
  return p;
}

// Positions and normals from vertex `from` on to scale * R x + t and R n.
void move(Primitive& p, uint32_t from, double scale, glm::dvec3 t) {
  const double angle = 40 * M_PI / 180;
  const glm::dvec3 axis = glm::normalize(glm::dvec3(2, -1, 3));
  auto turn = [&](glm::dvec3 v) {
    return v * std::cos(angle) + glm::cross(axis, v) * std::sin(angle) + axis * glm::dot(axis, v) * (1 - std::cos(angle));
  };
  for (Attribute& a : p.attributes) {
    if (a.components != 3) continue;
    for (size_t v = from; v < a.count(); ++v) {
      const glm::dvec3 x(a.data[3 * v], a.data[3 * v + 1], a.data[3 * v + 2]);
      const glm::dvec3 y = a.semantic == "POSITION" ? scale * turn(x) + t : turn(x);
      for (int k = 0; k < 3; ++k) a.data[3 * v + size_t(k)] = float(y[k]);
    }
  }
}

Mesh meshOf(Primitive p) {
  Mesh m;
  m.primitives = {std::move(p)};
  return m;
}

// Two sheets (two components): the original.
Mesh twoSheets() {
  Primitive p = emptyPrimitive();
  appendSheet(p, 8, 0, 0.05);
  appendSheet(p, 6, 20, -0.1);
  return meshOf(std::move(p));
}

// An extra sheet, then the two sheets turned, scaled by 1.7 and moved; the
// copy's first vertex and its second sheet's.
Primitive extraThenCopy(uint32_t& copyStart, uint32_t& secondSheet) {
  Primitive p = emptyPrimitive();
  appendSheet(p, 4, -30, 0.2);
  copyStart = uint32_t(p.attributes[0].count());
  appendSheet(p, 8, 0, 0.05);
  secondSheet = uint32_t(p.attributes[0].count());
  appendSheet(p, 6, 20, -0.1);
  move(p, copyStart, 1.7, {3, -4, 9});
  return p;
}

TEST(SimilarPart, ACopyAmongOtherTrianglesIsFoundWithItsScaleAndItsVertices) {
  const Mesh original = twoSheets();
  // An extra sheet, the copy's two sheets (turned, scaled by 1.7, moved),
  // another extra sheet.
  uint32_t copyStart = 0, second = 0;
  Primitive p = extraThenCopy(copyStart, second);
  appendSheet(p, 3, 40, 0.0);
  const Mesh mesh = meshOf(p);
  const std::optional<SimilarPart> part = similarPart(original, mesh, 1e-5);
  ASSERT_TRUE(part.has_value());
  EXPECT_NEAR(part->copy.scale, 1.7, 1e-6);
  EXPECT_LT(part->copy.deviation, 1e-5);
  EXPECT_EQ(part->extraTriangles, size_t(2 * 4 * 4 + 2 * 3 * 3));
  ASSERT_EQ(part->vertexOf.size(), 1u);
  ASSERT_EQ(part->vertexOf[0].size(), original.primitives[0].vertexCount());
  for (size_t v = 0; v < part->vertexOf[0].size(); ++v) EXPECT_EQ(part->vertexOf[0][v], copyStart + v) << v;
  // The extra triangles are the first and the last sheet's.
  ASSERT_EQ(part->extra[0].size(), 3 * part->extraTriangles);
  for (size_t i = 0; i < part->extra[0].size(); ++i) {
    const uint32_t v = part->extra[0][i];
    EXPECT_TRUE(v < copyStart || v >= copyStart + original.primitives[0].vertexCount()) << i;
  }
}

TEST(SimilarPart, OtherArrangementsAMissingComponentOrNothingElseAreNotAPart) {
  const Mesh original = twoSheets();
  // The second sheet moved by another offset than the first.
  {
    uint32_t first = 0, second = 0;
    Primitive p = extraThenCopy(first, second);
    for (size_t v = second; v < p.attributes[0].count(); ++v) p.attributes[0].data[3 * v] += 0.5f;
    EXPECT_FALSE(similarPart(original, meshOf(p), 1e-5).has_value());
  }
  // Only the first sheet, and an extra one.
  {
    Primitive p = emptyPrimitive();
    appendSheet(p, 8, 0, 0.05);
    appendSheet(p, 4, -30, 0.2);
    EXPECT_FALSE(similarPart(original, meshOf(p), 1e-5).has_value());
  }
  // The copy alone: similarCopy's case.
  {
    Primitive p = emptyPrimitive();
    appendSheet(p, 8, 0, 0.05);
    appendSheet(p, 6, 20, -0.1);
    move(p, 0, 0.5, {1, 1, 1});
    EXPECT_FALSE(similarPart(original, meshOf(p), 1e-5).has_value());
  }
  // The copy's sheets in the other order.
  {
    Primitive p = emptyPrimitive();
    appendSheet(p, 6, 20, -0.1);
    appendSheet(p, 8, 0, 0.05);
    appendSheet(p, 4, -30, 0.2);
    EXPECT_FALSE(similarPart(original, meshOf(p), 1e-5).has_value());
  }
}

}  // namespace
}  // namespace toonbake
