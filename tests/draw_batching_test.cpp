// The batching pass (bake/batching/draw_batching.h) on the VR level fixture and on
// small hand-built scenes. The central check is geometric: the world-space
// triangles the scene draws (positions, normals, winding) are the same before
// and after batching, whatever was instanced or merged, so a wrong transform,
// a lost mirror flip or a dropped primitive fails it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "bake/batching/draw_batching.h"
#include "bake/batching/frame_cost.h"
#include "bake/batching/static_objects.h"
#include "bake/pipeline.h"
#include "fixtures/vr_level.h"
#include "material/image_codec.h"
#include "material/toon_materials.h"
#include "scene/inspect.h"
#include "scene/loader.h"
#include "scene/scene_ops.h"
#include "scene/writer.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;
using namespace toonbake;

namespace {

struct WorldVertex {
  std::array<double, 3> p, n;
  std::array<float, 2> uv;
};
struct WorldTriangle {
  std::array<WorldVertex, 3> v;
  // What the toon shader sees at the first vertex: base colour x COLOR_0,
  // shade colour x COLOR_0, rim colour x strength and power (from the rim
  // half of a family's palette when the material says so), and the rest of the
  // material's toon extension.
  std::array<float, 11> color;
  std::string shading;
};

std::array<float, 4> toonRim(const Json& toon) {
  if (!toon.contains("rim")) return {0, 0, 0, 0};  // not a toon material
  const Json& rim = toon["rim"];
  const float strength = rim["strength"].get<float>();
  return {rim["color"][0].get<float>() * strength, rim["color"][1].get<float>() * strength,
          rim["color"][2].get<float>() * strength, rim["power"].get<float>()};
}

// palette: the material is a family's, whose base and shade textures are its
// palette (compared as colours instead).
std::string shadingIdentity(const Json& toon, bool palette) {
  if (!toon.contains("rim")) return "";
  Json j = toon;
  for (const char* k : {"key", "baseColorFactor", "shadeColorFactor"}) j.erase(k);
  if (palette)
    for (const char* k : {"baseColorTexture", "shadeTexture"}) j.erase(k);
  for (const char* k : {"color", "strength", "power", "paletteTexture", "paletteOffset", "paletteScale"})
    j["rim"].erase(k);
  return j.dump();
}

std::array<double, 3> apply(const Mat4& m, const float* p, double w) {
  return {m[0] * p[0] + m[4] * p[1] + m[8] * p[2] + m[12] * w, m[1] * p[0] + m[5] * p[1] + m[9] * p[2] + m[13] * w,
          m[2] * p[0] + m[6] * p[1] + m[10] * p[2] + m[14] * w};
}

// Every drawn triangle of static-or-not geometry in world space, with the
// material identity that matters for shading (the toon key without colours)
// left to the caller. Instances are expanded.
bool isPalette(const Scene& s, int texture) {
  if (texture < 0) return false;
  const std::string& name = s.textures[size_t(texture)].name;
  return name.ends_with("_family_palette") || name.ends_with("_family_metallic_roughness");
}

// The texel of a material family's palette (material_families.cpp) under a
// texture coordinate, as linear RGBA (sRGB decoded, alpha linear); `srgb`
// false for the metallic/roughness palette. Nullopt for any other texture.
// Each palette is decoded once (`decoded`, by texture index).
std::optional<std::array<float, 4>> paletteTexel(const Scene& s, int texture, const std::array<float, 2>& uv,
                                                 bool srgb, std::map<int, DecodedImage>& decoded) {
  if (!isPalette(s, texture)) return std::nullopt;
  auto it = decoded.find(texture);
  if (it == decoded.end()) {
    const Image& image = s.images[size_t(s.textures[size_t(texture)].source)];
    DecodedImage d;
    std::string error;
    EXPECT_TRUE(imageCodec().decode(image.data.data(), image.data.size(), "png", &d, &error)) << error;
    it = decoded.emplace(texture, std::move(d)).first;
  }
  const DecodedImage& d = it->second;
  const int x = std::clamp(int(std::floor(uv[0] * float(d.width))), 0, d.width - 1);
  const int y = std::clamp(int(std::floor(uv[1] * float(d.height))), 0, d.height - 1);
  std::array<float, 4> texel{};
  for (size_t c = 0; c < 4; ++c) {
    const float v = d.pixels[(size_t(y) * size_t(d.width) + size_t(x)) * size_t(d.channels) + c];
    texel[c] = srgb && c < 3 ? srgbToLinear(v) : v;
  }
  return texel;
}

std::optional<std::array<float, 4>> paletteTexel(const Scene& s, int texture, const std::array<float, 2>& uv,
                                                 bool srgb) {
  std::map<int, DecodedImage> decoded;
  return paletteTexel(s, texture, uv, srgb, decoded);
}

// A family member's rim (colour x strength, power) from the rim half of its
// palette (rim.paletteTexture at uv + rim.paletteOffset, times rim.paletteScale),
// as the runtime reads it; nullopt when the material has no rim palette.
std::optional<std::array<float, 4>> paletteRim(const Scene& s, const Json& toon, const std::array<float, 2>& uv,
                                               std::map<int, DecodedImage>& decoded) {
  if (!toon.contains("rim") || !toon["rim"].contains("paletteTexture")) return std::nullopt;
  const Json& rim = toon["rim"];
  const auto texel = paletteTexel(s, rim["paletteTexture"]["index"].get<int>(),
                                  {uv[0] + rim["paletteOffset"][0].get<float>(), uv[1] + rim["paletteOffset"][1].get<float>()},
                                  true, decoded);
  EXPECT_TRUE(texel.has_value());
  if (!texel) return std::nullopt;
  std::array<float, 4> out{};
  for (size_t c = 0; c < 4; ++c) out[c] = (*texel)[c] * rim["paletteScale"][c].get<float>();
  return out;
}

std::vector<WorldTriangle> worldTriangles(Scene scene) {
  computeWorldTransforms(scene);
  std::vector<WorldTriangle> out;
  std::map<int, DecodedImage> palettes;
  forEachDrawnNode(scene, [&](int n) {
    const Node& node = scene.nodes[size_t(n)];
    if (node.mesh < 0) return;
    std::vector<Mat4> transforms;
    if (node.instanceAttributes.empty()) {
      transforms.push_back(node.world);
    } else {
      const size_t count = node.instanceAttributes.front().count();
      for (size_t i = 0; i < count; ++i) {
        Node inst;
        for (const Attribute& a : node.instanceAttributes) {
          const float* d = a.data.data() + i * size_t(a.components);
          if (a.semantic == "TRANSLATION") inst.translation = {d[0], d[1], d[2]};
          if (a.semantic == "ROTATION") inst.rotation = {d[0], d[1], d[2], d[3]};
          if (a.semantic == "SCALE") inst.scale = {d[0], d[1], d[2]};
        }
        transforms.push_back(multiply(node.world, localMatrix(inst)));
      }
    }
    for (const Mat4& m : transforms) {
      const double det = determinant3x3(m);
      for (const Primitive& p : scene.meshes[size_t(node.mesh)].primitives) {
        if (p.mode != PrimitiveMode::Triangles) continue;
        const Attribute* pos = p.find("POSITION");
        const Attribute* nor = p.find("NORMAL");
        const Attribute* col = p.find("COLOR_0");
        const Attribute* uv = p.find("TEXCOORD_0");
        std::array<float, 4> base = {1, 1, 1, 1};
        Json toon = Json::object();
        if (p.material >= 0) {
          base = scene.materials[size_t(p.material)].baseColorFactor;
          toon = scene.materials[size_t(p.material)].extensions[kToonExtension];
        }
        for (size_t t = 0; t + 3 <= p.elementCount(); t += 3) {
          WorldTriangle tri;
          tri.shading = shadingIdentity(
              toon, p.material >= 0 && isPalette(scene, scene.materials[size_t(p.material)].baseColorTexture.texture));
          uint32_t idx[3];
          for (int k = 0; k < 3; ++k) idx[k] = p.hasIndices ? p.indices[t + size_t(k)] : uint32_t(t + size_t(k));
          if (det < 0) std::swap(idx[1], idx[2]);  // a mirror flips the facing the rasterizer sees
          for (int k = 0; k < 3; ++k) {
            tri.v[size_t(k)].p = apply(m, &pos->data[idx[k] * 3], 1);
            std::array<double, 3> nn = {0, 0, 0};
            if (nor) {
              // inverse transpose via the cofactor matrix, sign-corrected
              const float* q = &nor->data[idx[k] * 3];
              const double a = m[0], b = m[4], c = m[8], d = m[1], e = m[5], f = m[9], g = m[2], h = m[6], i = m[10];
              const double cof[9] = {e * i - f * h,    -(d * i - f * g), d * h - e * g,
                                     -(b * i - c * h), a * i - c * g,    -(a * h - b * g),
                                     b * f - c * e,    -(a * f - c * d), a * e - b * d};
              const double s = det < 0 ? -1 : 1;
              nn = {s * (cof[0] * q[0] + cof[1] * q[1] + cof[2] * q[2]),
                    s * (cof[3] * q[0] + cof[4] * q[1] + cof[5] * q[2]),
                    s * (cof[6] * q[0] + cof[7] * q[1] + cof[8] * q[2])};
              const double len = std::sqrt(nn[0] * nn[0] + nn[1] * nn[1] + nn[2] * nn[2]);
              if (len > 0)
                for (double& x : nn) x /= len;
            }
            tri.v[size_t(k)].n = nn;
            tri.v[size_t(k)].uv =
                uv ? std::array<float, 2>{uv->data[idx[k] * 2], uv->data[idx[k] * 2 + 1]} : std::array<float, 2>{0, 0};
          }
          std::array<float, 4> tint = {1, 1, 1, 1};
          if (col)
            for (int c = 0; c < col->components && c < 4; ++c)
              tint[size_t(c)] = col->data[idx[0] * size_t(col->components) + size_t(c)];
          const std::array<float, 2> uv0 = tri.v[0].uv;
          // A family's palette carries the member's base colour; its texture
          // coordinates only pick the texel, so they are not compared.
          if (p.material >= 0)
            if (const auto texel =
                    paletteTexel(scene, scene.materials[size_t(p.material)].baseColorTexture.texture, tri.v[0].uv, true,
                                 palettes)) {
              for (size_t c = 0; c < 4; ++c) tint[c] *= (*texel)[c];
              for (WorldVertex& v : tri.v) v.uv = {0, 0};
            }
          if (p.material < 0 || scene.materials[size_t(p.material)].baseColorTexture.texture < 0)
            for (WorldVertex& v : tri.v) v.uv = {0, 0};
          for (size_t c = 0; c < 4; ++c) tri.color[c] = base[c] * tint[c];
          for (size_t c = 0; c < 3; ++c)
            tri.color[4 + c] =
                toon.contains("shadeColorFactor") ? toon["shadeColorFactor"][c].get<float>() * tint[c] : 0.0f;
          std::array<float, 4> rim = toonRim(toon);
          if (const auto r = paletteRim(scene, toon, uv0, palettes)) rim = *r;
          for (size_t c = 0; c < 4; ++c) tri.color[7 + c] = rim[c];
          out.push_back(tri);
        }
      }
    }
  });
  return out;
}

struct Deviation {
  double position = 0, normal = 0, uv = 0, color = 0;
  size_t unmatched = 0, shadingDiffers = 0;
};

// Matches every triangle of `a` to its closest unused triangle of `b` with the
// same winding (any cyclic start), looked up by centroid on a 1 cm grid, and
// returns the worst deviations of the matched pairs.
Deviation compare(const std::vector<WorldTriangle>& a, const std::vector<WorldTriangle>& b) {
  Deviation d;
  EXPECT_EQ(a.size(), b.size());
  auto cell = [](const WorldTriangle& t, int dx, int dy, int dz) {
    std::array<int64_t, 3> k{};
    for (size_t c = 0; c < 3; ++c) {
      const double centroid = (t.v[0].p[c] + t.v[1].p[c] + t.v[2].p[c]) / 3;
      k[c] = int64_t(std::floor(centroid * 100));
    }
    k[0] += dx, k[1] += dy, k[2] += dz;
    return k;
  };
  std::map<std::array<int64_t, 3>, std::vector<size_t>> grid;
  for (size_t i = 0; i < b.size(); ++i) grid[cell(b[i], 0, 0, 0)].push_back(i);
  std::vector<bool> used(b.size(), false);
  for (const WorldTriangle& t : a) {
    double best = 1e300;
    size_t bestIndex = 0, bestShift = 0;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto it = grid.find(cell(t, dx, dy, dz));
          if (it == grid.end()) continue;
          for (size_t j : it->second) {
            if (used[j]) continue;
            for (size_t shift = 0; shift < 3; ++shift) {
              double dev = 0;
              for (size_t v = 0; v < 3; ++v)
                for (size_t c = 0; c < 3; ++c) {
                  dev = std::max(dev, std::fabs(t.v[v].p[c] - b[j].v[(v + shift) % 3].p[c]));
                  dev = std::max(dev, 1e-3 * std::fabs(t.v[v].n[c] - b[j].v[(v + shift) % 3].n[c]));
                }
              for (size_t c = 0; c < t.color.size(); ++c)
                dev = std::max(dev, 1e-3 * double(std::fabs(t.color[c] - b[j].color[c])));
              if (t.shading != b[j].shading) dev += 1;
              if (dev < best) best = dev, bestIndex = j, bestShift = shift;
            }
          }
        }
    if (best > 1e299) {
      ++d.unmatched;
      continue;
    }
    used[bestIndex] = true;
    const WorldTriangle& m = b[bestIndex];
    for (size_t v = 0; v < 3; ++v)
      for (size_t c = 0; c < 3; ++c) {
        d.position = std::max(d.position, std::fabs(t.v[v].p[c] - m.v[(v + bestShift) % 3].p[c]));
        d.normal = std::max(d.normal, std::fabs(t.v[v].n[c] - m.v[(v + bestShift) % 3].n[c]));
      }
    for (size_t v = 0; v < 3; ++v)
      for (size_t c = 0; c < 2; ++c)
        d.uv = std::max(d.uv, double(std::fabs(t.v[v].uv[c] - m.v[(v + bestShift) % 3].uv[c])));
    for (size_t c = 0; c < t.color.size(); ++c) d.color = std::max(d.color, double(std::fabs(t.color[c] - m.color[c])));
    if (t.shading != m.shading) ++d.shadingDiffers;
  }
  EXPECT_EQ(d.unmatched, 0u);
  EXPECT_EQ(d.shadingDiffers, 0u);
  return d;
}

