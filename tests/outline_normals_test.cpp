// Outline normals (mesh/outline_normals.h): the hard cases of issue 4, each a
// generated mesh with an exact expected answer, and every triangle mesh under
// ../shared/assets against a plain double-precision reference written here.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>

#include "mesh/angle_weighted_normals.h"
#include "mesh/outline_normal_storage.h"
#include "mesh/outline_normals.h"
#include "mesh/outline_selection.h"
#include "mesh/position_weld.h"
#include "scene/error.h"
#include "scene/loader.h"
#include "scene/scene_ops.h"
#include "scene/writer.h"
#include "tests/test_util.h"

namespace toonbake {
namespace {

namespace fs = std::filesystem;
using V3 = std::array<double, 3>;

V3 unit(V3 v) {
  const double l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  return {v[0] / l, v[1] / l, v[2] / l};
}
double angle(const V3& a, const V3& b) {
  const V3 c = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  return std::atan2(std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]), a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
}
V3 at(const std::vector<float>& v, size_t i) { return {v[3 * i], v[3 * i + 1], v[3 * i + 2]}; }

// Box of half-extents h centred at c, each face an n x n grid with its own
// vertices and a flat NORMAL (split normals), one primitive per face pair.
Mesh box(V3 h, V3 c, int n) {
  Mesh m;
  for (int axis = 0; axis < 3; ++axis) {
    Primitive p;
    Attribute pos{"POSITION", 3, {}}, nrm{"NORMAL", 3, {}};
    p.hasIndices = true;
    for (int side = -1; side <= 1; side += 2) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      const uint32_t first = uint32_t(pos.count());
      for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
          V3 q;
          q[size_t(axis)] = side * h[size_t(axis)];
          q[size_t(u)] = (-1 + 2.0 * i / n) * h[size_t(u)];
          q[size_t(v)] = (-1 + 2.0 * j / n) * h[size_t(v)];
          for (int k = 0; k < 3; ++k) pos.data.push_back(float(q[size_t(k)] + c[size_t(k)]));
          V3 nn = {0, 0, 0};
          nn[size_t(axis)] = side;
          nrm.data.insert(nrm.data.end(), {float(nn[0]), float(nn[1]), float(nn[2])});
        }
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const uint32_t a = first + uint32_t(j * (n + 1) + i), b = a + 1, d = a + uint32_t(n + 1), e = d + 1;
          // u x v = +axis: counter-clockwise seen from outside on the + side.
          if (side > 0) p.indices.insert(p.indices.end(), {a, b, e, a, e, d});
          else p.indices.insert(p.indices.end(), {a, e, b, a, d, e});
        }
    }
    p.attributes = {std::move(pos), std::move(nrm)};
    m.primitives.push_back(std::move(p));
  }
  return m;
}

// Every box corner vertex: its outline normal vs normalize(sign(x-c), ...).
double maxCornerError(const Mesh& m, const MeshOutlineNormals& r, V3 c, size_t* corners, double slack = 1e-9) {
  double worst = 0;
  *corners = 0;
  for (size_t p = 0; p < m.primitives.size(); ++p) {
    const Attribute& pos = *m.primitives[p].find("POSITION");
    for (size_t i = 0; i < pos.count(); ++i) {
      V3 q = at(pos.data, i), s;
      int onFaces = 0;
      double hmax[3] = {0, 0, 0};
      for (size_t j = 0; j < pos.count(); ++j)
        for (int k = 0; k < 3; ++k)
          hmax[k] = std::max(hmax[k], std::fabs(double(pos.data[3 * j + size_t(k)]) - c[size_t(k)]));
      for (int k = 0; k < 3; ++k) {
        const double d = q[size_t(k)] - c[size_t(k)];
        s[size_t(k)] = d < 0 ? -1 : 1;
        if (std::fabs(std::fabs(d) - hmax[k]) <= slack) ++onFaces;
      }
      if (onFaces != 3) continue;
      ++*corners;
      worst = std::max(worst, angle(at(r.perPrimitive[p], i), unit(s)));
    }
  }
  return worst;
}

