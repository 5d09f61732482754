#include "cel_lod_pass.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <set>

#include <fmt/format.h>

#include "cel_ndotl.h"
#include "parallel_for.h"
#include "scene_ops.h"

namespace toonbake {

namespace {

using Vec3 = std::array<double, 3>;

Vec3 transformPoint(const Mat4& m, const Vec3& p) {
  return {m[0] * p[0] + m[4] * p[1] + m[8] * p[2] + m[12], m[1] * p[0] + m[5] * p[1] + m[9] * p[2] + m[13],
          m[2] * p[0] + m[6] * p[1] + m[10] * p[2] + m[14]};
}

// Largest length of the matrix's three axis columns: metres per local unit.
double maxAxisScale(const Mat4& m) {
  double s = 0;
  for (int c = 0; c < 3; ++c)
    s = std::max(s, std::sqrt(m[size_t(4 * c)] * m[size_t(4 * c)] + m[size_t(4 * c + 1)] * m[size_t(4 * c + 1)] +
                              m[size_t(4 * c + 2)] * m[size_t(4 * c + 2)]));
  return s;
}

// Inverse of an affine matrix (last row 0 0 0 1); identity if singular.
Mat4 inverseAffine(const Mat4& m) {
  const double det = determinant3x3(m);
  if (!(std::abs(det) > 1e-300)) return kIdentity;
  Mat4 r = kIdentity;
  auto at = [&](int row, int col) { return m[size_t(col * 4 + row)]; };
  auto cof = [&](int r0, int r1, int c0, int c1) { return at(r0, c0) * at(r1, c1) - at(r0, c1) * at(r1, c0); };
  // inverse(A) = adj(A) / det, adj = transpose of cofactors.
  const double inv[3][3] = {{cof(1, 2, 1, 2), -cof(0, 2, 1, 2), cof(0, 1, 1, 2)},
                            {-cof(1, 2, 0, 2), cof(0, 2, 0, 2), -cof(0, 1, 0, 2)},
                            {cof(1, 2, 0, 1), -cof(0, 2, 0, 1), cof(0, 1, 0, 1)}};
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 3; ++col) r[size_t(col * 4 + row)] = inv[row][col] / det;
  for (int row = 0; row < 3; ++row)
    r[size_t(12 + row)] = -(r[size_t(row)] * m[12] + r[size_t(4 + row)] * m[13] + r[size_t(8 + row)] * m[14]);
  return r;
}

struct Box {
  Vec3 lo = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  bool empty() const { return !(lo[0] <= hi[0]); }
  void add(const Vec3& p) {
    for (size_t k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
  }
  Vec3 center() const { return {(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2}; }
  double radius() const {
    const Vec3 e = {hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]};
    return std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) / 2;
  }
  std::array<Vec3, 8> corners() const {
    std::array<Vec3, 8> c;
    for (int i = 0; i < 8; ++i) c[size_t(i)] = {i & 1 ? hi[0] : lo[0], i & 2 ? hi[1] : lo[1], i & 4 ? hi[2] : lo[2]};
    return c;
  }
};

Box meshBox(const Mesh& mesh) {
  Box b;
  for (const Primitive& p : mesh.primitives)
    if (const Attribute* pos = p.find("POSITION"); pos && pos->components == 3)
      for (size_t i = 0; i + 2 < pos->data.size(); i += 3) b.add({pos->data[i], pos->data[i + 1], pos->data[i + 2]});
  return b;
}

// Mesh space -> world for a skinned node: the bind pose of its first joint.
Mat4 skinnedBindToWorld(const Scene& scene, const Node& node) {
  const Skin& skin = scene.skins[size_t(node.skin)];
  if (skin.joints.empty()) return node.world;
  Mat4 ibm = kIdentity;
  if (skin.inverseBindMatrices.size() >= 16) std::copy_n(skin.inverseBindMatrices.begin(), 16, ibm.begin());
  return multiply(scene.nodes[size_t(skin.joints.front())].world, ibm);
}

Vec3 rotate(const std::array<double, 4>& q, const Vec3& v) {
  // v + 2w(q x v) + 2 q x (q x v)
  const Vec3 u = {q[0], q[1], q[2]};
  const double w = q[3];
  const Vec3 t = {2 * (u[1] * v[2] - u[2] * v[1]), 2 * (u[2] * v[0] - u[0] * v[2]), 2 * (u[0] * v[1] - u[1] * v[0])};
  return {v[0] + w * t[0] + (u[1] * t[2] - u[2] * t[1]), v[1] + w * t[1] + (u[2] * t[0] - u[0] * t[2]),
          v[2] + w * t[2] + (u[0] * t[1] - u[1] * t[0])};
}

// Where one LOD0 node's chain is measured from, and how its units map to metres.
struct NodeFrame {
  Vec3 center{};              // node-local (the runtime's d = |eye - world(center)|)
  double radiusMetres = 0;    // sphere around all of the node's geometry (all instances)
  double metresPerUnit = 1;   // for errors measured in mesh units
  size_t instances = 1;
};

NodeFrame frameOf(const Scene& scene, const Node& node, const Box& box) {
  NodeFrame f;
  const double nodeScale = maxAxisScale(node.world);
  if (node.skin >= 0 && size_t(node.skin) < scene.skins.size()) {
    const Mat4 bind = skinnedBindToWorld(scene, node);
    f.metresPerUnit = maxAxisScale(bind);
    f.center = transformPoint(inverseAffine(node.world), transformPoint(bind, box.center()));
    f.radiusMetres = box.radius() * f.metresPerUnit;
    return f;
  }
  if (node.instanceAttributes.empty()) {
    f.metresPerUnit = nodeScale;
    f.center = box.center();
    f.radiusMetres = box.radius() * nodeScale;
    return f;
  }
  // Instanced: one sphere around every instance (the node's bounds; simpler
  // than the nearest instance, and conservative), errors at the largest instance scale.
  const Attribute *t = nullptr, *r = nullptr, *s = nullptr;
  for (const Attribute& a : node.instanceAttributes) {
    if (a.semantic == "TRANSLATION" && a.components == 3) t = &a;
    if (a.semantic == "ROTATION" && a.components == 4) r = &a;
    if (a.semantic == "SCALE" && a.components == 3) s = &a;
  }
  f.instances = node.instanceAttributes.front().count();
  Box all;
  double maxInstanceScale = 0;
  for (size_t i = 0; i < f.instances; ++i) {
    const Vec3 tr = t ? Vec3{t->data[3 * i], t->data[3 * i + 1], t->data[3 * i + 2]} : Vec3{0, 0, 0};
    const std::array<double, 4> q = r ? std::array<double, 4>{r->data[4 * i], r->data[4 * i + 1], r->data[4 * i + 2], r->data[4 * i + 3]}
                                      : std::array<double, 4>{0, 0, 0, 1};
    const Vec3 sc = s ? Vec3{s->data[3 * i], s->data[3 * i + 1], s->data[3 * i + 2]} : Vec3{1, 1, 1};
    maxInstanceScale = std::max({maxInstanceScale, std::abs(sc[0]), std::abs(sc[1]), std::abs(sc[2])});
    for (const Vec3& c : box.corners()) {
      const Vec3 rs = rotate(q, {c[0] * sc[0], c[1] * sc[1], c[2] * sc[2]});
      all.add({rs[0] + tr[0], rs[1] + tr[1], rs[2] + tr[2]});
    }
  }
  f.metresPerUnit = nodeScale * maxInstanceScale;
  f.center = all.empty() ? box.center() : all.center();
  f.radiusMetres = (all.empty() ? 0 : all.radius()) * nodeScale;
  return f;
}

bool hasKey(const Json& j, const char* key) { return j.is_object() && j.contains(key); }

// The static key light's direction towards the light, world space; false if none.
bool staticKeyLight(const Scene& scene, Vec3& towardsLight, int& lightNode) {
  std::vector<uint8_t> animated(scene.nodes.size(), 0);
  for (const Animation& a : scene.animations)
    for (const AnimationChannel& c : a.channels) {
      if (c.path == "pointer") return false;
      if (c.node >= 0 && size_t(c.node) < animated.size() && c.path != "weights") animated[size_t(c.node)] = 1;
    }
  double best = -1;
  lightNode = -1;
  for (size_t n = 0; n < scene.nodes.size(); ++n) {
    const Node& node = scene.nodes[n];
    if (node.light < 0 || size_t(node.light) >= scene.lights.size()) continue;
    const Light& light = scene.lights[size_t(node.light)];
    if (light.type != "directional") continue;
    bool moves = false;
    for (int a = int(n); a >= 0 && !moves; a = scene.nodes[size_t(a)].parent) moves = animated[size_t(a)];
    if (moves || !(light.intensity > best)) continue;
    best = light.intensity;
    lightNode = int(n);
  }
  if (lightNode < 0) return false;
  const Mat4& w = scene.nodes[size_t(lightNode)].world;
  // The light shines along its node's -Z: the direction towards it is +Z.
  const double len = std::sqrt(w[8] * w[8] + w[9] * w[9] + w[10] * w[10]);
  if (!(len > 0)) return false;
  towardsLight = {w[8] / len, w[9] / len, w[10] / len};
  return true;
}

}  // namespace