Scene toonLevel(int scale = 1, double shift = 0) {
  Scene s = makeVrLevel({1, scale});
  if (shift != 0)
    for (int root : s.scenes[0].nodes) {
      Node& n = s.nodes[size_t(root)];
      if (n.hasMatrix) n.matrix[12] += shift;
      else n.translation[0] += shift;
    }
  convertMaterialsToToon(s, ToonOptions{});
  return s;
}

}  // namespace

TEST(Batching, VrLevelDrawsAtMostGltfpackAndTheSameWorldTriangles) {
  Scene scene = toonLevel();
  const auto before = worldTriangles(scene);
  const InspectFigures in = inspectScene(scene);
  const Json report = batchDrawCalls(scene, BatchingOptions{});
  const InspectFigures out = inspectScene(scene);

  EXPECT_EQ(in.drawCalls, 375u);
  // gltfpack 1.3 -mm -mi reaches 103 on this file (tests/bench/batching_bench.sh
  // runs it); the case's target is 180. The four walls' window glass (alpha
  // blend) stays with its node, the rest of those walls merges.
  // 84 draws and 11 materials while textured colour variants were tinted
  // through COLOR_0, which MToon readers ignore; kept apart since (issue 14).
  EXPECT_EQ(out.drawCalls, 94u);
  EXPECT_EQ(out.materials, 24u);
  EXPECT_EQ(out.triangles, in.triangles);
  EXPECT_EQ(report["before"]["drawCalls"], 375);
  EXPECT_EQ(report["after"]["drawCalls"], 94);
  // The visibility budget holds on the pass's own camera path too: at most
  // +10 % triangles per frame, and fewer draws per frame.
  const double triBefore = report["before"]["cameraPath"]["meanTriangles"].get<double>();
  const double triAfter = report["after"]["cameraPath"]["meanTriangles"].get<double>();
  EXPECT_LE(triAfter, triBefore * 1.10) << report.dump(1);
  EXPECT_LT(report["after"]["cameraPath"]["meanDrawCalls"].get<double>(),
            report["before"]["cameraPath"]["meanDrawCalls"].get<double>());

  // What stayed out, and why: four animated nodes (fan blades, hanging lamp,
  // door, flag) and the skinned tentacle; the mirrored sofa cannot be an instance.
  EXPECT_EQ(report["notStatic"], Json::parse(R"({"animated":4,"skinned":1})"));
  EXPECT_EQ(report["instancing"]["blocked"]["mirrored or sheared"], 1);
  EXPECT_GT(report["instancing"]["took"].get<int>(), 0);
  EXPECT_EQ(report["merge"]["took"], 221);
  EXPECT_EQ(report["merge"]["blocked"], Json::parse(R"({"alpha blend":4})"));  // the window glass
  EXPECT_EQ(report["materialFamilies"]["materialsAfter"], 24);

  const auto after = worldTriangles(scene);
  const Deviation d = compare(before, after);
  EXPECT_LT(d.position, 2e-5);  // metres: float rounding of local coordinates
  EXPECT_LT(d.normal, 2e-5);
  // Base and shade colours moved into palettes: 8-bit sRGB texels, at most
  // half a step off, which is 4.5e-3 in linear near 1. The rims too (colour
  // x strength over the family's largest, power over the largest power):
  // the level's largest rim power is 7.4, half an 8-bit step of it 0.0145.
  EXPECT_LT(d.color, 0.0146);
  EXPECT_EQ(d.uv, 0.0);      // no atlas on this level: UVs are copied
}