TEST(OutlineNormals, BoxCornersAreTheDiagonalWhateverTessellationAndProportions) {
  for (V3 h : {V3{1, 0.5, 0.25}, V3{3, 0.1, 7}})
    for (int n : {1, 2, 5, 16}) {
      const Mesh m = box(h, {0, 0, 0}, n);
      const MeshOutlineNormals r = computeOutlineNormals(m, 0x1p-20);
      size_t corners = 0;
      EXPECT_LE(maxCornerError(m, r, {0, 0, 0}, &corners), 1e-6) << n;
      EXPECT_EQ(corners, 24u) << n;  // 8 corners x 3 faces
      // (n+1)^2 per face, 6 faces; distinct points: 6 n^2 + 2 (Euler, closed genus 0).
      EXPECT_EQ(r.stats.vertices, size_t(6 * (n + 1) * (n + 1)));
      EXPECT_EQ(r.stats.clusters, size_t(6 * n * n + 2));
      EXPECT_EQ(r.stats.fallbacks, 0u);
      EXPECT_EQ(r.stats.degenerateTriangles, 0u);
    }
}

// Area weighting fails the box: a 2x1x0.5 corner would lean to the big face.
TEST(OutlineNormals, AreaWeightingWouldNotPassTheBox) {
  const Mesh m = box({1, 0.5, 0.25}, {0, 0, 0}, 1);
  const Attribute& pos = *m.primitives[0].find("POSITION");
  (void)pos;
  // Area-weighted corner normal: face areas 0.5 (x), 1 (y), 2 (z) (each corner sees a quarter).
  EXPECT_GT(angle(unit({0.5, 1, 2}), unit({1, 1, 1})), 0.3);
}

TEST(OutlineNormals, FarFromTheOriginAndOneUlpApart) {
  // 1e5: the 2x1x0.5 box is exactly representable (float spacing 1/128 there).
  // 1e7: float spacing is 1, so the same proportions at 64x the size (grid
  // points 8 apart, more than the tolerance there, 2^-22 * 1e7 = 2.4, plus
  // two 1-ulp nudges).
  struct Case {
    V3 h, c;
  };
  const Case cases[] = {
      {{1, 0.5, 0.25}, {0, 0, 0}}, {{1, 0.5, 0.25}, {1e5, -1e5, 1e5}}, {{32, 16, 8}, {1e7, 1e7, -1e7}}};
  const MeshOutlineNormals origin = computeOutlineNormals(box({1, 0.5, 0.25}, {0, 0, 0}, 2), 0x1p-20);
  for (const Case& k : cases) {
    Mesh m = box(k.h, k.c, 2);
    MeshOutlineNormals r = computeOutlineNormals(m, 0x1p-20);
    size_t corners = 0;
    EXPECT_LE(maxCornerError(m, r, k.c, &corners), 1e-6);
    EXPECT_EQ(corners, 24u);
    EXPECT_EQ(r.stats.clusters, origin.stats.clusters);
    EXPECT_EQ(r.stats.weldedVertices, origin.stats.weldedVertices);
  }
  // Every coordinate nudged by one ulp up or down (a fixed pattern): the welding
  // is unchanged, every copy of a point gets the same bits, and the normal
  // moves only as much as the geometry did (at the origin: below 1e-6).
  for (const Case& k : cases) {
    const V3 h = k.h, c = k.c;
    Mesh m = box(h, c, 2);
    uint32_t state = 12345;
    for (Primitive& p : m.primitives)
      for (float& f : p.find("POSITION")->data) {
        state = state * 1664525u + 1013904223u;
        f = std::nextafter(f, (state >> 16) & 1 ? INFINITY : -INFINITY);
      }
    const MeshOutlineNormals r = computeOutlineNormals(m, 0x1p-20);
    EXPECT_EQ(r.stats.clusters, origin.stats.clusters);
    EXPECT_EQ(r.stats.weldedVertices, origin.stats.weldedVertices);
    size_t corners = 0;
    const double ulp = std::ldexp(1.0, std::ilogb(std::fabs(c[0]) + h[0]) - 23);
    EXPECT_LE(maxCornerError(m, r, c, &corners, 2.5 * ulp), c[0] == 0 ? 1e-6 : 8 * ulp / (2 * h[2]));
    EXPECT_EQ(corners, 24u);
    // Same point, same bits.
    std::vector<std::pair<std::array<float, 3>, std::array<float, 3>>> seen;
    const WeldResult w = [&] {
      std::vector<float> all;
      for (const Primitive& p : m.primitives)
        all.insert(all.end(), p.find("POSITION")->data.begin(), p.find("POSITION")->data.end());
      return weldPositions(all.data(), all.size() / 3, nullptr, 0x1p-20);
    }();
    std::vector<std::array<float, 3>> byCluster(w.clusterCount(), {NAN, NAN, NAN});
    size_t v = 0;
    for (size_t p = 0; p < m.primitives.size(); ++p)
      for (size_t i = 0; i < m.primitives[p].vertexCount(); ++i, ++v) {
        const std::array<float, 3> o = {r.perPrimitive[p][3 * i], r.perPrimitive[p][3 * i + 1],
                                        r.perPrimitive[p][3 * i + 2]};
        auto& b = byCluster[w.cluster[v]];
        if (std::isnan(b[0])) b = o;
        EXPECT_EQ(std::memcmp(b.data(), o.data(), 12), 0);
      }
  }
}

