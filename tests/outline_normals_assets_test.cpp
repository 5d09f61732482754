// Outline normals on real data (../shared/assets):
//   - every loadable document with triangles: the pass in object mode against
//     a plain double-precision reference written here (sort-and-sweep weld,
//     std::atan2 angles, long double sums), max angular error <= 1e-5 rad;
//     outputs go to test-output/outline_normals for OutlineNormalsValidator;
//   - skinned Fox and CesiumMan, posed by their first animation: the skinned
//     outline normal points out of the skinned surface (winding number).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>

#include "mesh/outline_normal_storage.h"
#include "mesh/outline_normals.h"
#include "scene/error.h"
#include "scene/loader.h"
#include "scene/scene_ops.h"
#include "scene/writer.h"
#include "tests/test_util.h"

namespace toonbake {
namespace {

namespace fs = std::filesystem;
using LD = long double;

// --- the reference: written for clarity, not speed ---------------------------

struct RefMesh {
  std::vector<std::vector<float>> perPrimitive;
};

RefMesh referenceOutlineNormals(const Mesh& mesh, double relTol) {
  std::vector<float> xyz;
  std::vector<int> group;
  std::vector<size_t> base(mesh.primitives.size());
  std::vector<std::array<size_t, 3>> tris;
  auto usable = [](const Primitive& p) {
    const Attribute* a = p.find("POSITION");
    return p.mode == PrimitiveMode::Triangles && a && a->components == 3 && a->count() > 0;
  };
  for (size_t p = 0; p < mesh.primitives.size(); ++p) {
    const Primitive& prim = mesh.primitives[p];
    if (!usable(prim)) continue;
    base[p] = xyz.size() / 3;
    const Attribute& pos = *prim.find("POSITION");
    xyz.insert(xyz.end(), pos.data.begin(), pos.data.end());
    group.insert(group.end(), pos.count(), prim.find("JOINTS_0") ? 1 : 0);
    for (size_t e = 0; e + 2 < prim.elementCount(); e += 3) {
      std::array<size_t, 3> t;
      for (int k = 0; k < 3; ++k)
        t[size_t(k)] = base[p] + (prim.hasIndices ? prim.indices[e + size_t(k)] : e + size_t(k));
      tris.push_back(t);
    }
  }
  const size_t n = xyz.size() / 3;
  auto finite = [&](size_t v) {
    return std::isfinite(xyz[3 * v]) && std::isfinite(xyz[3 * v + 1]) && std::isfinite(xyz[3 * v + 2]);
  };
  // Tolerance: max(rel * largest extent, 2^-22 * largest |coordinate|).
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, maxAbs = 0;
  for (size_t v = 0; v < n; ++v)
    if (finite(v))
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], double(xyz[3 * v + size_t(k)]));
        hi[k] = std::max(hi[k], double(xyz[3 * v + size_t(k)]));
        maxAbs = std::max(maxAbs, std::fabs(double(xyz[3 * v + size_t(k)])));
      }
  double extent = 0;
  for (int k = 0; k < 3; ++k) extent = std::max(extent, hi[k] - lo[k]);
  const double tol = std::max(relTol * extent, std::ldexp(maxAbs, -22));
  // Weld: sort by x, compare every pair whose x differ by <= tol; union-find.
  std::vector<size_t> order;
  for (size_t v = 0; v < n; ++v)
    if (finite(v)) order.push_back(v);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return xyz[3 * a] < xyz[3 * b]; });
  std::vector<size_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  std::function<size_t(size_t)> find = [&](size_t v) { return parent[v] == v ? v : parent[v] = find(parent[v]); };
  for (size_t i = 0; i < order.size(); ++i)
    for (size_t j = i + 1; j < order.size() && double(xyz[3 * order[j]]) - double(xyz[3 * order[i]]) <= tol; ++j) {
      const size_t a = order[i], b = order[j];
      bool near = group[a] == group[b];
      for (int k = 0; k < 3 && near; ++k)
        near = std::fabs(double(xyz[3 * a + size_t(k)]) - double(xyz[3 * b + size_t(k)])) <= tol;
      if (!near) continue;
      const size_t ra = find(a), rb = find(b);
      if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
    }
  // Sums over welded points at the position of the smallest vertex of each.
  auto sumsFor = [&](bool welded) {
    std::vector<std::array<LD, 4>> s(n, {0, 0, 0, 0});
    for (const auto& t : tris) {
      size_t v[3];
      for (int k = 0; k < 3; ++k) v[k] = welded ? find(t[size_t(k)]) : t[size_t(k)];
      LD p[3][3];
      for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 3; ++k) p[c][k] = xyz[3 * v[c] + size_t(k)];
      LD e[3][3];  // e[c] = p[c+1] - p[c]
      for (int c = 0; c < 3; ++c)
        for (int k = 0; k < 3; ++k) e[c][k] = p[(c + 1) % 3][k] - p[c][k];
      const LD x[3] = {e[0][1] * -e[2][2] - e[0][2] * -e[2][1], e[0][2] * -e[2][0] - e[0][0] * -e[2][2],
                       e[0][0] * -e[2][1] - e[0][1] * -e[2][0]};
      const LD len = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
      LD longest = 0;
      for (int c = 0; c < 3; ++c)
        longest = std::max(longest, e[c][0] * e[c][0] + e[c][1] * e[c][1] + e[c][2] * e[c][2]);
      bool ok = std::isfinite(double(len)) && len > 1e-12L * longest;
      for (int c = 0; c < 3; ++c) ok = ok && (e[c][0] != 0 || e[c][1] != 0 || e[c][2] != 0);
      if (!ok) continue;
      for (int c = 0; c < 3; ++c) {
        const LD* out = e[c];
        const LD* in = e[(c + 2) % 3];
        const LD dot = -(out[0] * in[0] + out[1] * in[1] + out[2] * in[2]);
        const LD a = std::atan2(double(len), double(dot));
        for (int k = 0; k < 3; ++k) s[v[c]][size_t(k)] += a * x[k] / len;
        s[v[c]][3] += a;
      }
    }
    return s;
  };
  const auto welded = sumsFor(true);
  std::vector<std::array<LD, 4>> own;
  RefMesh r;
  r.perPrimitive.resize(mesh.primitives.size());
  auto ok = [](const std::array<LD, 4>& s) {
    const LD l2 = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
    return s[3] > 0 && l2 > 1e-12L * s[3] * s[3];
  };
  for (size_t p = 0; p < mesh.primitives.size(); ++p) {
    const Primitive& prim = mesh.primitives[p];
    if (!usable(prim)) continue;
    const Attribute* nrm = prim.find("NORMAL");
    auto& out = r.perPrimitive[p];
    out.assign(3 * prim.vertexCount(), 0.0f);
    for (size_t i = 0; i < prim.vertexCount(); ++i) {
      const size_t v = base[p] + i;
      const auto& s = welded[find(v)];
      const std::array<LD, 4>* use = ok(s) ? &s : nullptr;
      std::array<LD, 4> mine{};
      if (!use && nrm && nrm->components == 3) {
        mine = {nrm->data[3 * i], nrm->data[3 * i + 1], nrm->data[3 * i + 2], 1};
        if (mine[0] != 0 || mine[1] != 0 || mine[2] != 0) use = &mine;
      }
      if (!use) {
        if (own.empty()) own = sumsFor(false);
        if (ok(own[v])) use = &own[v];
      }
      if (!use) continue;
      const LD l = std::sqrt((*use)[0] * (*use)[0] + (*use)[1] * (*use)[1] + (*use)[2] * (*use)[2]);
      for (int k = 0; k < 3; ++k) out[3 * i + size_t(k)] = float((*use)[size_t(k)] / l);
    }
  }
  return r;
}