ViewRange defaultViewRange(const Scene& scene) {
  Box world;
  forEachDrawnNode(scene, [&](int n) {
    const Node& node = scene.nodes[size_t(n)];
    if (node.mesh < 0 || size_t(node.mesh) >= scene.meshes.size()) return;
    const Box b = meshBox(scene.meshes[size_t(node.mesh)]);
    if (b.empty()) return;
    const Mat4 m = node.skin >= 0 && size_t(node.skin) < scene.skins.size() ? skinnedBindToWorld(scene, node) : node.world;
    if (node.instanceAttributes.empty()) {
      for (const Vec3& c : b.corners()) world.add(transformPoint(m, c));
    } else {
      const NodeFrame f = frameOf(scene, node, b);
      const double r = f.radiusMetres;
      const Vec3 c = transformPoint(m, f.center);
      world.add({c[0] - r, c[1] - r, c[2] - r});
      world.add({c[0] + r, c[1] + r, c[2] + r});
    }
  });
  ViewRange v;
  v.nearMetres = 0.3;
  if (world.empty()) {
    v.farMetres = 2 * v.nearMetres;
    return v;
  }
  const double dx = world.hi[0] - world.lo[0], dy = world.hi[1] - world.lo[1], dz = world.hi[2] - world.lo[2];
  const double up = std::max(1.6, dy - 1.6);
  v.farMetres = std::max(std::sqrt(dx * dx + dz * dz + up * up), 2 * v.nearMetres);
  return v;
}