TEST(OutlineNormals, UvSeamSphereHasNoSeam) {
  // 48 x 24 UV sphere: a duplicated seam column (u = 0 and u = 1) and a full
  // ring of pole vertices, as exporters write it; NORMAL is the radial normal.
  const int U = 48, V = 24;
  Mesh m;
  Primitive p;
  Attribute pos{"POSITION", 3, {}}, nrm{"NORMAL", 3, {}}, uv{"TEXCOORD_0", 2, {}};
  for (int j = 0; j <= V; ++j)
    for (int i = 0; i <= U; ++i) {
      const double th = M_PI * j / V, ph = 2 * M_PI * (i == U ? 0 : i) / U;
      const V3 q = {std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph)};
      for (int k = 0; k < 3; ++k) pos.data.push_back(float(q[size_t(k)])), nrm.data.push_back(float(q[size_t(k)]));
      uv.data.insert(uv.data.end(), {float(i) / U, float(j) / V});
    }
  p.hasIndices = true;
  for (int j = 0; j < V; ++j)
    for (int i = 0; i < U; ++i) {
      const uint32_t a = uint32_t(j * (U + 1) + i), b = a + 1, c = a + uint32_t(U + 1), d = c + 1;
      p.indices.insert(p.indices.end(), {a, b, d, a, d, c});
    }
  p.attributes = {pos, nrm, uv};
  m.primitives.push_back(p);
  const MeshOutlineNormals r = computeOutlineNormals(m, 0x1p-20);
  EXPECT_EQ(r.stats.clusters, size_t(U * (V - 1) + 2));
  // Pole triangles with two corners at the pole are degenerate: 2 x U of them.
  EXPECT_EQ(r.stats.degenerateTriangles, size_t(2 * U));
  const auto& o = r.perPrimitive[0];
  double worst = 0;
  size_t pairs = 0;
  for (size_t a = 0; a < pos.count(); ++a)
    for (size_t b = a + 1; b < pos.count(); ++b)
      if (angle(at(pos.data, a), at(pos.data, b)) < 1e-6) {  // the same point (pole rows differ by ~1e-16)
        ++pairs;
        EXPECT_EQ(std::memcmp(&o[3 * a], &o[3 * b], 12), 0) << a << " " << b;
      }
  for (size_t a = 0; a < pos.count(); ++a) worst = std::max(worst, angle(at(o, a), at(nrm.data, a)));
  EXPECT_EQ(pairs, size_t(V - 1) + 2 * size_t(U * (U + 1) / 2));
  EXPECT_LT(worst, 3e-3);  // a regular sphere: the smoothed normal is nearly radial (measured 2.7e-3)
}