double angleBetween(const float* a, const float* b) {
  const double c0 = double(a[1]) * b[2] - double(a[2]) * b[1], c1 = double(a[2]) * b[0] - double(a[0]) * b[2],
               c2 = double(a[0]) * b[1] - double(a[1]) * b[0];
  return std::atan2(std::sqrt(c0 * c0 + c1 * c1 + c2 * c2),
                    double(a[0]) * b[0] + double(a[1]) * b[1] + double(a[2]) * b[2]);
}

TEST(OutlineNormalsAssets, EveryTriangleMeshMatchesTheReferenceAndWrites) {
  const fs::path assets = test::assetsDir();
  if (assets.empty()) GTEST_SKIP() << "../shared/assets is absent";
  const fs::path out = test::freshDir("outline_normals");
  std::ofstream manifest(out / "manifest.tsv");
  size_t documents = 0, meshes = 0, vertices = 0, compared = 0;
  double worst = 0;
  std::string worstWhere;
  for (const fs::path& path : test::findAssets(assets)) {
    Scene scene;
    try {
      scene = loadAsset(path);
    } catch (const AssetError&) {
      continue;  // refused documents are the loader's business (validator suite)
    }
    const std::string rel = fs::relative(path, assets).string();
    SCOPED_TRACE(rel);
    std::vector<RefMesh> refs;
    for (const Mesh& m : scene.meshes) refs.push_back(referenceOutlineNormals(m, 0x1p-20));
    const Json report = bakeOutlineNormals(scene, {OutlineNormalMode::Object});
    if (report["meshesBaked"].get<size_t>() == 0) continue;
    for (size_t m = 0; m < scene.meshes.size(); ++m)
      for (size_t p = 0; p < scene.meshes[m].primitives.size(); ++p) {
        const Attribute* o = scene.meshes[m].primitives[p].find(kOutlineNormalSemantic);
        const std::vector<float>& ref = refs[m].perPrimitive[p];
        if (!o) {
          EXPECT_TRUE(ref.empty());
          continue;
        }
        ASSERT_EQ(o->data.size(), ref.size());
        for (size_t i = 0; i < ref.size(); i += 3) {
          ++vertices;
          for (int k = 0; k < 3; ++k) ASSERT_TRUE(std::isfinite(o->data[i + size_t(k)]));
          const bool zero = o->data[i] == 0 && o->data[i + 1] == 0 && o->data[i + 2] == 0;
          const bool refZero = ref[i] == 0 && ref[i + 1] == 0 && ref[i + 2] == 0;
          ASSERT_EQ(zero, refZero) << "mesh " << m << " primitive " << p << " vertex " << i / 3;
          if (zero) continue;
          const double a = angleBetween(&o->data[i], &ref[i]);
          ++compared;
          if (a > worst) {
            worst = a;
            worstWhere = rel + " mesh " + std::to_string(m) + " primitive " + std::to_string(p) + " vertex " +
                         std::to_string(i / 3);
          }
        }
      }
    meshes += report["meshesBaked"].get<size_t>();
    std::string name = rel;
    std::replace(name.begin(), name.end(), '/', '_');
    const fs::path glb = out / (name + ".glb");
    writeAsset(scene, glb, WriteOptions{});
    manifest << path.string() << "\t" << glb.string() << "\n";
    ++documents;
  }
  std::printf(
      "outline normals: %zu documents, %zu meshes, %zu vertices, %zu compared; max error vs reference %.3g rad (%s)\n",
      documents, meshes, vertices, compared, worst, worstWhere.c_str());
  EXPECT_LE(worst, 1e-5) << worstWhere;
  EXPECT_GE(documents, 195u);  // the loadable documents that have triangles
}

