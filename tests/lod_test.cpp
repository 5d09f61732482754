// Cel LOD (mesh/cel_lod_pass.h, mesh/lod_chain.h): hard cases with exact
// structural facts, and every level's claimed error re-measured here against
// the bound it claims. The bakes go to test-output/lod for LodValidator.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "bake/pipeline.h"
#include "mesh/cel_band_error.h"
#include "mesh/cel_lod_pass.h"
#include "mesh/hausdorff.h"
#include "mesh/hausdorff_bound.h"
#include "mesh/lod_simplify.h"
#include "scene/inspect.h"
#include "scene/loader.h"
#include "scene/sanitizer.h"
#include "scene/scene_ops.h"
#include "scene/writer.h"
#include "tests/test_util.h"

namespace toonbake {
namespace {

constexpr double kTanHalf = 1.0;  // tan(90 deg / 2)
constexpr double kHeight = 1920;

Scene sceneWithMesh(Mesh mesh) {
  Scene s;
  s.meshes.push_back(std::move(mesh));
  Node n;
  n.name = "node";
  n.mesh = 0;
  s.nodes.push_back(n);
  s.scenes.push_back({"", {0}, {}, {}});
  s.defaultScene = 0;
  return s;
}

// (quads x quads) grid of `size` metres in XZ, normals up, UVs.
Mesh gridFloor(int quads, double size) {
  Primitive p;
  Attribute pos{"POSITION", 3, {}}, nrm{"NORMAL", 3, {}}, uv{"TEXCOORD_0", 2, {}};
  for (int j = 0; j <= quads; ++j)
    for (int i = 0; i <= quads; ++i) {
      pos.data.insert(pos.data.end(), {float(size * i / quads - size / 2), 0.0f, float(size * j / quads - size / 2)});
      nrm.data.insert(nrm.data.end(), {0.0f, 1.0f, 0.0f});
      uv.data.insert(uv.data.end(), {float(i) / float(quads), float(j) / float(quads)});
    }
  p.hasIndices = true;
  for (int j = 0; j < quads; ++j)
    for (int i = 0; i < quads; ++i) {
      const uint32_t a = uint32_t(j * (quads + 1) + i), b = a + 1, c = a + uint32_t(quads + 1), d = c + 1;
      p.indices.insert(p.indices.end(), {a, c, b, b, c, d});
    }
  p.attributes = {pos, nrm, uv};
  Mesh m;
  m.name = "floor";
  m.primitives.push_back(p);
  return m;
}

// Latitude-longitude unit sphere; the u = 0 / u = 1 column is duplicated (UV seam).
Mesh uvSphere(int seg, int rings) {
  Primitive p;
  Attribute pos{"POSITION", 3, {}}, nrm{"NORMAL", 3, {}}, uv{"TEXCOORD_0", 2, {}};
  for (int j = 0; j <= rings; ++j)
    for (int i = 0; i <= seg; ++i) {
      const double th = M_PI * j / rings, ph = 2 * M_PI * (i == seg ? 0 : i) / seg;
      const bool pole = j == 0 || j == rings;  // exactly one point (sin(pi) is not 0 in double)
      const float x = pole ? 0.0f : float(std::sin(th) * std::cos(ph)),
                  y = j == 0       ? 1.0f
                      : j == rings ? -1.0f
                                   : float(std::cos(th)),
                  z = pole ? 0.0f : float(std::sin(th) * std::sin(ph));
      pos.data.insert(pos.data.end(), {x, y, z});
      nrm.data.insert(nrm.data.end(), {x, y, z});
      uv.data.insert(uv.data.end(), {float(i) / float(seg), float(j) / float(rings)});
    }
  p.hasIndices = true;
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < seg; ++i) {
      const uint32_t a = uint32_t(j * (seg + 1) + i), b = a + 1, c = a + uint32_t(seg + 1), d = c + 1;
      if (j != 0) p.indices.insert(p.indices.end(), {a, b, c});
      if (j != rings - 1) p.indices.insert(p.indices.end(), {b, d, c});
    }
  p.attributes = {pos, nrm, uv};
  Mesh m;
  m.name = "sphere";
  m.primitives.push_back(p);
  return m;
}

// A root node "sphereK" drawing mesh k, 3k metres along x.
void addNodeInARow(Scene& s, int k) {
  Node n;
  n.name = "sphere" + std::to_string(k);
  n.mesh = k;
  n.translation = {3.0 * k, 0, 0};
  s.nodes.push_back(n);
  s.scenes[0].nodes.push_back(k);
}

CelLodOptions rangeOptions(double nearM, double farM) {
  CelLodOptions o;
  o.viewNear = nearM;
  o.viewFar = farM;
  o.threads = 2;
  return o;
}

const Json& lodOf(const Scene& s, int node) { return s.nodes[size_t(node)].extensions["TOONBAKE_lod"]; }

std::vector<int> levelIds(const Scene& s, int node) {
  std::vector<int> ids;
  const Json& ext = s.nodes[size_t(node)].extensions;
  if (ext.is_object() && ext.contains("MSFT_lod"))
    for (const Json& id : ext["MSFT_lod"]["ids"]) ids.push_back(id.get<int>());
  return ids;
}

// Every vertex of `level` (all attributes) is bit-identical to a vertex of `lod0`.
size_t verticesNotInInput(const Mesh& lod0, const Mesh& level) {
  std::set<std::vector<float>> input;
  auto key = [](const Primitive& p, size_t v) {
    std::vector<float> k;
    for (const Attribute& a : p.attributes)
      k.insert(k.end(), a.data.begin() + ptrdiff_t(v * size_t(a.components)),
               a.data.begin() + ptrdiff_t((v + 1) * size_t(a.components)));
    return k;
  };
  for (const Primitive& p : lod0.primitives)
    for (size_t v = 0; v < p.vertexCount(); ++v) input.insert(key(p, v));
  size_t missing = 0;
  for (const Primitive& p : level.primitives)
    for (size_t v = 0; v < p.vertexCount(); ++v) missing += input.count(key(p, v)) ? 0 : 1;
  return missing;
}

// Our own zero-area test (independent of isZeroAreaTriangle): repeated corner or |u x v| == 0 in double.
size_t zeroAreaTriangles(const Mesh& m) {
  size_t n = 0;
  for (const Primitive& p : m.primitives) {
    const Attribute* pos = p.find("POSITION");
    for (size_t t = 0; t + 2 < p.indices.size(); t += 3) {
      const uint32_t i[3] = {p.indices[t], p.indices[t + 1], p.indices[t + 2]};
      if (i[0] == i[1] || i[1] == i[2] || i[0] == i[2]) {
        ++n;
        continue;
      }
      double u[3], v[3];
      for (int k = 0; k < 3; ++k)
        u[k] = double(pos->data[3 * i[1] + size_t(k)]) - pos->data[3 * i[0] + size_t(k)],
        v[k] = double(pos->data[3 * i[2] + size_t(k)]) - pos->data[3 * i[0] + size_t(k)];
      const double c[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
      if (c[0] == 0 && c[1] == 0 && c[2] == 0) ++n;
    }
  }
  return n;
}

// Re-measures each level of `node` on an uncapped lattice as dense as the
// pass's seed and checks the claim: never below the independent measure, at
// most 1 % plus the lattice gap above it, and at d = switchDistance - radius
// (the nearest point of the bounding sphere) at most 1 px.
void expectClaimsHold(const Scene& s, int node, double metresPerUnit) {
  const Json& lod = lodOf(s, node);
  const double radius = lod["radius"].get<double>() * metresPerUnit;
  const std::vector<int> ids = levelIds(s, node);
  const TriangleSoup lod0 = triangleSoup(s.meshes[size_t(s.nodes[size_t(node)].mesh)]);
  double diag = 0;
  {
    float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
    for (size_t i = 0; i < lod0.positions.size(); ++i)
      lo[i % 3] = std::min(lo[i % 3], lod0.positions[i]), hi[i % 3] = std::max(hi[i % 3], lod0.positions[i]);
    for (int k = 0; k < 3; ++k) diag += double(hi[k] - lo[k]) * double(hi[k] - lo[k]);
    diag = std::sqrt(diag);
  }
  double previous = 0;
  for (size_t k = 0; k < ids.size(); ++k) {
    const Json& level = lod["levels"][k + 1];
    const double sw = level["switchDistance"].get<double>();
    EXPECT_GT(sw, previous) << "level " << k + 1;
    previous = sw;
    const Mesh& mesh = s.meshes[size_t(s.nodes[size_t(ids[k])].mesh)];
    // Uncapped lattice (every triangle, long ones too, at diag / 128): the
    // claim, a certified bound, is never below it.
    const double dense = denseSampledHausdorff(lod0, triangleSoup(mesh), diag / 128, 2).distance * metresPerUnit;
    const double claimed = level["hausdorffError"].get<double>();
    EXPECT_LE(dense, claimed * (1 + 1e-9) + 1e-9) << "level " << k + 1 << " error underestimated";
    EXPECT_LE(claimed, dense * 1.01 + diag * metresPerUnit * (1.0 / 128 + 1e-6)) << "level " << k + 1 << " bound loose";
    const double px = dense * kHeight / (2 * std::max(sw - radius, 1e-9) * kTanHalf);
    EXPECT_LE(px, 1.05) << "level " << k + 1 << " at its switch distance";
    EXPECT_EQ(level["triangles"].get<size_t>(), triangleSoup(mesh).triangleCount());
    EXPECT_EQ(zeroAreaTriangles(mesh), 0u);
    // Band claim (32 directions, default 3 bands): a 2x denser lattice, at the
    // nearest point of the sphere from vertexCelDistance on, stays within 1 px.
    if (!level["vertexCelDistance"].is_null()) {
      const double vcd = level["vertexCelDistance"].get<double>();
      const BandError band = celBandError(mesh, sphereDirections(32), {1.0 / 3, 2.0 / 3}, 8, 1e12);
      const double bandPx = band.displacement * metresPerUnit * kHeight / (2 * std::max(vcd - radius, 1e-9) * kTanHalf);
      EXPECT_LE(bandPx, 1.05) << "level " << k + 1 << " band error at its vertex-cel distance";
    }
  }
}

// Generated scenes go to lod/ (must be validator-clean); baked assets to
// lod_assets/ with an "input<TAB>output" manifest (no errors the input lacks).
void writeForValidator(const Scene& s, const std::string& name, const std::filesystem::path& input = {}) {
  const std::filesystem::path dir = std::filesystem::path(TOONBAKE_TEST_OUT) / (input.empty() ? "lod" : "lod_assets");
  static bool fresh = false;
  if (!fresh) {
    for (const char* d : {"lod", "lod_assets"})
      std::filesystem::remove_all(std::filesystem::path(TOONBAKE_TEST_OUT) / d);
    fresh = true;
  }
  std::filesystem::create_directories(dir);
  writeAsset(s, dir / (name + ".glb"), WriteOptions{});
  if (!input.empty()) {
    FILE* f = std::fopen((dir / "manifest.tsv").c_str(), "a");
    ASSERT_NE(f, nullptr);
    std::fprintf(f, "%s\t%s\n", input.c_str(), (dir / (name + ".glb")).c_str());
    std::fclose(f);
  }
}

std::filesystem::path asset(const std::string& rel) { return test::assetsDir() / rel; }

TEST(CelLod, FlatGridFloorKeepsOnlyItsLockedBorderWithExactVertexCel) {
  Scene s = sceneWithMesh(gridFloor(100, 10));
  const Json report = bakeCelLod(s, rangeOptions(0.3, 50));
  const std::vector<int> ids = levelIds(s, 0);
  // Every coarser aim measures 0 error, so only the coarsest is kept: one level.
  ASSERT_EQ(ids.size(), 1u) << report.dump(1);
  // The first trial already reaches what the simplifier reaches with no error
  // limit (the border polygon). A mesh of 20,000 triangles has that no-limit
  // run only once a trial fails: the second comes back with the same 317
  // triangles, and no third is tried.
  ASSERT_EQ(report["trials"].size(), 2u);
  EXPECT_EQ(report["trials"][1]["triangles"], 317);
  EXPECT_FALSE(report["trials"][1]["kept"].get<bool>());
  const Mesh& level = s.meshes[size_t(s.nodes[size_t(ids[0])].mesh)];
  // Border vertices are locked (no gap to an adjoining tile): all 10,201 - 400
  // interior vertices go, the border stays as one polygon (triangles = vertices - 2)
  // of 319 vertices; the other 81 border points were corners only of triangles
  // along the straight edge, zero-area, hence removed with them (no gap: the
  // edge is still straight and covered).
  EXPECT_EQ(triangleSoup(level).triangleCount(), 317u);
  // The level is an index list over LOD0's own streams (so the file stores
  // them once): it carries all 10,201 vertices and uses 319 of them.
  EXPECT_EQ(level.primitives[0].vertexCount(), 10201u);
  EXPECT_EQ(level.primitives[0].attributes[0].data, s.meshes[0].primitives[0].attributes[0].data);
  const std::set<uint32_t> used(level.primitives[0].indices.begin(), level.primitives[0].indices.end());
  EXPECT_EQ(used.size(), 319u);
  EXPECT_EQ(lodOf(s, 0)["levels"][1]["vertices"], 319);
  const Attribute& pos = *level.primitives[0].find("POSITION");
  for (uint32_t v : used)
    EXPECT_TRUE(std::abs(pos.data[3 * v]) == 5.0f || std::abs(pos.data[3 * v + 2]) == 5.0f) << v;
  EXPECT_EQ(zeroAreaTriangles(level), 0u);
  const Json& l1 = lodOf(s, 0)["levels"][1];
  EXPECT_LT(l1["hausdorffError"].get<double>(), 1e-6);
  // Flat: per-vertex N·L equals per-pixel N·L everywhere (directional light),
  // so the level is vertex-cel from its own switch distance, with 0 band error.
  EXPECT_EQ(l1["shading"], "vertex");
  EXPECT_DOUBLE_EQ(l1["vertexCelDistance"].get<double>(), l1["switchDistance"].get<double>());
  EXPECT_EQ(l1["bandErrorPx"].get<double>(), 0.0);
  // Switch distance = 0 px error + radius of the 10 x 10 m floor (sqrt(50)):
  // the certified bound finds 3e-7 m, the float rounding of positions 5 m
  // out, which moves the switch by 0.3 mm.
  EXPECT_NEAR(l1["switchDistance"].get<double>(), std::sqrt(50.0), 1e-3);
  EXPECT_EQ(verticesNotInInput(s.meshes[0], level), 0u);
  writeForValidator(s, "floor");
}

TEST(CelLod, TwoTriangleQuadGetsNoChain) {
  Scene s = sceneWithMesh(gridFloor(1, 2));
  const Json report = bakeCelLod(s, rangeOptions(0.3, 50));
  EXPECT_EQ(s.nodes.size(), 1u);
  EXPECT_EQ(s.meshes.size(), 1u);
  EXPECT_TRUE(s.nodes[0].extensions.is_null());
  ASSERT_EQ(report["skipped"].size(), 1u);
  // Its four border vertices are locked: with no error limit the simplifier
  // still keeps both triangles, so no level is tried at all.
  EXPECT_EQ(report["skipped"][0]["reason"],
            "the simplifier cannot remove a fifth of the triangles: 2 of 2 are left with no error limit");
  EXPECT_EQ(report["trials"].size(), 0u);
}

TEST(CelLod, UvSeamSphereKeepsItsSeamClosedAndMeetsItsClaims) {
  Scene s = sceneWithMesh(uvSphere(96, 48));
  bakeCelLod(s, rangeOptions(0.3, 30));
  const std::vector<int> ids = levelIds(s, 0);
  ASSERT_GE(ids.size(), 2u);
  expectClaimsHold(s, 0, 1.0);
  for (int id : ids) {
    const Mesh& level = s.meshes[size_t(s.nodes[size_t(id)].mesh)];
    EXPECT_EQ(verticesNotInInput(s.meshes[0], level), 0u);
    // No tearing at the seam: welded by position, every edge has exactly two triangles.
    const Primitive& p = level.primitives[0];
    const Attribute& pos = *p.find("POSITION");
    std::map<std::array<float, 3>, uint32_t> weld;
    std::vector<uint32_t> w(p.vertexCount());
    for (size_t v = 0; v < w.size(); ++v)
      w[v] = weld.try_emplace({pos.data[3 * v], pos.data[3 * v + 1], pos.data[3 * v + 2]}, uint32_t(weld.size()))
                 .first->second;
    std::map<std::pair<uint32_t, uint32_t>, int> edges;
    for (size_t t = 0; t < p.indices.size(); t += 3)
      for (int e = 0; e < 3; ++e) {
        uint32_t a = w[p.indices[t + size_t(e)]], b = w[p.indices[t + size_t(e + 1) % 3]];
        edges[{std::min(a, b), std::max(a, b)}]++;
      }
    size_t open = 0;
    for (const auto& [edge, n] : edges) open += n != 2;
    EXPECT_EQ(open, 0u) << "level node " << id;
    // The seam survives: vertices at u = 0 and u = 1 both remain.
    const Attribute& uv = *p.find("TEXCOORD_0");
    bool u0 = false, u1 = false;
    for (size_t v = 0; v < p.vertexCount(); ++v) u0 |= uv.data[2 * v] == 0.0f, u1 |= uv.data[2 * v] == 1.0f;
    EXPECT_TRUE(u0 && u1);
  }
  writeForValidator(s, "sphere");
}

TEST(CelLod, DegenerateInputTrianglesNeverReachALevel) {
  Mesh m = uvSphere(64, 32);
  Primitive& p = m.primitives[0];
  const size_t real = p.indices.size() / 3;
  // Repeated corners, and collinear corners along one meridian (same longitude column).
  for (uint32_t i = 0; i < 40; ++i) p.indices.insert(p.indices.end(), {i + 70, i + 70, i + 71});
  for (uint32_t j = 1; j + 2 < 32; ++j) p.indices.insert(p.indices.end(), {j * 65, j * 65, j * 65});
  Scene s = sceneWithMesh(m);
  EXPECT_EQ(zeroAreaTriangles(s.meshes[0]), p.indices.size() / 3 - real);
  bakeCelLod(s, rangeOptions(0.3, 30));
  const std::vector<int> ids = levelIds(s, 0);
  ASSERT_GE(ids.size(), 1u);
  expectClaimsHold(s, 0, 1.0);  // includes: no zero-area triangle in any level
}

TEST(CelLod, InstancedNodeLevelsCopyInstancesAndCoverThem) {
  Scene s = sceneWithMesh(uvSphere(96, 48));
  Attribute t{"TRANSLATION", 3, {0, 0, 0, 10, 0, 0, -10, 0, 0}};
  s.nodes[0].instanceAttributes = {t};
  bakeCelLod(s, rangeOptions(0.3, 80));
  const std::vector<int> ids = levelIds(s, 0);
  ASSERT_GE(ids.size(), 1u);
  const Json& lod = lodOf(s, 0);
  // Bounds of all three spheres: x in [-11, 11], y/z in [-1, 1]: centre 0, radius sqrt(121 + 1 + 1).
  EXPECT_NEAR(lod["radius"].get<double>(), std::sqrt(123.0), 1e-5);
  EXPECT_NEAR(lod["center"][0].get<double>(), 0.0, 1e-6);
  for (int id : ids) {
    ASSERT_EQ(s.nodes[size_t(id)].instanceAttributes.size(), 1u);
    EXPECT_EQ(s.nodes[size_t(id)].instanceAttributes[0].data, t.data);
  }
  expectClaimsHold(s, 0, 1.0);
  writeForValidator(s, "instanced");
}

// A directional light shining straight down (node rotated -90 deg about X:
// its -Z becomes -Y), never animated: band error for that light only, and
// with celNdotl the vertex-cel levels carry N·L = NORMAL.y.
Scene keyLitSphere() {
  Scene s = sceneWithMesh(uvSphere(96, 48));
  Light sun;
  s.lights.push_back(sun);
  Node light;
  light.light = 0;
  light.rotation = {-std::sqrt(0.5), 0, 0, std::sqrt(0.5)};
  s.nodes.push_back(light);
  s.scenes[0].nodes.push_back(1);
  return s;
}

TEST(CelLod, StaticKeyLightBakesCelNdotlOnVertexCelLevelsOnly) {
  Scene s = keyLitSphere();
  CelLodOptions o = rangeOptions(0.3, 60);
  o.celNdotl = true;
  const Json report = bakeCelLod(s, o);
  EXPECT_EQ(report["staticKeyLight"], 1);
  ASSERT_EQ(report["chains"].size(), 1u) << report.dump(1);
  EXPECT_EQ(report["chains"][0]["bandLights"], "static key light");
  EXPECT_EQ(s.meshes[0].primitives[0].find("_CEL_NDOTL"), nullptr);  // LOD0 untouched
  const std::vector<int> ids = levelIds(s, 0);
  size_t baked = 0;
  for (size_t k = 0; k < ids.size(); ++k) {
    const Json& level = lodOf(s, 0)["levels"][k + 1];
    const Primitive& p = s.meshes[size_t(s.nodes[size_t(ids[k])].mesh)].primitives[0];
    const Attribute* ndotl = p.find("_CEL_NDOTL");
    if (level["vertexCelDistance"].is_null()) {
      EXPECT_EQ(ndotl, nullptr) << "level " << k + 1;
      continue;
    }
    ASSERT_NE(ndotl, nullptr) << "level " << k + 1;
    ++baked;
    const Attribute& n = *p.find("NORMAL");
    for (size_t v = 0; v < p.vertexCount(); ++v) {
      const double len =
          std::sqrt(double(n.data[3 * v]) * n.data[3 * v] + double(n.data[3 * v + 1]) * n.data[3 * v + 1] +
                    double(n.data[3 * v + 2]) * n.data[3 * v + 2]);
      EXPECT_NEAR(ndotl->data[v], n.data[3 * v + 1] / len, 1e-6);
    }
    EXPECT_LT(report["chains"][0]["levels"][k + 1]["celNdotl"]["maxAbsNdotlError"].get<double>(), 1e-6);
  }
  EXPECT_GE(baked, 1u) << report.dump(1);
  writeForValidator(s, "keylight");

  // The same light animated: no static key light, 32 directions, no attribute.
  Scene moving = keyLitSphere();
  Animation a;
  AnimationSampler sampler;
  sampler.input = {0, 1};
  sampler.output = {"", 4, {0, 0, 0, 1, 0, 0.1f, 0, 0.995f}};
  a.samplers.push_back(sampler);
  AnimationChannel c;
  c.sampler = 0;
  c.node = 1;
  c.path = "rotation";
  a.channels.push_back(c);
  moving.animations.push_back(a);
  const Json r2 = bakeCelLod(moving, o);
  EXPECT_TRUE(r2["staticKeyLight"].is_null());
  EXPECT_EQ(r2["chains"][0]["bandLights"], "32 directions");
  for (const Mesh& m : moving.meshes) EXPECT_EQ(m.primitives[0].find("_CEL_NDOTL"), nullptr);
}

TEST(CelLod, MorphTargetMeshesAreLeftWithoutAChain) {
  Mesh m = uvSphere(64, 32);
  MorphTarget target;
  target.attributes.push_back({"POSITION", 3, std::vector<float>(m.primitives[0].vertexCount() * 3, 0.01f)});
  m.primitives[0].targets.push_back(target);
  m.weights = {0.5f};
  Scene s = sceneWithMesh(m);
  const Json report = bakeCelLod(s, rangeOptions(0.3, 30));
  EXPECT_TRUE(levelIds(s, 0).empty());
  ASSERT_EQ(report["skipped"].size(), 1u);
  EXPECT_EQ(report["skipped"][0]["reason"],
            "morph targets (levels would need the same simplification of every target)");
}

// Chains of several meshes are built in parallel (one mesh per thread,
// largest first) and applied in mesh order: the same bytes for any thread
// count, and the same chains as building them one by one.
TEST(CelLod, ChainsOfManyMeshesAreTheSameForAnyThreadCount) {
  auto build = [](int threads) {
    Scene s = sceneWithMesh(uvSphere(96, 48));
    for (int k = 1; k < 6; ++k) {
      s.meshes.push_back(uvSphere(24 + 12 * k, 12 + 6 * k));
      addNodeInARow(s, k);
    }
    CelLodOptions o = rangeOptions(0.3, 30);
    o.threads = threads;
    const Json report = bakeCelLod(s, o);
    const std::filesystem::path out = test::freshDir("lod_parallel_" + std::to_string(threads)) / "out.glb";
    writeAsset(s, out, WriteOptions{});
    std::string skipped;
    for (const Json& k : report["skipped"])
      skipped += std::to_string(k["mesh"].get<int>()) + ": " + k["reason"].get<std::string>() + ";";
    return std::make_tuple(test::readBytes(out), report["totals"]["chains"].get<int>(), skipped);
  };
  const auto one = build(1), two = build(2), four = build(4);
  // The coarsest sphere (36 x 18) has no level worth switching to within 30 m.
  EXPECT_EQ(std::get<1>(one), 5);
  EXPECT_EQ(std::get<2>(one), "1: no level below the error threshold within the view range;");
  EXPECT_EQ(std::get<0>(one), std::get<0>(two));
  EXPECT_EQ(std::get<0>(one), std::get<0>(four));
}

// Two meshes of the same geometry (as batching leaves copies of one part in
// many clusters) with different materials, and a third that differs in one
// vertex bit: the copy gets the first mesh's chain without building it, and
// its levels keep its own material; the third carries it as a similar copy.
TEST(CelLod, MeshesOfEqualGeometryShareOneChainAndKeepTheirMaterials) {
  Scene s = sceneWithMesh(uvSphere(96, 48));
  s.materials.resize(3);
  s.meshes[0].primitives[0].material = 0;
  Mesh copy = s.meshes[0], nudged = s.meshes[0];
  copy.name = "copy";
  copy.primitives[0].material = 1;
  nudged.name = "nudged";
  nudged.primitives[0].material = 2;
  float& x = nudged.primitives[0].attributes[0].data[3 * 100];
  x = std::nextafter(x, 2.0f);
  s.meshes.push_back(copy);
  s.meshes.push_back(nudged);
  for (int k = 1; k < 3; ++k) addNodeInARow(s, k);
  const Json report = bakeCelLod(s, rangeOptions(0.3, 30));
  EXPECT_EQ(report["totals"]["chains"].get<int>(), 3);
  EXPECT_EQ(report["totals"]["meshesWithACopiedChain"].get<int>(), 1);
  // The one a single ulp apart is not the same chain input, but a similar
  // copy (scale 1, deviation one ulp): it carries the chain (since
  // 2026-12-25; it built its own before).
  EXPECT_EQ(report["totals"]["meshesWithACarriedChain"].get<int>(), 1);
  std::map<int, int> trialsOf;
  for (const Json& t : report["trials"]) ++trialsOf[t["mesh"].get<int>()];
  EXPECT_GT(trialsOf[0], 0);
  EXPECT_EQ(trialsOf.count(1), 0u);  // nothing tried for the copy
  EXPECT_EQ(trialsOf.count(2), 0u);
  for (const Json& c : report["chains"]) {
    const int mesh = c["mesh"].get<int>();
    EXPECT_EQ(c["chainOfMesh"], mesh == 0 ? Json(nullptr) : Json(0)) << mesh;
    EXPECT_EQ(c["similarCopy"].is_null(), mesh != 2) << mesh;
  }
  const std::vector<int> first = levelIds(s, 0), second = levelIds(s, 1);
  ASSERT_FALSE(first.empty());
  ASSERT_EQ(first.size(), second.size());
  for (size_t i = 0; i < first.size(); ++i) {
    const Mesh& a = s.meshes[size_t(s.nodes[size_t(first[i])].mesh)];
    const Mesh& b = s.meshes[size_t(s.nodes[size_t(second[i])].mesh)];
    EXPECT_EQ(a.primitives[0].indices, b.primitives[0].indices);
    EXPECT_EQ(a.primitives[0].material, 0);
    EXPECT_EQ(b.primitives[0].material, 1);
    EXPECT_EQ(b.name, "copy_LOD" + std::to_string(i + 1));
    EXPECT_EQ(lodOf(s, 0)["levels"][i + 1]["hausdorffError"], lodOf(s, 1)["levels"][i + 1]["hausdorffError"]);
  }
}

// v turned 30 degrees about (1, 2, 3): the similar copies' rotation.
glm::dvec3 turn(glm::dvec3 v) {
  const double angle = 30 * M_PI / 180;
  const glm::dvec3 axis = glm::normalize(glm::dvec3(1, 2, 3));
  return v * std::cos(angle) + glm::cross(axis, v) * std::sin(angle) + axis * glm::dot(axis, v) * (1 - std::cos(angle));
}

// A sphere turned 30 degrees, scaled by 1.3 and moved (as batching bakes a
// copy's node transform into its vertices) carries the first one's chain:
// the same index lists, errors 1.3 times the original's (plus twice the
// float rounding), at or above the bound measured on the copy itself. A
// mirrored copy and one with a vertex moved by 1 mm build their own.
TEST(CelLod, ASimilarCopyCarriesTheChainOfTheMeshItCopies) {
  Scene s = sceneWithMesh(uvSphere(96, 48));
  const double scale = 1.3;
  const glm::dvec3 move(5, -2, 1);
  Mesh similar = s.meshes[0], mirrored = s.meshes[0], nudged = s.meshes[0];
  for (Attribute& a : similar.primitives[0].attributes)
    for (size_t v = 0; a.components == 3 && v < a.count(); ++v) {
      const glm::dvec3 x(a.data[3 * v], a.data[3 * v + 1], a.data[3 * v + 2]);
      const glm::dvec3 y = a.semantic == "POSITION" ? scale * turn(x) + move : turn(x);
      for (int k = 0; k < 3; ++k) a.data[3 * v + size_t(k)] = float(y[k]);
    }
  for (Attribute& a : mirrored.primitives[0].attributes)
    for (size_t v = 0; a.components == 3 && v < a.count(); ++v) a.data[3 * v] = -a.data[3 * v];
  nudged.primitives[0].attributes[0].data[3 * 100 + 1] += 0.001f;
  for (Mesh* m : {&similar, &mirrored, &nudged}) s.meshes.push_back(*m);
  for (int k = 1; k < 4; ++k) addNodeInARow(s, k);
  const Json report = bakeCelLod(s, rangeOptions(0.3, 30));
  EXPECT_EQ(report["totals"]["chains"].get<int>(), 4);
  EXPECT_EQ(report["totals"]["meshesWithACarriedChain"].get<int>(), 1);
  std::map<int, int> trialsOf;
  for (const Json& t : report["trials"]) ++trialsOf[t["mesh"].get<int>()];
  EXPECT_EQ(trialsOf.count(1), 0u);  // nothing tried for the similar copy
  EXPECT_GT(trialsOf[2], 0);
  EXPECT_GT(trialsOf[3], 0);
  for (const Json& c : report["chains"]) {
    const int mesh = c["mesh"].get<int>();
    EXPECT_EQ(c["chainOfMesh"], mesh == 1 ? Json(0) : Json(nullptr)) << mesh;
    if (mesh != 1) {
      EXPECT_TRUE(c["similarCopy"].is_null()) << mesh;
      continue;
    }
    EXPECT_NEAR(c["similarCopy"]["scale"].get<double>(), scale, 1e-6);
    EXPECT_LT(c["similarCopy"]["deviation"].get<double>(), 1e-6);
  }
  const std::vector<int> first = levelIds(s, 0), second = levelIds(s, 1);
  ASSERT_FALSE(first.empty());
  ASSERT_EQ(first.size(), second.size());
  const TriangleSoup copyLod0 = triangleSoup(s.meshes[1]);
  for (size_t i = 0; i < first.size(); ++i) {
    const Mesh& a = s.meshes[size_t(s.nodes[size_t(first[i])].mesh)];
    const Mesh& b = s.meshes[size_t(s.nodes[size_t(second[i])].mesh)];
    EXPECT_EQ(a.primitives[0].indices, b.primitives[0].indices);
    const double original = lodOf(s, 0)["levels"][i + 1]["hausdorffError"].get<double>();
    const double carried = lodOf(s, 1)["levels"][i + 1]["hausdorffError"].get<double>();
    EXPECT_NEAR(carried, scale * original, 1e-6);
    // Measured on the copy itself: the carried error is a bound (at or
    // above the measured lower end) and as tight (within 1 % of its upper).
    const HausdorffBound measured = hausdorffBound(copyLod0, triangleSoup(b), 0.01, 1);
    EXPECT_GE(carried, measured.lower);
    EXPECT_LE(carried, measured.upper * 1.01);
  }
}

// A mesh holding the sphere turned, scaled by 1.3 and moved, after a small
// sphere of its own (a cluster drawing another cluster's parts and one
// more): it carries the first chain to that part and simplifies only the
// small sphere. Each level's error is the larger of the two parts', at or
// above the bound measured on the whole mesh and within 2 % of it.
TEST(CelLod, AMeshHoldingASimilarCopyCarriesTheChainToThatPart) {
  Scene s = sceneWithMesh(uvSphere(96, 48));
  const double scale = 1.3;
  const glm::dvec3 move(5, -2, 1);
  Mesh holder = uvSphere(32, 16);
  Primitive& p = holder.primitives[0];
  for (size_t v = 0; v < p.attributes[0].count(); ++v) {
    p.attributes[0].data[3 * v] = 0.4f * p.attributes[0].data[3 * v] - 3.0f;
    p.attributes[0].data[3 * v + 1] *= 0.4f, p.attributes[0].data[3 * v + 2] *= 0.4f;
  }
  const size_t extraTriangles = p.indices.size() / 3;
  const Primitive& sphere = s.meshes[0].primitives[0];
  const uint32_t base = uint32_t(p.attributes[0].count());
  for (size_t k = 0; k < p.attributes.size(); ++k) {
    const Attribute& a = sphere.attributes[k];
    for (size_t v = 0; v < a.count(); ++v) {
      if (a.components != 3) {
        p.attributes[k].data.insert(p.attributes[k].data.end(), a.data.begin() + ptrdiff_t(2 * v),
                                    a.data.begin() + ptrdiff_t(2 * v + 2));
        continue;
      }
      const glm::dvec3 x(a.data[3 * v], a.data[3 * v + 1], a.data[3 * v + 2]);
      const glm::dvec3 y = a.semantic == "POSITION" ? scale * turn(x) + move : turn(x);
      p.attributes[k].data.insert(p.attributes[k].data.end(), {float(y.x), float(y.y), float(y.z)});
    }
  }
  for (uint32_t i : sphere.indices) p.indices.push_back(base + i);
  s.meshes.push_back(holder);
  addNodeInARow(s, 1);
  const Json report = bakeCelLod(s, rangeOptions(0.3, 30));
  EXPECT_EQ(report["totals"]["chains"].get<int>(), 2);
  EXPECT_EQ(report["totals"]["meshesWithACarriedPart"].get<int>(), 1);
  EXPECT_EQ(report["totals"]["meshesWithACarriedChain"].get<int>(), 0);
  for (const Json& c : report["chains"]) {
    if (c["mesh"].get<int>() != 1) continue;
    EXPECT_EQ(c["chainOfMesh"], Json(0));
    EXPECT_NEAR(c["similarCopy"]["scale"].get<double>(), scale, 1e-6);
    EXPECT_EQ(c["similarCopy"]["extraTriangles"].get<size_t>(), extraTriangles);
  }
  size_t trials = 0;
  for (const Json& t : report["trials"])
    if (t["mesh"].get<int>() == 1) ++trials;
  EXPECT_GT(trials, 0u);
  const std::vector<int> ids = levelIds(s, 1);
  ASSERT_FALSE(ids.empty());
  const TriangleSoup lod0 = triangleSoup(s.meshes[1]);
  for (size_t i = 0; i < ids.size(); ++i) {
    const Mesh& level = s.meshes[size_t(s.nodes[size_t(ids[i])].mesh)];
    EXPECT_LT(triangleCount(level), triangleCount(s.meshes[1]));
    const double reported = lodOf(s, 1)["levels"][i + 1]["hausdorffError"].get<double>();
    const HausdorffBound measured = hausdorffBound(lod0, triangleSoup(level), 0.01, 1);
    EXPECT_GE(reported, measured.lower) << i;
    EXPECT_LE(reported, measured.upper * 1.02) << i;
  }
}

TEST(CelLod, FileRoundTripInspectCountsOnlyLod0AndThreadsDoNotMatter) {
  const std::filesystem::path dir = test::freshDir("lod_roundtrip");
  std::vector<std::vector<uint8_t>> bytes;
  for (int threads : {1, 2}) {
    Scene s = sceneWithMesh(uvSphere(96, 48));
    const InspectFigures before = inspectScene(s);
    CelLodOptions o = rangeOptions(0.3, 30);
    o.threads = threads;
    bakeCelLod(s, o);
    const std::filesystem::path out = dir / ("t" + std::to_string(threads) + ".glb");
    writeAsset(s, out, WriteOptions{});
    bytes.push_back(test::readBytes(out));
    const Scene back = loadAsset(out);
    const InspectFigures after = inspectScene(back);
    EXPECT_EQ(after.triangles, before.triangles);
    EXPECT_EQ(after.drawCalls, before.drawCalls);
    const std::vector<int> ids = levelIds(back, 0);
    ASSERT_GE(ids.size(), 2u);
    EXPECT_EQ(back.scenes[0].nodes, std::vector<int>{0});
    for (int id : ids) {
      EXPECT_EQ(back.nodes[size_t(id)].parent, -1);
      EXPECT_TRUE(back.nodes[size_t(id)].children.empty());
    }
    EXPECT_EQ(back.nodes[0].extras["MSFT_screencoverage"].size(), ids.size() + 1);
    EXPECT_EQ(back.nodes[0].extras["MSFT_screencoverage"].back().get<double>(), 0.0);
    EXPECT_NE(std::find(back.extensionsUsed.begin(), back.extensionsUsed.end(), "MSFT_lod"), back.extensionsUsed.end());
  }
  EXPECT_EQ(bytes[0], bytes[1]);
}

TEST(CelLod, SkinnedCharactersKeepSkinAndNeverBlendWeights) {
  if (test::assetsDir().empty()) GTEST_SKIP() << "../shared/assets not found";
  for (const char* rel :
       {"google-draco/testdata/CesiumMan/glTF/CesiumMan.gltf", "google-draco/testdata/Fox/glTF/Fox.gltf"}) {
    SCOPED_TRACE(rel);
    Scene s = loadAsset(asset(rel));
    const size_t meshes = s.meshes.size();
    const Json report = bakeCelLod(s, rangeOptions(0.3, 30));
    size_t chains = 0;
    for (size_t n = 0; n < s.nodes.size(); ++n) {
      const std::vector<int> ids = levelIds(s, int(n));
      if (ids.empty()) continue;
      ++chains;
      for (int id : ids) {
        const Node& level = s.nodes[size_t(id)];
        EXPECT_EQ(level.skin, s.nodes[n].skin);
        EXPECT_GE(level.skin, 0);
        // Every level vertex (POSITION, NORMAL, UV, JOINTS_0, WEIGHTS_0) is an input vertex.
        EXPECT_EQ(verticesNotInInput(s.meshes[size_t(s.nodes[n].mesh)], s.meshes[size_t(level.mesh)]), 0u);
        EXPECT_EQ(zeroAreaTriangles(s.meshes[size_t(level.mesh)]), 0u);
      }
    }
    if (std::string(rel).find("CesiumMan") != std::string::npos) {
      EXPECT_EQ(chains, 1u) << report.dump(1);
    } else {
      // The Fox is 576 triangles: no simplification keeps <= 80 % of them within the error
      // a pixel allows before 30 m, so it gets no chain and says why.
      EXPECT_EQ(chains, 0u) << report.dump(1);
      EXPECT_EQ(s.meshes.size(), meshes);
    }
    writeForValidator(s, std::filesystem::path(rel).stem().string(), asset(rel));
  }
}

TEST(CelLod, HardEdgesOf2CylinderEngineSurvive) {
  if (test::assetsDir().empty()) GTEST_SKIP() << "../shared/assets not found";
  Scene s = loadAsset(asset("assimp/test/models/glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb"));
  const Json report = bakeCelLod(s, rangeOptions(0.3, 500));
  size_t chains = 0;
  for (size_t n = 0; n < s.nodes.size(); ++n) {
    const std::vector<int> ids = levelIds(s, int(n));
    if (ids.empty()) continue;
    ++chains;
    for (int id : ids)
      EXPECT_EQ(verticesNotInInput(s.meshes[size_t(s.nodes[n].mesh)], s.meshes[size_t(s.nodes[size_t(id)].mesh)]), 0u);
    // Every chain natively; under a sanitizer (which checks memory and
    // threads, not the figures, at 5-10x the time) the first six.
    if (!kUnderSanitizer || chains <= 6)
      expectClaimsHold(s, int(n), std::cbrt(std::abs(determinant3x3(s.nodes[n].world))));
  }
  EXPECT_GT(chains, 10u) << report.dump(1);
  writeForValidator(s, "2CylinderEngine",
                    asset("assimp/test/models/glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb"));
}

TEST(CelLod, DenseGameMapZdm2) {
  if (test::assetsDir().empty()) GTEST_SKIP() << "../shared/assets not found";
  Scene s = loadAsset(asset("godot-demo-projects/3d/global_illumination/zdm2.glb"));
  const Json report = bakeCelLod(s, rangeOptions(0.3, 1000));
  // 58,772 triangles of mostly flat, already minimal architecture in many
  // UV islands with open borders (locked; seams collapse only along
  // themselves): the first trial keeps 49,184 (83.7 %), and even with no
  // error limit meshoptimizer keeps 47,506 (80.8 %), more than the 80 % a
  // level may have, so no further level is tried (until 2026-12-22 two more
  // were, keeping 83.3 % and 82 % at aims up to 0.21 m), no chain, and it
  // says so.
  size_t chains = 0;
  for (size_t n = 0; n < s.nodes.size(); ++n) chains += !levelIds(s, int(n)).empty();
  EXPECT_EQ(chains, 0u) << report.dump(1);
  ASSERT_EQ(report["skipped"].size(), 1u);
  EXPECT_EQ(report["skipped"][0]["reason"],
            "the simplifier cannot remove a fifth of the triangles: 47506 of 58772 are left with no error limit");
  ASSERT_EQ(report["trials"].size(), 1u);
  EXPECT_EQ(report["trials"][0]["triangles"], 49184);
  EXPECT_FALSE(report["trials"][0]["kept"].get<bool>());
  writeForValidator(s, "zdm2", asset("godot-demo-projects/3d/global_illumination/zdm2.glb"));
}

TEST(CelLod, DefaultViewRangeFromSceneBounds) {
  // A 10 x 10 m floor: far = sqrt(10^2 + 10^2 + 1.6^2).
  Scene s = sceneWithMesh(gridFloor(4, 10));
  computeWorldTransforms(s);
  const ViewRange r = defaultViewRange(s);
  EXPECT_DOUBLE_EQ(r.nearMetres, 0.3);
  EXPECT_NEAR(r.farMetres, std::sqrt(200 + 1.6 * 1.6), 1e-9);
  double n = 0, f = 0;
  EXPECT_TRUE(parseViewRange("0.5,120", n, f));
  EXPECT_EQ(n, 0.5);
  EXPECT_EQ(f, 120);
  EXPECT_FALSE(parseViewRange("5,1", n, f));
  EXPECT_FALSE(parseViewRange("1;5", n, f));
  EXPECT_FALSE(parseViewRange("-1,5", n, f));
  EXPECT_FALSE(parseViewRange("1,inf", n, f));
}

TEST(CelLod, CliNoLodAndBadViewRange) {
  if (test::assetsDir().empty()) GTEST_SKIP() << "../shared/assets not found";
  const std::filesystem::path dir = test::freshDir("lod_cli");
  const std::string in = asset("google-draco/testdata/CesiumMan/glTF/CesiumMan.gltf").string();
  std::string out;
  EXPECT_EQ(test::runCommand(std::string(TOONBAKE_CLI) + " bake '" + in + "' -o '" + (dir / "a.glb").string() +
                                 "' -q --view-range 0.3,30 --lod-report '" + (dir / "t.csv").string() + "'",
                             &out),
            0)
      << out;
  size_t withLod = 0;
  for (const Node& n : loadAsset(dir / "a.glb").nodes)
    withLod += n.extensions.is_object() && n.extensions.contains("MSFT_lod");
  EXPECT_EQ(withLod, 1u);
  const std::vector<uint8_t> csv = test::readBytes(dir / "t.csv");
  EXPECT_EQ(std::string(csv.begin(), csv.begin() + 31), "mesh,meshName,simplifier,level,");
  EXPECT_EQ(
      test::runCommand(
          std::string(TOONBAKE_CLI) + " bake '" + in + "' -o '" + (dir / "b.glb").string() + "' -q --no-lod", &out),
      0)
      << out;
  for (const Node& n : loadAsset(dir / "b.glb").nodes)
    EXPECT_FALSE(n.extensions.is_object() && n.extensions.contains("MSFT_lod"));
  EXPECT_EQ(test::runCommand(std::string(TOONBAKE_CLI) + " bake '" + in + "' -o '" + (dir / "c.glb").string() +
                                 "' -q --view-range 9,3",
                             &out),
            2);
  EXPECT_NE(out.find("--view-range"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir / "c.glb"));
}

}  // namespace
}  // namespace toonbake