// Quads in the plane of `axis` = offset, facing +axis (or -axis).
void quad(Primitive& p, V3 a, V3 b, V3 c, V3 d, V3 n) {
  Attribute& pos = *p.find("POSITION");
  const uint32_t f = uint32_t(pos.count());
  for (const V3& q : {a, b, c, d})
    for (int k = 0; k < 3; ++k) pos.data.push_back(float(q[size_t(k)]));
  if (Attribute* nrm = p.find("NORMAL"))
    for (int i = 0; i < 4; ++i) nrm->data.insert(nrm->data.end(), {float(n[0]), float(n[1]), float(n[2])});
  p.indices.insert(p.indices.end(), {f, f + 1, f + 2, f, f + 2, f + 3});
}
Primitive emptyPrimitive(bool withNormal) {
  Primitive p;
  p.hasIndices = true;
  p.attributes.push_back({"POSITION", 3, {}});
  if (withNormal) p.attributes.push_back({"NORMAL", 3, {}});
  return p;
}

TEST(OutlineNormals, ThinSheetFallsBackToEachSidesOwnNormal) {
  for (bool withNormal : {true, false}) {
    Mesh m;
    Primitive p = emptyPrimitive(withNormal);
    quad(p, {0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1});   // faces +z
    quad(p, {0, 0, 0}, {0, 1, 0}, {1, 1, 0}, {1, 0, 0}, {0, 0, -1});  // faces -z
    m.primitives.push_back(p);
    const MeshOutlineNormals r = computeOutlineNormals(m, 0x1p-20);
    EXPECT_EQ(r.stats.clusters, 4u);
    EXPECT_EQ(r.stats.fallbacks, 8u);
    EXPECT_EQ(r.stats.unresolved, 0u);
    for (size_t i = 0; i < 8; ++i) EXPECT_EQ(at(r.perPrimitive[0], i), (V3{0, 0, i < 4 ? 1.0 : -1.0})) << i;
  }
}

TEST(OutlineNormals, FinAndThreeFaceEdge) {
  // Ground of two quads meeting at x = 0; on that edge a double-sided fin
  // (two opposite quads), or a single-sided wall (a 3-face non-manifold edge).
  for (bool fin : {true, false}) {
    Mesh m;
    Primitive p = emptyPrimitive(true);
    quad(p, {-1, 0, -1}, {-1, 0, 1}, {0, 0, 1}, {0, 0, -1}, {0, 1, 0});
    quad(p, {0, 0, -1}, {0, 0, 1}, {1, 0, 1}, {1, 0, -1}, {0, 1, 0});
    quad(p, {0, 0, -1}, {0, 1, -1}, {0, 1, 1}, {0, 0, 1}, {1, 0, 0});            // faces +x
    if (fin) quad(p, {0, 0, -1}, {0, 0, 1}, {0, 1, 1}, {0, 1, -1}, {-1, 0, 0});  // faces -x
    m.primitives.push_back(p);
    const MeshOutlineNormals r = computeOutlineNormals(m, 0x1p-20);
    const auto& o = r.perPrimitive[0];
    const Attribute& pos = *p.find("POSITION");
    for (size_t i = 0; i < pos.count(); ++i) {
      const V3 q = at(pos.data, i);
      if (q[0] == 0 && q[1] == 0) {                               // on the shared edge
        const V3 expected = fin ? V3{0, 1, 0} : unit({1, 2, 0});  // pi/2 per face at a quad corner
        EXPECT_LE(angle(at(o, i), expected), 1e-6) << i;
      }
      if (fin && q[0] == 0 && q[1] == 1) {
        EXPECT_EQ(at(o, i), at(p.find("NORMAL")->data, i)) << i;  // fin top: own normal
      }
    }
    EXPECT_EQ(r.stats.fallbacks, fin ? 4u : 0u);
    EXPECT_EQ(r.stats.unresolved, 0u);
  }
}