// --- skinned meshes, posed ---------------------------------------------------

using M4 = std::array<double, 16>;

M4 inverseAffine(const M4& m) {
  // 3x3 inverse by cofactors; column-major.
  const double a = m[0], b = m[4], c = m[8], d = m[1], e = m[5], f = m[9], g = m[2], h = m[6], i = m[10];
  const double A = e * i - f * h, B = -(d * i - f * g), C = d * h - e * g;
  const double det = a * A + b * B + c * C;
  M4 r{};
  r[0] = A / det, r[4] = -(b * i - c * h) / det, r[8] = (b * f - c * e) / det;
  r[1] = B / det, r[5] = (a * i - c * g) / det, r[9] = -(a * f - c * d) / det;
  r[2] = C / det, r[6] = -(a * h - b * g) / det, r[10] = (a * e - b * d) / det;
  for (int row = 0; row < 3; ++row) r[12 + row] = -(r[row] * m[12] + r[4 + row] * m[13] + r[8 + row] * m[14]);
  r[15] = 1;
  return r;
}

// Poses the scene at time t of animation 0 (LINEAR/STEP; rotations nlerp'd).
void pose(Scene& s, double t) {
  if (s.animations.empty()) return;
  for (const AnimationChannel& ch : s.animations[0].channels) {
    if (ch.node < 0) continue;
    const AnimationSampler& sm = s.animations[0].samplers[size_t(ch.sampler)];
    const auto& in = sm.input;
    const int comps = sm.output.components;
    const bool cubic = sm.interpolation == "CUBICSPLINE";
    const size_t stride = cubic ? 3 : 1;
    size_t k = 0;
    while (k + 1 < in.size() && in[k + 1] <= t) ++k;
    const size_t k1 = std::min(k + 1, in.size() - 1);
    const double u = (k1 == k || sm.interpolation == "STEP") ? 0 : (t - in[k]) / (in[k1] - in[k]);
    std::array<double, 4> v{};
    for (int c = 0; c < comps && c < 4; ++c) {
      const double a = sm.output.data[(k * stride + (cubic ? 1 : 0)) * size_t(comps) + size_t(c)];
      const double b = sm.output.data[(k1 * stride + (cubic ? 1 : 0)) * size_t(comps) + size_t(c)];
      v[size_t(c)] = a + (b - a) * std::clamp(u, 0.0, 1.0);
    }
    Node& n = s.nodes[size_t(ch.node)];
    if (ch.path == "translation") n.translation = {v[0], v[1], v[2]};
    if (ch.path == "scale") n.scale = {v[0], v[1], v[2]};
    if (ch.path == "rotation") {
      const double l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
      n.rotation = {v[0] / l, v[1] / l, v[2] / l, v[3] / l};
    }
    n.hasMatrix = false;
  }
  computeWorldTransforms(s);
}