bool parseViewRange(const std::string& text, double& nearMetres, double& farMetres) {
  const size_t comma = text.find(',');
  if (comma == std::string::npos) return false;
  auto parse = [](std::string_view s, double& out) {
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    return ec == std::errc() && end == s.data() + s.size() && std::isfinite(out);
  };
  double n = 0, f = 0;
  if (!parse(std::string_view(text).substr(0, comma), n) || !parse(std::string_view(text).substr(comma + 1), f)) return false;
  if (!(n >= 0 && f > n)) return false;
  nearMetres = n;
  farMetres = f;
  return true;
}

Json bakeCelLod(Scene& scene, const CelLodOptions& o) {
  computeWorldTransforms(scene);
  const ViewRange range = o.viewNear >= 0 && o.viewFar > o.viewNear ? ViewRange{o.viewNear, o.viewFar} : defaultViewRange(scene);
  const double tanHalf = std::tan(o.screen.fovYRadians / 2);

  Json details = Json::object();
  details["viewRange"] = {{"near", range.nearMetres}, {"far", range.farMetres},
                          {"source", o.viewNear >= 0 && o.viewFar > o.viewNear ? "option" : "scene bounds"}};
  details["display"] = {{"heightPx", o.screen.heightPx}, {"fovYDeg", o.screen.fovYRadians * 180 / M_PI},
                        {"pxThreshold", o.pxThreshold}, {"bandPxThreshold", o.bandPxThreshold}};
  Json skipped = Json::array(), chains = Json::array(), trials = Json::array();
  Vec3 keyLight{};
  int keyLightNode = -1;
  const bool hasKeyLight = staticKeyLight(scene, keyLight, keyLightNode);
  details["staticKeyLight"] = hasKeyLight ? Json(keyLightNode) : Json(nullptr);
  size_t ndotlVertices = 0;

  // Nodes already part of an MSFT_lod chain keep it.
  std::set<int> inChains;
  for (size_t n = 0; n < scene.nodes.size(); ++n) {
    const Json& ext = scene.nodes[n].extensions;
    if (!hasKey(ext, "MSFT_lod")) continue;
    inChains.insert(int(n));
    if (const Json& lod = ext["MSFT_lod"]; lod.is_object() && lod.contains("ids") && lod["ids"].is_array())
      for (const Json& id : lod["ids"])
        if (id.is_number_integer()) inChains.insert(id.get<int>());
  }
  std::vector<std::vector<int>> users(scene.meshes.size());
  forEachDrawnNode(scene, [&](int n) {
    const Node& node = scene.nodes[size_t(n)];
    if (node.mesh < 0 || size_t(node.mesh) >= scene.meshes.size()) return;
    if (inChains.count(n)) {
      skipped.push_back({{"node", n}, {"mesh", node.mesh}, {"reason", "node already has MSFT_lod"}});
      return;
    }
    if (!node.extras.is_null() && !node.extras.is_object()) {
      skipped.push_back({{"node", n}, {"mesh", node.mesh}, {"reason", "node extras is not an object (no room for MSFT_screencoverage)"}});
      return;
    }
    users[size_t(node.mesh)].push_back(n);
  });

  // 1. Per mesh, what its chain is built for (serial: reads the scene).
  struct ChainJob {
    size_t mesh = 0;
    std::vector<NodeFrame> frames;
    LodChainSettings settings;
    bool keyLit = false;
    Direction keyLocal{};
    LodChain chain;
  };
  std::vector<ChainJob> jobs;
  const size_t originalMeshes = scene.meshes.size();
  size_t chainCount = 0, levelMeshes = 0, levelNodes = 0;
  for (size_t m = 0; m < originalMeshes; ++m) {
    if (users[m].empty()) continue;
    const Box box = meshBox(scene.meshes[m]);
    std::vector<NodeFrame> frames;
    LodChainSettings settings;
    settings.nearMetres = range.nearMetres;
    settings.farMetres = range.farMetres;
    settings.pxThreshold = o.pxThreshold;
    settings.bandPxThreshold = o.bandPxThreshold;
    settings.maxLevels = o.maxLevels;
    settings.screen = o.screen;
    settings.threads = o.threads;
    settings.lights = sphereDirections(32);
    settings.bandThresholds = bandThresholds(scene, scene.meshes[m]);
    // One rigid user without instance rotations: its key light, in mesh space (M^T L).
    bool keyLit = false;
    Direction keyLocal{};
    if (hasKeyLight && users[m].size() == 1) {
      const Node& u = scene.nodes[size_t(users[m][0])];
      bool rotatedInstances = false;
      for (const Attribute& a : u.instanceAttributes) rotatedInstances |= a.semantic == "ROTATION";
      if (u.skin < 0 && !rotatedInstances) {
        const Mat4& w = u.world;
        Vec3 l = {w[0] * keyLight[0] + w[1] * keyLight[1] + w[2] * keyLight[2],
                  w[4] * keyLight[0] + w[5] * keyLight[1] + w[6] * keyLight[2],
                  w[8] * keyLight[0] + w[9] * keyLight[1] + w[10] * keyLight[2]};
        const double len = std::sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]);
        if (len > 0) {
          keyLocal = {l[0] / len, l[1] / len, l[2] / len};
          settings.lights = {keyLocal};
          keyLit = true;
        }
      }
    }
    settings.metresPerUnit = 0;
    for (int n : users[m]) {
      frames.push_back(frameOf(scene, scene.nodes[size_t(n)], box));
      settings.metresPerUnit = std::max(settings.metresPerUnit, frames.back().metresPerUnit);
      settings.radiusMetres = std::max(settings.radiusMetres, frames.back().radiusMetres);
    }
    if (!(settings.metresPerUnit > 0) || box.empty()) {
      skipped.push_back({{"mesh", m}, {"meshName", scene.meshes[m].name}, {"reason", "zero scale or no positions"}});
      continue;
    }
    jobs.push_back({m, std::move(frames), std::move(settings), keyLit, keyLocal, {}});
  }

  // 2. The chains, in parallel: one mesh per thread when there are several
  //    (largest first, so one big mesh does not finish last alone), else the
  //    one mesh's measurement uses the threads. Each result goes to its own
  //    slot: the output does not depend on the thread count. Nothing is
  //    appended to scene.meshes until every chain is built.
  std::vector<size_t> order(jobs.size()), size(jobs.size());
  std::iota(order.begin(), order.end(), size_t(0));
  for (size_t i = 0; i < jobs.size(); ++i) size[i] = triangleCount(scene.meshes[jobs[i].mesh]);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return size[a] > size[b]; });
  const int innerThreads = jobs.size() > 1 ? 1 : o.threads;
  parallelFor(order.size(), jobs.size() > 1 ? o.threads : 1, [&](size_t i) {
    ChainJob& job = jobs[order[i]];
    job.settings.threads = innerThreads;
    job.chain = buildLodChain(scene.meshes[job.mesh], job.settings);
  });

  // 3. Level meshes and nodes, in mesh order.
  for (ChainJob& job : jobs) {
    const size_t m = job.mesh;
    const std::vector<NodeFrame>& frames = job.frames;
    const LodChainSettings& settings = job.settings;
    const bool keyLit = job.keyLit;
    const Direction keyLocal = job.keyLocal;
    const LodChain& chain = job.chain;
    const std::string meshName = scene.meshes[m].name;
    for (const LodTrial& t : chain.trials)
      trials.push_back({{"mesh", m}, {"meshName", meshName}, {"simplifier", "meshoptimizer"}, {"level", t.level},
                        {"inputTriangles", chain.levels.front().triangles}, {"triangles", t.triangles},
                        {"targetError", t.targetError * settings.metresPerUnit},
                        {"simplifierError", t.simplifierError * settings.metresPerUnit},
                        {"hausdorffError", t.hausdorff * settings.metresPerUnit}, {"simplifyMs", t.simplifyMs},
                        {"measureMs", t.measureMs}, {"kept", t.kept}});
    if (chain.levels.size() < 2) {
      skipped.push_back({{"mesh", m}, {"meshName", meshName}, {"reason", chain.noChainReason}});
      continue;
    }
    std::map<size_t, int> levelMesh;  // chain level -> scene mesh index
    for (size_t u = 0; u < users[m].size(); ++u) {
      const int n = users[m][u];
      const NodeFrame& f = frames[u];
      LodChainSettings mine = settings;
      mine.metresPerUnit = f.metresPerUnit;
      mine.radiusMetres = f.radiusMetres;
      // This node's switch distances; keep levels while they increase and stay inside the range.
      std::vector<size_t> kept = {0};
      std::vector<double> sw = {0};
      for (size_t k = 1; k < chain.levels.size(); ++k) {
        const double s = switchDistance(chain.levels[k].hausdorff, mine, o.pxThreshold);
        if (!(s < range.farMetres)) break;
        while (kept.size() > 1 && s <= sw.back()) kept.pop_back(), sw.pop_back();
        kept.push_back(k), sw.push_back(s);
      }
      for (size_t i = 1; i + 1 < kept.size();)
        if (sw[i + 1] <= range.nearMetres) kept.erase(kept.begin() + ptrdiff_t(i)), sw.erase(sw.begin() + ptrdiff_t(i));
        else ++i;
      if (kept.size() < 2) {
        skipped.push_back({{"node", n}, {"mesh", m}, {"meshName", meshName}, {"reason", "no level selected within the view range at this node's scale"}});
        continue;
      }
      Json ids = Json::array(), levels = Json::array(), coverage = Json::array(), table = Json::array();
      for (size_t i = 0; i < kept.size(); ++i) {
        const LodLevel& L = chain.levels[kept[i]];
        const double end = i + 1 < kept.size() ? sw[i + 1] : range.farMetres;
        const double errM = L.hausdorff * f.metresPerUnit;
        Json vcd = nullptr, bandPx = nullptr;
        std::string shading = "fragment";
        if (L.band >= 0) {
          const double bandM = L.band * f.metresPerUnit;
          const double d = std::max(o.screen.distanceFor(bandM, o.bandPxThreshold) + f.radiusMetres, sw[i]);
          if (d < end) {
            vcd = d;
            bandPx = o.screen.pixels(bandM, d);
            if (d <= sw[i]) shading = "vertex";
          }
        }
        const double hPx = i == 0 ? 0.0 : o.screen.pixels(errM, sw[i]);
        levels.push_back({{"switchDistance", sw[i]}, {"vertexCelDistance", vcd}, {"shading", shading},
                          {"triangles", L.triangles}, {"vertices", L.vertices}, {"hausdorffError", errM},
                          {"hausdorffErrorPx", hPx}, {"bandErrorPx", bandPx}});
        coverage.push_back(i + 1 < kept.size() ? f.radiusMetres / (sw[i + 1] * tanHalf) : 0.0);
        Json ndotl = nullptr;
        if (o.celNdotl && keyLit && i > 0 && !vcd.is_null()) {
          // Added below once the level mesh exists; measured here against the runtime's N·L.
          ndotl = Json::object();
        }
        table.push_back({{"level", i}, {"triangles", L.triangles}, {"vertices", L.vertices}, {"hausdorffError", errM},
                         {"hausdorffErrorPx", hPx}, {"bandError", L.band >= 0 ? Json(L.band * f.metresPerUnit) : Json(nullptr)},
                         {"bandErrorPx", bandPx}, {"switchDistance", sw[i]}, {"vertexCelDistance", vcd},
                         {"shading", shading}, {"zeroAreaRemoved", L.zeroAreaRemoved}, {"milliseconds", L.milliseconds},
                         {"celNdotl", ndotl}});
        if (i == 0) continue;
        auto [it, added] = levelMesh.try_emplace(kept[i], int(scene.meshes.size()));
        if (added) {
          Mesh copy = chain.levels[kept[i]].mesh;
          copy.name = meshName.empty() ? "" : fmt::format("{}_LOD{}", meshName, kept[i]);
          copy.extensions = scene.meshes[m].extensions;
          copy.extras = scene.meshes[m].extras;
          scene.meshes.push_back(std::move(copy));
          ++levelMeshes;
        }
        if (table.back()["celNdotl"].is_object()) {
          Mesh& lm = scene.meshes[size_t(it->second)];
          const CelNdotlStats st = bakeCelNdotl(lm, keyLocal);
          // The runtime's N·L: normalize(M^-T n) against the world light.
          const Mat4 inv = inverseAffine(scene.nodes[size_t(n)].world);
          double maxErr = 0;
          for (const Primitive& p : lm.primitives) {
            const Attribute* nrm = p.find("NORMAL");
            const Attribute* baked = p.find("_CEL_NDOTL");
            if (!nrm || !baked) continue;
            for (size_t v = 0; v < baked->data.size(); ++v) {
              const double x = nrm->data[3 * v], y = nrm->data[3 * v + 1], z = nrm->data[3 * v + 2];
              const Vec3 wn = {inv[0] * x + inv[1] * y + inv[2] * z, inv[4] * x + inv[5] * y + inv[6] * z,
                               inv[8] * x + inv[9] * y + inv[10] * z};
              const double len = std::sqrt(wn[0] * wn[0] + wn[1] * wn[1] + wn[2] * wn[2]);
              const double exact = len > 0 ? (wn[0] * keyLight[0] + wn[1] * keyLight[1] + wn[2] * keyLight[2]) / len : 0;
              maxErr = std::max(maxErr, std::abs(exact - double(baked->data[v])));
            }
          }
          ndotlVertices += st.vertices;
          table.back()["celNdotl"] = {{"vertices", st.vertices}, {"bytesAdded", 4 * st.vertices},
                                      {"lightingSavedPerDraw", fmt::format("{} per-vertex normalize + N·L", st.vertices)},
                                      {"maxAbsNdotlError", maxErr}, {"primitivesWithoutNormal", st.primitivesWithout}};
        }
        const Node& src = scene.nodes[size_t(n)];
        Node level;
        level.name = src.name.empty() ? "" : fmt::format("{}_LOD{}", src.name, i);
        level.hasMatrix = src.hasMatrix;
        level.matrix = src.matrix;
        level.translation = src.translation;
        level.rotation = src.rotation;
        level.scale = src.scale;
        level.mesh = it->second;
        level.skin = src.skin;
        level.weights = src.weights;
        level.instanceAttributes = src.instanceAttributes;
        if (hasKey(src.extensions, "TOONBAKE_cluster")) level.extensions["TOONBAKE_cluster"] = src.extensions["TOONBAKE_cluster"];
        level.world = src.world;
        ids.push_back(scene.nodes.size());
        scene.nodes.push_back(std::move(level));
        ++levelNodes;
      }
      Node& node = scene.nodes[size_t(n)];
      if (!node.extensions.is_object()) node.extensions = Json::object();
      node.extensions["MSFT_lod"] = {{"ids", ids}};
      node.extensions["TOONBAKE_lod"] = {{"center", {f.center[0], f.center[1], f.center[2]}},
                                         {"radius", f.radiusMetres / std::max(maxAxisScale(node.world), 1e-300)},
                                         {"levels", levels}};
      if (node.extras.is_null()) node.extras = Json::object();
      node.extras["MSFT_screencoverage"] = coverage;
      ++chainCount;
      chains.push_back({{"node", n}, {"nodeName", node.name}, {"mesh", m}, {"meshName", meshName},
                        {"instances", f.instances}, {"radiusMetres", f.radiusMetres},
                        {"bandLights", keyLit ? "static key light" : "32 directions"}, {"levels", table}});
    }
  }
  details["chains"] = chains;
  details["skipped"] = skipped;
  details["trials"] = trials;
  details["totals"] = {{"chains", chainCount}, {"levelMeshes", levelMeshes}, {"levelNodes", levelNodes},
                       {"celNdotlVertices", ndotlVertices}};
  return details;
}

std::string celLodTrialsCsv(const Json& details) {
  std::string csv = "mesh,meshName,simplifier,level,inputTriangles,triangles,targetError_m,simplifierError_m,hausdorffError_m,simplifyMs,measureMs,kept\n";
  if (!details.contains("trials")) return csv;
  for (const Json& t : details["trials"]) {
    std::string name = t["meshName"].get<std::string>();
    std::replace(name.begin(), name.end(), ',', ' ');
    std::replace(name.begin(), name.end(), '"', ' ');
    csv += fmt::format("{},{},{},{},{},{},{:.9g},{:.9g},{:.9g},{:.3f},{:.3f},{}\n", t["mesh"].get<size_t>(), name,
                       t["simplifier"].get<std::string>(), t["level"].get<int>(), t["inputTriangles"].get<size_t>(),
                       t["triangles"].get<size_t>(), t["targetError"].get<double>(), t["simplifierError"].get<double>(),
                       t["hausdorffError"].get<double>(), t["simplifyMs"].get<double>(), t["measureMs"].get<double>(),
                       t["kept"].get<bool>() ? 1 : 0);
  }
  return csv;
}

}  // namespace toonbake
