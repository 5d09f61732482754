// Similar copies (mesh/similar_copy.h): a mesh turned, moved and scaled is
// found with its scale and a deviation of float rounding; a mirror image,
// other texture coordinates, unturned normals or other index lists are not
// a copy, nor is one moved beyond the tolerance.
#include "mesh/similar_copy.h"

#include <gtest/gtest.h>

#include <cmath>

#include "scene/math.h"

namespace toonbake {
namespace {

// A bent 8 x 8 sheet with normals (up) and texture coordinates.
Mesh sheet() {
  Primitive p;
  Attribute pos{"POSITION", 3, {}}, nrm{"NORMAL", 3, {}}, uv{"TEXCOORD_0", 2, {}};
  for (int j = 0; j <= 8; ++j)
    for (int i = 0; i <= 8; ++i) {
      pos.data.insert(pos.data.end(), {float(i), float(j), float(0.05 * i * i)});
      nrm.data.insert(nrm.data.end(), {0, 0, 1});
      uv.data.insert(uv.data.end(), {float(i) / 8, float(j) / 8});
    }
  for (uint32_t j = 0; j < 8; ++j)
    for (uint32_t i = 0; i < 8; ++i) {
      const uint32_t a = j * 9 + i, b = a + 1, c = a + 9, d = c + 1;
      p.indices.insert(p.indices.end(), {a, b, d, a, d, c});
    }
  p.hasIndices = true;
  p.attributes = {pos, nrm, uv};
  Mesh m;
  m.primitives = {p};
  return m;
}

// Each position to scale * R x + t and each normal to R n, in float.
Mesh moved(const Mesh& m, double scale, bool turnNormals = true) {
  const double angle = 40 * M_PI / 180;
  const glm::dvec3 axis = glm::normalize(glm::dvec3(2, -1, 3)), t(-7, 3.5, 12);
  auto turn = [&](glm::dvec3 v) {
    return v * std::cos(angle) + glm::cross(axis, v) * std::sin(angle) + axis * glm::dot(axis, v) * (1 - std::cos(angle));
  };
  Mesh out = m;
  for (Attribute& a : out.primitives[0].attributes) {
    if (a.components != 3 || (a.semantic == "NORMAL" && !turnNormals)) continue;
    for (size_t v = 0; v < a.count(); ++v) {
      const glm::dvec3 x(a.data[3 * v], a.data[3 * v + 1], a.data[3 * v + 2]);
      const glm::dvec3 y = a.semantic == "POSITION" ? scale * turn(x) + t : turn(x);
      for (int k = 0; k < 3; ++k) a.data[3 * v + size_t(k)] = float(y[k]);
    }
  }
  return out;
}

TEST(SimilarCopy, ATurnedMovedAndScaledCopyIsFoundWithItsScale) {
  const Mesh original = sheet();
  for (double scale : {1.0, 0.25, 3.0}) {
    const std::optional<SimilarCopy> c = similarCopy(original, moved(original, scale), 1e-5);
    ASSERT_TRUE(c.has_value()) << scale;
    EXPECT_NEAR(c->scale, scale, 1e-6);
    // Float rounding of coordinates up to ~25 units: below 1e-5.
    EXPECT_GT(c->deviation, 0);
    EXPECT_LT(c->deviation, 1e-5);
    EXPECT_EQ(similarShapeHash(original), similarShapeHash(moved(original, scale)));
  }
  // Itself: scale 1, deviation only the rounding margin.
  const std::optional<SimilarCopy> same = similarCopy(original, original, 1e-9);
  ASSERT_TRUE(same.has_value());
  EXPECT_DOUBLE_EQ(same->scale, 1);
  EXPECT_LT(same->deviation, 1e-9);
}

TEST(SimilarCopy, AMirrorOtherAttributesOrAMovedVertexAreNotACopy) {
  const Mesh original = sheet();
  Mesh mirror = original;
  for (size_t v = 0; v < mirror.primitives[0].attributes[0].count(); ++v)
    mirror.primitives[0].attributes[0].data[3 * v] *= -1;
  EXPECT_FALSE(similarCopy(original, mirror, 1e-3).has_value());
  // Normals left as they were while the positions turn.
  EXPECT_FALSE(similarCopy(original, moved(original, 2, false), 1e-3).has_value());
  // Other texture coordinates (a seam elsewhere): another shape.
  Mesh otherUv = moved(original, 2);
  otherUv.primitives[0].attributes[2].data[5] += 0.5f;
  EXPECT_NE(similarShapeHash(otherUv), similarShapeHash(original));
  EXPECT_FALSE(similarCopy(original, otherUv, 1e-3).has_value());
  // Other index lists.
  Mesh flipped = moved(original, 2);
  std::swap(flipped.primitives[0].indices[1], flipped.primitives[0].indices[2]);
  EXPECT_FALSE(similarCopy(original, flipped, 1e-3).has_value());
  // One vertex moved by 1e-3: a copy within 1e-2, not within 1e-4.
  Mesh nudged = moved(original, 2);
  nudged.primitives[0].attributes[0].data[3 * 40 + 2] += 1e-3f;
  EXPECT_TRUE(similarCopy(original, nudged, 1e-2).has_value());
  EXPECT_FALSE(similarCopy(original, nudged, 1e-4).has_value());
}

}  // namespace
}  // namespace toonbake