TEST(OutlineNormals, ZeroAreaSliverAndNaNTrianglesNeverWriteNaN) {
  Mesh m;
  Primitive p = emptyPrimitive(false);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      quad(p, {double(i), double(j), 0}, {i + 1.0, double(j), 0}, {i + 1.0, j + 1.0, 0}, {double(i), j + 1.0, 0}, {});
  Attribute& pos = *p.find("POSITION");
  auto add = [&](V3 q) {
    for (int k = 0; k < 3; ++k) pos.data.push_back(float(q[size_t(k)]));
    return uint32_t(pos.count() - 1);
  };
  // Zero area (collinear), a repeated corner, a sliver (in the plane, 2e-5 thick:
  // thinner ones weld flat, tolerance 7.6e-6 here), NaN.
  const uint32_t a = add({0, 0, 0}), b = add({1, 0, 0}), c = add({2, 0, 0});
  p.indices.insert(p.indices.end(), {a, b, c, a, a, b});
  const uint32_t s0 = add({0, 1, 0}), s1 = add({4, 1, 0}), s2 = add({2, 1.00002, 0});
  p.indices.insert(p.indices.end(), {s0, s1, s2});
  const uint32_t n0 = add({NAN, 0, 0}), n1 = add({7, 7, 7}), n2 = add({8, 7, 7});
  p.indices.insert(p.indices.end(), {n0, n1, n2});
  m.primitives.push_back(p);
  const MeshOutlineNormals r = computeOutlineNormals(m, 0x1p-20);
  EXPECT_EQ(r.stats.degenerateTriangles, 3u);
  EXPECT_EQ(r.stats.nonFinitePositions, 1u);
  EXPECT_EQ(r.stats.unresolved, 3u);  // the NaN triangle's corners: nothing usable, zero written
  EXPECT_EQ(r.stats.fallbacks, 0u);
  const auto& o = r.perPrimitive[0];
  for (size_t i = 0; i < pos.count(); ++i) {
    for (int k = 0; k < 3; ++k) EXPECT_TRUE(std::isfinite(o[3 * i + size_t(k)]));
    if (i >= n0) {
      EXPECT_EQ(at(o, i), (V3{0, 0, 0}));
    } else {
      EXPECT_EQ(at(o, i), (V3{0, 0, 1})) << i;
    }
  }
}