// Copies of shared meshes are what merging costs in bytes: reported, and
// bounded by mergeCopyBudgetBytes (cheapest copies first), with the world
// triangles unchanged whatever the budget.
TEST(Batching, MergeCopyBudgetTradesBytesForDraws) {
  Scene unlimited = toonLevel();
  const Json full = batchDrawCalls(unlimited, BatchingOptions{});
  const size_t copied = full["merge"]["copiedVertices"].get<size_t>();
  const size_t added = full["merge"]["bytesAddedByCopies"].get<size_t>();
  EXPECT_GT(copied, 40000u);  // 49,418 measured: most of the level is repeated props
  EXPECT_GT(added, copied * 12);
  EXPECT_EQ(full["merge"]["primitivesKeptForBytes"], 0);

  for (double budget : {0.0, 1e6}) {
    Scene s = toonLevel();
    const auto before = worldTriangles(s);
    BatchingOptions o;
    o.mergeCopyBudgetBytes = budget;
    const Json r = batchDrawCalls(s, o);
    EXPECT_LE(r["merge"]["bytesAddedByCopies"].get<double>(), budget) << budget;
    EXPECT_GT(r["merge"]["primitivesKeptForBytes"].get<int>(), 0) << budget;
    EXPECT_GT(r["after"]["drawCalls"].get<int>(), full["after"]["drawCalls"].get<int>()) << budget;
    if (budget == 0) EXPECT_EQ(r["merge"]["copiedVertices"], 0);
    const Deviation d = compare(before, worldTriangles(s));
    EXPECT_LT(d.position, 2e-5);
  }
}