// Generalized winding number of a triangle soup at q (1 inside, 0 outside).
double winding(const std::vector<std::array<double, 3>>& p, const std::vector<uint32_t>& tris,
               std::array<double, 3> q) {
  double sum = 0;
  for (size_t t = 0; t + 2 < tris.size(); t += 3) {
    double a[3], b[3], c[3];
    for (int k = 0; k < 3; ++k)
      a[k] = p[tris[t]][size_t(k)] - q[size_t(k)], b[k] = p[tris[t + 1]][size_t(k)] - q[size_t(k)],
      c[k] = p[tris[t + 2]][size_t(k)] - q[size_t(k)];
    const double la = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]),
                 lb = std::sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]),
                 lc = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    const double det =
        a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
    const double den = la * lb * lc + (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) * lc +
                       (b[0] * c[0] + b[1] * c[1] + b[2] * c[2]) * la + (c[0] * a[0] + c[1] * a[1] + c[2] * a[2]) * lb;
    sum += 2 * std::atan2(det, den);
  }
  return sum / (4 * M_PI);
}

TEST(OutlineNormalsAssets, SkinnedOutlineNormalsPointOutAfterSkinning) {
  const fs::path assets = test::assetsDir();
  if (assets.empty()) GTEST_SKIP() << "../shared/assets is absent";
  for (const char* rel :
       {"google-draco/testdata/Fox/glTF/Fox.gltf", "google-draco/testdata/CesiumMan/glTF/CesiumMan.gltf"}) {
    SCOPED_TRACE(rel);
    Scene s = loadAsset(assets / rel);
    bakeOutlineNormals(s, {OutlineNormalMode::Object});
    ASSERT_FALSE(s.animations.empty());
    double end = 0;
    for (const auto& sm : s.animations[0].samplers) end = std::max(end, double(sm.input.back()));
    pose(s, 0.37 * end);
    size_t checked = 0, outward = 0, staleOutward = 0;
    for (const Node& node : s.nodes) {
      if (node.mesh < 0 || node.skin < 0) continue;
      const Skin& skin = s.skins[size_t(node.skin)];
      std::vector<M4> joint(skin.joints.size());
      for (size_t j = 0; j < skin.joints.size(); ++j) {
        M4 ibm = kIdentity;
        if (!skin.inverseBindMatrices.empty()) std::copy_n(&skin.inverseBindMatrices[16 * j], 16, ibm.begin());
        joint[j] = multiply(s.nodes[size_t(skin.joints[j])].world, ibm);  // skinned vertices are in world space
      }
      for (const Primitive& p : s.meshes[size_t(node.mesh)].primitives) {
        const Attribute& pos = *p.find("POSITION");
        const Attribute& o = *p.find(kOutlineNormalSemantic);
        const Attribute& js = *p.find("JOINTS_0");
        const Attribute& ws = *p.find("WEIGHTS_0");
        std::vector<std::array<double, 3>> sp(pos.count()), sn(pos.count()), stale(pos.count());
        for (size_t i = 0; i < pos.count(); ++i) {
          M4 m{};
          for (int k = 0; k < 4; ++k) {
            const double w = ws.data[4 * i + size_t(k)];
            const M4& jm = joint[size_t(js.data[4 * i + size_t(k)])];
            for (int e = 0; e < 16; ++e) m[size_t(e)] += w * jm[size_t(e)];
          }
          const M4 inv = inverseAffine(m);
          for (int r = 0; r < 3; ++r) {
            sp[i][size_t(r)] = m[size_t(r)] * pos.data[3 * i] + m[size_t(4 + r)] * pos.data[3 * i + 1] +
                               m[size_t(8 + r)] * pos.data[3 * i + 2] + m[size_t(12 + r)];
            // Normals by the inverse transpose: n' = inv^T n, i.e. row r of n' = column r of inv . n.
            sn[i][size_t(r)] = inv[size_t(4 * r)] * o.data[3 * i] + inv[size_t(4 * r + 1)] * o.data[3 * i + 1] +
                               inv[size_t(4 * r + 2)] * o.data[3 * i + 2];
            stale[i][size_t(r)] = o.data[3 * i + size_t(r)];  // an unskinned object-space normal
          }
        }
        std::vector<uint32_t> tris = p.indices;
        if (!p.hasIndices) {
          tris.resize(pos.count() / 3 * 3);
          std::iota(tris.begin(), tris.end(), 0u);
        }
        double lo = INFINITY, hi = -INFINITY;
        for (const auto& q : sp) lo = std::min(lo, q[1]), hi = std::max(hi, q[1]);
        const double eps = 1e-3 * (hi - lo);
        auto isOut = [&](size_t i, const std::array<double, 3>& n) {
          const double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
          std::array<double, 3> a, b;
          for (int k = 0; k < 3; ++k)
            a[size_t(k)] = sp[i][size_t(k)] + eps * n[size_t(k)] / l,
            b[size_t(k)] = sp[i][size_t(k)] - eps * n[size_t(k)] / l;
          return winding(sp, tris, a) < winding(sp, tris, b);
        };
        for (size_t i = 0; i < pos.count(); i += 3) {  // every third vertex keeps it quick
          ++checked;
          outward += isOut(i, sn[i]);
          staleOutward += isOut(i, stale[i]);
        }
      }
    }
    const double share = double(outward) / double(checked), staleShare = double(staleOutward) / double(checked);
    std::printf("%s: %zu vertices posed; outward %.4f (unskinned normal: %.4f)\n", rel, checked, share, staleShare);
    EXPECT_GT(checked, 500u);
    // Open meshes and thin parts (fingers, ears) keep a few points ambiguous.
    EXPECT_GE(share, 0.97);
    // The check tells a stale (unskinned) normal apart: measured Fox 1.000 vs
    // 0.991, CesiumMan 0.976 vs 0.708 at 37% of animation 0.
    EXPECT_LT(staleShare, share);
  }
}

}  // namespace
}  // namespace toonbake