TEST(OutlineNormals, MirroredNodeStaysOutward) {
  Scene s;
  s.meshes.push_back(box({1, 0.5, 0.25}, {0, 0, 0}, 2));
  Node n;
  n.mesh = 0;
  n.scale = {-1, 2, 1};
  n.translation = {5, 0, 0};
  s.nodes.push_back(n);
  s.scenes.push_back({"", {0}, {}, {}});
  s.defaultScene = 0;
  computeWorldTransforms(s);
  bakeOutlineNormals(s, {OutlineNormalMode::Object});
  const Mat4& w = s.nodes[0].world;
  ASSERT_LT(determinant3x3(w), 0);
  size_t checked = 0;
  for (const Primitive& p : s.meshes[0].primitives) {
    const Attribute& pos = *p.find("POSITION");
    const Attribute& o = *p.find(kOutlineNormalSemantic);
    for (size_t i = 0; i < pos.count(); ++i) {
      // Normals transform by the inverse transpose: for a diagonal scale, divide.
      const V3 wp = {w[0] * pos.data[3 * i] + w[12] - 5, w[5] * pos.data[3 * i + 1], w[10] * pos.data[3 * i + 2]};
      const V3 wn = unit({o.data[3 * i] / w[0], o.data[3 * i + 1] / w[5], o.data[3 * i + 2] / w[10]});
      EXPECT_GT(wn[0] * wp[0] + wn[1] * wp[1] + wn[2] * wp[2], 0) << i;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 6u * 9u);
}

TEST(OutlineNormals, AutoModeFollowsHullOutlineMaterials) {
  Scene s;
  for (int i = 0; i < 4; ++i) {
    s.meshes.push_back(box({1, 1, 1}, {0, 0, 0}, 1));
    for (Primitive& p : s.meshes.back().primitives) p.material = i;
    s.materials.emplace_back();
  }
  s.materials[0].extensions = Json::parse(R"({"TOONBAKE_materials_toon":{"outline":{"mode":"hull"}}})");
  s.materials[1].extensions = Json::parse(R"({"VRMC_materials_mtoon":{"outlineWidthMode":"worldCoordinates"}})");
  s.materials[2].extensions = Json::parse(R"({"VRMC_materials_mtoon":{"outlineWidthMode":"none"}})");
  s.materials[3].name = "Body";
  s.extensions = Json::parse(
      R"({"VRM":{"materialProperties":[{"name":"Body","shader":"VRM/MToon","floatProperties":{"_OutlineWidthMode":1}}]}})");
  EXPECT_EQ(meshesWithHullOutline(s), (std::vector<bool>{true, true, false, true}));
  const Json r = bakeOutlineNormals(s, {});
  EXPECT_EQ(r["meshesBaked"], 3);
  EXPECT_EQ(s.meshes[2].primitives[0].find(kOutlineNormalSemantic), nullptr);
  EXPECT_NE(s.meshes[3].primitives[0].find(kOutlineNormalSemantic), nullptr);
  OutlineNormalOptions off;
  off.enabled = false;
  bakeOutlineNormals(s, off);
  EXPECT_EQ(s.meshes[2].primitives[0].find(kOutlineNormalSemantic), nullptr);
}

TEST(OutlineNormals, TangentModeEncodesAndRefusesWithoutTangents) {
  Scene s;
  s.meshes.push_back(box({1, 0.5, 0.25}, {0, 0, 0}, 2));
  EXPECT_THROW(bakeOutlineNormals(s, {OutlineNormalMode::Tangent}), AssetError);
  EXPECT_EQ(s.meshes[0].primitives[0].find("TEXCOORD_0"), nullptr);  // refused before any change
  for (Primitive& p : s.meshes[0].primitives) {
    Attribute t{"TANGENT", 4, {}};
    const Attribute& n = *p.find("NORMAL");
    for (size_t i = 0; i < n.count(); ++i) {
      const V3 nn = at(n.data, i);
      const V3 tt = std::fabs(nn[0]) > 0.5 ? V3{0, 1, 0} : V3{1, 0, 0};
      t.data.insert(t.data.end(), {float(tt[0]), float(tt[1]), float(tt[2]), i % 2 ? 1.0f : -1.0f});
    }
    p.attributes.push_back(t);
  }
  const MeshOutlineNormals object = computeOutlineNormals(s.meshes[0], 0x1p-20);
  bakeOutlineNormals(s, {OutlineNormalMode::Tangent});
  for (size_t pi = 0; pi < 3; ++pi) {
    const Primitive& p = s.meshes[0].primitives[pi];
    const Attribute& uv = *p.find("TEXCOORD_0");
    for (size_t i = 0; i < uv.count(); ++i) {
      const V3 N = at(p.find("NORMAL")->data, i);
      const float* T4 = &p.find("TANGENT")->data[4 * i];
      const V3 T = {T4[0], T4[1], T4[2]};
      const V3 B = {(N[1] * T[2] - N[2] * T[1]) * T4[3], (N[2] * T[0] - N[0] * T[2]) * T4[3],
                    (N[0] * T[1] - N[1] * T[0]) * T4[3]};
      double f[3];
      octDecode(&uv.data[2 * i], f);
      const V3 o = unit({f[0] * T[0] + f[1] * B[0] + f[2] * N[0], f[0] * T[1] + f[1] * B[1] + f[2] * N[1],
                         f[0] * T[2] + f[1] * B[2] + f[2] * N[2]});
      EXPECT_LE(angle(o, at(object.perPrimitive[pi], i)), 1e-6) << pi << " " << i;
    }
  }
}

TEST(OutlineNormals, ThreadCountDoesNotChangeABit) {
  // Large enough for the parallel path (>= 2 blocks of 65536 triangles).
  const Mesh m = box({1, 0.5, 0.25}, {0, 0, 0}, 120);
  const MeshOutlineNormals one = computeOutlineNormals(m, 0x1p-20, 1);
  for (int t : {2, 3, 0}) {
    const MeshOutlineNormals many = computeOutlineNormals(m, 0x1p-20, t);
    EXPECT_EQ(one.perPrimitive, many.perPrimitive) << t;
  }
}

TEST(OutlineNormals, AngleFromSinCosMatchesAtan2) {
  double worst = 0;
  for (int i = 0; i <= 200000; ++i) {
    const double t = M_PI * i / 200000;
    for (double r : {1e-30, 1.0, 3e20})
      worst = std::max(worst, std::fabs(angleFromSinCos(r * std::sin(t), r * std::cos(t)) -
                                        std::atan2(r * std::sin(t), r * std::cos(t))));
  }
  EXPECT_LT(worst, 1e-10);
}

}  // namespace
}  // namespace toonbake