TEST(Batching, AnimatedSkinnedAndMorphingNodesAreUntouched) {
  Scene scene = toonLevel();
  const Scene original = scene;
  batchDrawCalls(scene, BatchingOptions{});
  int checked = 0;
  ASSERT_EQ(scene.animations.size(), original.animations.size());
  for (size_t ai = 0; ai < original.animations.size(); ++ai)
    for (size_t ci = 0; ci < original.animations[ai].channels.size(); ++ci) {
      // Emptied nodes are removed, so node indices move; the channel follows its node.
      const Node& was = original.nodes[size_t(original.animations[ai].channels[ci].node)];
      const Node& now = scene.nodes[size_t(scene.animations[ai].channels[ci].node)];
      EXPECT_EQ(now.name, was.name);
      EXPECT_EQ(now.translation, was.translation);
      EXPECT_EQ(now.rotation, was.rotation);
      EXPECT_EQ(now.children.size(), was.children.size());
      if (was.mesh >= 0) {
        ASSERT_GE(now.mesh, 0) << was.name;
        const Mesh& m0 = original.meshes[size_t(was.mesh)];
        const Mesh& m1 = scene.meshes[size_t(now.mesh)];
        ASSERT_EQ(m1.primitives.size(), m0.primitives.size());
        for (size_t p = 0; p < m0.primitives.size(); ++p) {
          EXPECT_EQ(m1.primitives[p].indices, m0.primitives[p].indices);
          EXPECT_EQ(m1.primitives[p].targets.size(), m0.primitives[p].targets.size());
          EXPECT_EQ(m1.primitives[p].find("POSITION")->data, m0.primitives[p].find("POSITION")->data);
        }
        ++checked;
      }
    }
  EXPECT_GE(checked, 4);
  // Skins are carried over: the same joints (by name) and bind matrices.
  ASSERT_EQ(scene.skins.size(), original.skins.size());
  ASSERT_EQ(scene.skins[0].joints.size(), original.skins[0].joints.size());
  for (size_t j = 0; j < scene.skins[0].joints.size(); ++j)
    EXPECT_EQ(scene.nodes[size_t(scene.skins[0].joints[j])].name,
              original.nodes[size_t(original.skins[0].joints[j])].name);
  EXPECT_EQ(scene.skins[0].inverseBindMatrices, original.skins[0].inverseBindMatrices);
  // Emptied prop nodes are gone, the source's empty group nodes stay.
  EXPECT_LT(scene.nodes.size(), original.nodes.size());
  for (const Node& n : original.nodes)
    if (n.mesh < 0) {
      bool found = false;
      for (const Node& m : scene.nodes) found = found || m.name == n.name;
      EXPECT_TRUE(found) << n.name;
    }
}

// The level moved 1e5 m along X: merged clusters keep a local origin, so the
// baked vertices are as precise as near the origin. Baking world coordinates
// into float would round them to 2^-7 m = 7.8 mm there.
TEST(Batching, FarFromOriginKeepsMillimetrePrecision) {
  Scene scene = toonLevel(1, 1e5);
  const auto before = worldTriangles(scene);
  batchDrawCalls(scene, BatchingOptions{});
  const Deviation d = compare(before, worldTriangles(scene));
  EXPECT_LT(d.position, 1e-4);
  // Every cluster node sits near its content, far from the world origin.
  for (const Node& n : scene.nodes)
    if (n.extensions.is_object() && n.extensions.contains(kClusterExtension)) {
      EXPECT_GT(n.translation[0], 1e5 - 100) << n.name;
      const Json& b = n.extensions[kClusterExtension]["bounds"];
      for (size_t i = 0; i < 3; ++i) EXPECT_LT(std::fabs(b["max"][i].get<double>()), 200) << n.name;
    }
}

// Colour variants of one untextured surface become one material whose
// palette texture holds each member's base colour (and metallic/roughness),
// read alike by our runtime, PBR viewers and MToon; textured variants and an
// emissive one stay apart.
TEST(Batching, FamiliesCarryMemberColoursInAPaletteTexture) {
  Scene s;
  auto material = [&](const char* name, std::array<float, 4> color, float roughness, std::array<float, 3> emissive,
                      int texture) {
    Material m;
    m.name = name;
    m.baseColorFactor = color;
    m.metallicFactor = 0;
    m.roughnessFactor = roughness;
    m.emissiveFactor = emissive;
    m.baseColorTexture.texture = texture;
    s.materials.push_back(m);
  };
  material("red", {1, 0, 0, 1}, 0.5f, {0, 0, 0}, -1);
  material("blue", {0, 0, 1, 1}, 0.5f, {0, 0, 0}, -1);
  material("green_rough", {0, 1, 0, 1}, 0.9f, {0, 0, 0}, -1);
  material("glow", {1, 0, 0, 1}, 0.5f, {1, 1, 0}, -1);
  material("bricks", {1, 1, 1, 1}, 0.5f, {0, 0, 0}, 0);
  material("bricks_soot", {0.5f, 0.5f, 0.5f, 1}, 0.5f, {0, 0, 0}, 0);
  Image bricks;
  bricks.name = "bricks";
  bricks.mimeType = "image/png";
  const std::vector<float> grey(4 * 4 * 3, 0.5f);
  std::string error;
  ASSERT_TRUE(imageCodec().encode("png", 4, 4, 3, SampleType::Uint8, grey.data(), &bricks.data, &error)) << error;
  s.images.push_back(bricks);
  Texture bricksTexture;
  bricksTexture.source = 0;
  s.textures.push_back(bricksTexture);
  for (int m = 0; m < 6; ++m) {
    Primitive p;
    p.attributes.push_back({"POSITION", 3, {0, 0, 0, 1, 0, 0, 0, 1, 0}});
    p.attributes.push_back({"TEXCOORD_0", 2, {0, 0, 1, 0, 0, 1}});
    p.attributes.push_back({"TEXCOORD_1", 2, {0, 0, 1, 0, 0, 1}});
    p.material = m;
    Mesh mesh;
    mesh.primitives.push_back(p);
    s.meshes.push_back(mesh);
    Node n;
    n.mesh = m;
    n.translation = {double(m) * 3, 0, 0};
    s.nodes.push_back(n);
    s.scenes.resize(1);
    s.scenes[0].nodes.push_back(m);
  }
  s.defaultScene = 0;
  convertMaterialsToToon(s, ToonOptions{});
  const Json r = mergeMaterialFamilies(s);
  EXPECT_EQ(r["families"], 1);
  EXPECT_EQ(r["materialsMerged"], 3);
  EXPECT_EQ(r["mtoonRimApproximated"], 1);  // green_rough: MToon has one parametric rim
  ASSERT_EQ(s.materials.size(), 4u);
  const Material& fam = s.materials[0];
  EXPECT_EQ(fam.name, "red_family");
  EXPECT_EQ(fam.baseColorFactor, (std::array<float, 4>{1, 1, 1, 1}));
  EXPECT_EQ(fam.metallicFactor, 1.0f);
  EXPECT_EQ(fam.roughnessFactor, 1.0f);
  const Json& toon = fam.extensions[kToonExtension];
  EXPECT_EQ(toon["key"], canonicalKeyOfJson(toon));
  // The members' rims are the palette's lower half, at their colour texel
  // plus half its height; colour x strength over the largest, power over the largest.
  EXPECT_EQ(toon["rim"]["paletteTexture"]["index"], fam.baseColorTexture.texture);
  EXPECT_EQ(toon["rim"]["paletteOffset"], Json::parse("[0.0, 0.5]"));
  EXPECT_EQ(toon["rim"]["paletteScale"], Json::parse("[0.125, 0.125, 0.125, 5.0]"));
  EXPECT_EQ(r["rimPalettes"]["families"], 1);
  // One palette texture is the base colour, the toon shade texture and
  // MToon's shadeMultiplyTexture; a second holds metallic/roughness.
  const int palette = fam.baseColorTexture.texture;
  ASSERT_GE(palette, 1);
  EXPECT_EQ(toon["baseColorTexture"]["index"], palette);
  EXPECT_EQ(toon["shadeTexture"]["index"], palette);
  EXPECT_EQ(fam.extensions[kMToonExtension]["shadeMultiplyTexture"]["index"], palette);
  const int mr = fam.metallicRoughnessTexture.texture;
  ASSERT_GE(mr, 1);
  EXPECT_NE(mr, palette);
  const Sampler& sampler = s.samplers[size_t(s.textures[size_t(palette)].sampler)];
  EXPECT_EQ(sampler.minFilter, 9728);  // NEAREST without mipmaps: no texel bleeds into its neighbour
  EXPECT_EQ(sampler.magFilter, 9728);
  EXPECT_EQ(sampler.wrapS, 33071);
  EXPECT_EQ(s.images[size_t(s.textures[size_t(palette)].source)].mimeType, "image/png");
  EXPECT_EQ(s.materials[1].name, "glow");
  EXPECT_EQ(s.materials[2].name, "bricks");  // a tint of a texture is no palette colour: kept apart
  EXPECT_EQ(s.materials[3].name, "bricks_soot");
  // Each member's texel (3 members: 2 x 2 colours, row by row, above 2 x 2
  // rims: a 2 x 4 palette) holds its colour, sRGB-encoded, and its roughness
  // (G) and metallic (B).
  const std::array<std::array<float, 2>, 3> centre = {{{0.25f, 0.125f}, {0.75f, 0.125f}, {0.25f, 0.375f}}};
  const std::array<std::array<float, 4>, 3> colour = {{{1, 0, 0, 1}, {0, 0, 1, 1}, {0, 1, 0, 1}}};
  for (int m = 0; m < 3; ++m) {
    const Primitive& p = s.meshes[size_t(m)].primitives[0];
    EXPECT_EQ(p.material, 0);
    EXPECT_EQ(p.find("COLOR_0"), nullptr);
    EXPECT_EQ(p.find("TEXCOORD_1"), nullptr);  // no texture reads it
    const Attribute* uv = p.find("TEXCOORD_0");
    ASSERT_NE(uv, nullptr);
    for (size_t v = 0; v < 3; ++v) {
      EXPECT_EQ(uv->data[v * 2], centre[size_t(m)][0]);
      EXPECT_EQ(uv->data[v * 2 + 1], centre[size_t(m)][1]);
    }
    EXPECT_EQ(paletteTexel(s, palette, centre[size_t(m)], true), colour[size_t(m)]);
    const float rough = m == 2 ? 0.9f : 0.5f;
    const auto mrTexel = paletteTexel(s, mr, centre[size_t(m)], false);
    ASSERT_TRUE(mrTexel.has_value());
    EXPECT_FLOAT_EQ((*mrTexel)[1], float(std::lround(rough * 255)) / 255);  // 8-bit, rounded
    EXPECT_EQ((*mrTexel)[2], 0.0f);
    EXPECT_EQ(p.find(kToonRimSemantic), nullptr);  // no per-vertex rim
    const auto rimTexel = paletteTexel(s, palette, {centre[size_t(m)][0], centre[size_t(m)][1] + 0.5f}, true);
    ASSERT_TRUE(rimTexel.has_value());
    // PBR rule: strength 0.25 (1 - roughness), power 8 - 6 roughness; white
    // rims, so colour x strength is the strength: 0.125 (scale 1) or 0.025
    // (0.2 of the scale, sRGB-encoded to 124/255), power 5 (scale 1) or 2.6
    // (0.52 of the scale, 133/255).
    EXPECT_NEAR((*rimTexel)[0] * 0.125f, 0.25f * (1 - rough), 0.5 / 255 * 0.125 * 1.2);
    EXPECT_NEAR((*rimTexel)[3] * 5.0f, 8 - 6 * rough, 0.5 / 255 * 5);
  }
  EXPECT_EQ(s.meshes[3].primitives[0].material, 1);
  EXPECT_EQ(s.meshes[3].primitives[0].find("COLOR_0"), nullptr);
  EXPECT_NE(s.meshes[3].primitives[0].find("TEXCOORD_1"), nullptr);  // not a family: left as it is
}

TEST(Batching, RepeatedHeavyMeshBecomesInstancesAndMirrorsAreMergedRightSideOut) {
  // 24 copies of a 600-vertex post on a 1 m grid, one mirrored copy. The
  // budget is raised: at the default 8 % merging 600-triangle posts is not
  // worth its overdraw, and they stay separate draws.
  Scene s;
  Material m;
  m.name = "m";
  s.materials.push_back(m);
  Primitive p;
  Attribute pos{"POSITION", 3, {}}, nor{"NORMAL", 3, {}};
  for (int i = 0; i < 600; ++i) {
    const float a = float(i) * 0.0104719755f;
    pos.data.insert(pos.data.end(), {std::cos(a) * 0.5f, float(i % 20) * 0.05f, std::sin(a) * 0.5f});
    nor.data.insert(nor.data.end(), {std::cos(a), 0.0f, std::sin(a)});
  }
  for (uint32_t i = 0; i + 2 < 600; ++i) p.indices.insert(p.indices.end(), {i, i + 1, i + 2});
  p.hasIndices = true;
  p.attributes = {pos, nor};
  p.material = 0;
  Mesh mesh;
  mesh.name = "post";
  mesh.primitives.push_back(p);
  s.meshes.push_back(mesh);
  s.scenes.resize(1);
  for (int i = 0; i < 25; ++i) {
    Node n;
    n.mesh = 0;
    n.translation = {double(i % 5), 0, double(i / 5)};
    if (i == 24) n.scale = {-1, 1, 1};
    s.scenes[0].nodes.push_back(int(s.nodes.size()));
    s.nodes.push_back(n);
  }
  s.defaultScene = 0;
  const auto before = worldTriangles(s);
  BatchingOptions options;
  options.frameCostBudget = 1.0;
  const Json r = batchDrawCalls(s, options);
  // The cheapest merges group 21 posts into instance clusters; three end up
  // in a cluster smaller than instanceMinUses (4) and are merged instead,
  // with the mirrored one, which no instance TRS can hold.
  EXPECT_EQ(r["instancing"]["took"], 21) << r.dump(1);
  EXPECT_EQ(r["instancing"]["blocked"]["mirrored or sheared"], 1);
  EXPECT_EQ(r["instancing"]["blocked"]["too few uses in its cluster"], 3);
  EXPECT_EQ(r["merge"]["took"], 4);
  int instanced = 0;
  for (const Node& n : s.nodes)
    if (!n.instanceAttributes.empty()) {
      instanced += int(n.instanceAttributes[0].count());
      EXPECT_TRUE(n.extensions.contains(kClusterExtension));
    }
  EXPECT_EQ(instanced, 21);
  const Deviation d = compare(before, worldTriangles(s));
  EXPECT_LT(d.position, 1e-5);
  EXPECT_LT(d.normal, 1e-5);
}

TEST(Batching, BakedFixtureIsValidatorCleanAndDeterministic) {
  const fs::path dir = test::freshDir("batching_bake");
  ASSERT_EQ(test::runCommand(std::string(TOONBAKE_CLI) + " fixture vr-level -o " + (dir / "level.glb").string()), 0);
  const BakeReport a = bakeFile(dir / "level.glb", dir / "a.glb", BakeOptions{});
  const BakeReport b = bakeFile(dir / "level.glb", dir / "b.glb", BakeOptions{});
  EXPECT_EQ(test::readBytes(dir / "a.glb"), test::readBytes(dir / "b.glb"));
  EXPECT_EQ(a.output.drawCalls, 94u);
  std::string out;
  const int rc = test::runCommand(
      "node " + (fs::path(TOONBAKE_SOURCE_DIR) / "tests/validate.mjs").string() + " " + (dir / "a.glb").string(), &out);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("\"numErrors\":0,\"numWarnings\":0"), std::string::npos) << out;
  // The baked file reloads with the same figures.
  const Scene reloaded = loadAsset(dir / "a.glb");
  EXPECT_EQ(inspectScene(reloaded).drawCalls, 94u);
}

// What must stay where it is: a rigid mesh under a joint, the subtree of an
// MSFT_lod node, a node another scene shows, everything in a file with root
// extensions; and meshes no node used in the source are not deleted.
TEST(Batching, NodesTheRuntimeMovesOrSwitchesStayAndUnusedMeshesSurvive) {
  Scene s;
  Primitive tri;
  tri.attributes.push_back({"POSITION", 3, {0, 0, 0, 1, 0, 0, 0, 1, 0}});
  for (int m = 0; m < 3; ++m) {
    Mesh mesh;
    mesh.name = "m" + std::to_string(m);
    mesh.primitives.push_back(tri);
    s.meshes.push_back(mesh);
  }
  auto node = [&](const char* name, int mesh, int parent) {
    Node n;
    n.name = name;
    n.mesh = mesh;
    n.parent = parent;
    if (parent >= 0) s.nodes[size_t(parent)].children.push_back(int(s.nodes.size()));
    s.nodes.push_back(n);
    return int(s.nodes.size()) - 1;
  };
  const int joint = node("joint", -1, -1);
  const int hat = node("hat_on_joint", 0, joint);
  const int lod = node("lod0", 0, -1);
  const int lodChild = node("lod0_child", 0, lod);
  const int level1 = node("lod1", 0, -1);
  s.nodes[size_t(lod)].extensions = {{"MSFT_lod", {{"ids", {level1}}}}};
  const int shared = node("in_both_scenes", 0, -1);
  const int plain = node("plain", 0, -1);
  const int plain2 = node("plain2", 1, -1);
  Skin skin;
  skin.joints = {joint};
  s.skins.push_back(skin);
  s.scenes.push_back({"main", {joint, lod, shared, plain, plain2}, {}, {}});
  s.scenes.push_back({"other", {shared}, {}, {}});
  s.defaultScene = 0;
  computeWorldTransforms(s);

  const NodeMobility m = classifyNodeMobility(s);
  EXPECT_EQ(m.reason[size_t(hat)], "under joint");
  EXPECT_EQ(m.reason[size_t(lod)], "lod");
  EXPECT_EQ(m.reason[size_t(lodChild)], "lod");
  EXPECT_EQ(m.reason[size_t(shared)], "in another scene");
  EXPECT_TRUE(m.isStatic[size_t(plain)]);
  EXPECT_TRUE(m.isStatic[size_t(plain2)]);

  Scene batched = s;
  batchDrawCalls(batched, BatchingOptions{});
  // m2 was never drawn: kept. The hat, the LOD nodes and the shared node keep their meshes.
  bool m2 = false;
  for (const Mesh& mesh : batched.meshes) m2 = m2 || mesh.name == "m2";
  EXPECT_TRUE(m2);
  for (const char* name : {"hat_on_joint", "lod0", "lod0_child", "lod1", "in_both_scenes"}) {
    bool found = false;
    for (const Node& n : batched.nodes)
      if (n.name == name) {
        found = true;
        EXPECT_GE(n.mesh, 0) << name;
      }
    EXPECT_TRUE(found) << name;
  }

  // A root extension (here VRMC_springBone) makes every node stay.
  Scene vrm = s;
  vrm.extensions = {{"VRMC_springBone", Json::object()}};
  const NodeMobility mv = classifyNodeMobility(vrm);
  EXPECT_EQ(mv.reason[size_t(plain)], "root extension");
}
