#include "mesh/cel_lod_pass.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <optional>
#include <set>
#include <unordered_map>

#include <fmt/format.h>

#include "mesh/cel_ndotl.h"
#include "mesh/similar_copy.h"
#include "mesh/similar_part.h"
#include "scene/math.h"
#include "scene/parallel_for.h"
#include "scene/scene_ops.h"

namespace toonbake {

namespace {

using glm::dvec3;

// This pass's boxes start at +-infinity, not at Aabb's +-1e300: a coordinate
// of +-inf then still bounds itself, as it always has here.
Aabb emptyBox() { return {dvec3(HUGE_VAL), dvec3(-HUGE_VAL)}; }
// Half the diagonal: the bounding sphere about the centre.
double radius(const Aabb& b) { return glm::length(b.size()) / 2; }

Aabb meshBox(const Mesh& mesh) {
  Aabb b = emptyBox();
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

// Not glm::rotate / dquat * dvec3: they evaluate the product in another order.
dvec3 rotate(const std::array<double, 4>& q, const dvec3& v) {
  // v + 2w(q x v) + 2 q x (q x v)
  const dvec3 u = {q[0], q[1], q[2]};
  const double w = q[3];
  const dvec3 t = 2.0 * glm::cross(u, v);
  return v + w * t + glm::cross(u, t);
}

// Where one LOD0 node's chain is measured from, and how its units map to metres.
struct NodeFrame {
  dvec3 center{0.0};         // node-local (the runtime's d = |eye - world(center)|)
  double radiusMetres = 0;   // sphere around all of the node's geometry (all instances)
  double metresPerUnit = 1;  // for errors measured in mesh units
  size_t instances = 1;
};

NodeFrame frameOf(const Scene& scene, const Node& node, const Aabb& box) {
  NodeFrame f;
  const double nodeScale = maxAxisScale(node.world);
  if (node.skin >= 0 && size_t(node.skin) < scene.skins.size()) {
    const Mat4 bind = skinnedBindToWorld(scene, node);
    f.metresPerUnit = maxAxisScale(bind);
    f.center = transformPoint(inverseAffine(toGlm(node.world)), transformPoint(bind, box.center()));
    f.radiusMetres = radius(box) * f.metresPerUnit;
    return f;
  }
  if (node.instanceAttributes.empty()) {
    f.metresPerUnit = nodeScale;
    f.center = box.center();
    f.radiusMetres = radius(box) * nodeScale;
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
  Aabb all = emptyBox();
  double maxInstanceScale = 0;
  for (size_t i = 0; i < f.instances; ++i) {
    const dvec3 tr = t ? dvec3{t->data[3 * i], t->data[3 * i + 1], t->data[3 * i + 2]} : dvec3{0, 0, 0};
    const std::array<double, 4> q =
        r ? std::array<double, 4>{r->data[4 * i], r->data[4 * i + 1], r->data[4 * i + 2], r->data[4 * i + 3]}
          : std::array<double, 4>{0, 0, 0, 1};
    const dvec3 sc = s ? dvec3{s->data[3 * i], s->data[3 * i + 1], s->data[3 * i + 2]} : dvec3{1, 1, 1};
    maxInstanceScale = std::max({maxInstanceScale, std::abs(sc[0]), std::abs(sc[1]), std::abs(sc[2])});
    for (const dvec3& c : box.corners()) all.add(rotate(q, c * sc) + tr);
  }
  f.metresPerUnit = nodeScale * maxInstanceScale;
  f.center = all.empty() ? box.center() : all.center();
  f.radiusMetres = (all.empty() ? 0 : radius(all)) * nodeScale;
  return f;
}

bool hasKey(const Json& j, const char* key) { return j.is_object() && j.contains(key); }

// The static key light's direction towards the light, world space; false if none.
bool staticKeyLight(const Scene& scene, dvec3& towardsLight, int& lightNode) {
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
  // The light shines along its node's -Z: the direction towards it is +Z.
  const dvec3 z(toGlm(scene.nodes[size_t(lightNode)].world)[2]);
  const double len = glm::length(z);
  if (!(len > 0)) return false;
  towardsLight = z / len;
  return true;
}

}  // namespace

ViewRange defaultViewRange(const Scene& scene) {
  Aabb world = emptyBox();
  forEachDrawnNode(scene, [&](int n) {
    const Node& node = scene.nodes[size_t(n)];
    if (node.mesh < 0 || size_t(node.mesh) >= scene.meshes.size()) return;
    const Aabb b = meshBox(scene.meshes[size_t(node.mesh)]);
    if (b.empty()) return;
    const Mat4 m =
        node.skin >= 0 && size_t(node.skin) < scene.skins.size() ? skinnedBindToWorld(scene, node) : node.world;
    if (node.instanceAttributes.empty()) {
      for (const dvec3& c : b.corners()) world.add(transformPoint(m, c));
    } else {
      const NodeFrame f = frameOf(scene, node, b);
      const double r = f.radiusMetres;
      const dvec3 c = transformPoint(m, f.center);
      world.add(c - r);
      world.add(c + r);
    }
  });
  ViewRange v;
  v.nearMetres = 0.3;
  if (world.empty()) {
    v.farMetres = 2 * v.nearMetres;
    return v;
  }
  const dvec3 d = world.size();
  const double dx = d.x, dy = d.y, dz = d.z;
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
  if (!parse(std::string_view(text).substr(0, comma), n) || !parse(std::string_view(text).substr(comma + 1), f))
    return false;
  if (!(n >= 0 && f > n)) return false;
  nearMetres = n;
  farMetres = f;
  return true;
}

namespace {

// What one mesh's chain is built for, then the chain (built in parallel).
struct ChainJob {
  size_t mesh = 0;
  std::vector<NodeFrame> frames;
  LodChainSettings settings;
  bool keyLit = false;
  Direction keyLocal{};
  LodChain chain;
  int sameChainAs = -1;  // the job whose chain this one copies (same chain input)
  int copyOf = -1;     // the job whose chain this one carries (its mesh a similar copy of that one's)
  SimilarCopy copy;    // the similarity's scale and deviation
  int partOf = -1;     // the job whose chain this one carries to a part of its mesh (similar_part.h)
  SimilarPart part;
};

// The drawn nodes of each mesh that may get a chain. Nodes already part of an
// MSFT_lod chain keep it; a node whose extras are not an object has no room
// for MSFT_screencoverage. Both are reported in `skipped`.
std::vector<std::vector<int>> chainUsers(const Scene& scene, Json& skipped) {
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
      skipped.push_back({{"node", n},
                         {"mesh", node.mesh},
                         {"reason", "node extras is not an object (no room for MSFT_screencoverage)"}});
      return;
    }
    users[size_t(node.mesh)].push_back(n);
  });
  return users;
}

// Mesh m's chain settings and its users' frames (serial: reads the scene);
// false, with the reason in `skipped`, when the mesh cannot have a chain.
bool planChain(const Scene& scene, size_t m, const std::vector<int>& users, const ViewRange& range,
               const CelLodOptions& o, bool hasKeyLight, const dvec3& keyLight, Json& skipped, ChainJob& job) {
  const Aabb box = meshBox(scene.meshes[m]);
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
  if (hasKeyLight && users.size() == 1) {
    const Node& u = scene.nodes[size_t(users[0])];
    bool rotatedInstances = false;
    for (const Attribute& a : u.instanceAttributes) rotatedInstances |= a.semantic == "ROTATION";
    if (u.skin < 0 && !rotatedInstances) {
      const dvec3 l = glm::transpose(glm::dmat3(toGlm(u.world))) * keyLight;
      const double len = glm::length(l);
      if (len > 0) {
        const dvec3 k = l / len;
        keyLocal = {k.x, k.y, k.z};
        settings.lights = {keyLocal};
        keyLit = true;
      }
    }
  }
  settings.metresPerUnit = 0;
  for (int n : users) {
    frames.push_back(frameOf(scene, scene.nodes[size_t(n)], box));
    settings.metresPerUnit = std::max(settings.metresPerUnit, frames.back().metresPerUnit);
    settings.radiusMetres = std::max(settings.radiusMetres, frames.back().radiusMetres);
  }
  if (!(settings.metresPerUnit > 0) || box.empty()) {
    skipped.push_back({{"mesh", m}, {"meshName", scene.meshes[m].name}, {"reason", "zero scale or no positions"}});
    return false;
  }
  job = ChainJob{};
  job.mesh = m;
  job.frames = std::move(frames);
  job.settings = std::move(settings);
  job.keyLit = keyLit;
  job.keyLocal = keyLocal;
  return true;
}

// The chains, in parallel: one mesh per thread when there are several
// (largest first, so one big mesh does not finish last alone), else the one
// mesh's measurement uses the threads. A mesh whose chain input equals an
// earlier job's (lod_chain.h: the same geometry and settings, as batching
// leaves copies of one part in many clusters) uses that chain instead of
// building it again (sameChainAs: it reads that job's chain). Each result
// goes to its own slot: the output does not depend on the thread count.
// Nothing is appended to scene.meshes until every chain is built.
void buildChains(const Scene& scene, std::vector<ChainJob>& jobs, int threads) {
  // The inputs' hashes in parallel (every attribute's bits: 16 ms of the
  // fixture at scale 10 on one thread), matched in job order.
  std::vector<uint64_t> inputHash(jobs.size());
  parallelFor(jobs.size(), threads,
              [&](size_t i) { inputHash[i] = chainInputHash(scene.meshes[jobs[i].mesh], jobs[i].settings); });
  std::unordered_map<uint64_t, std::vector<size_t>> byInput;
  std::vector<size_t> order;
  for (size_t i = 0; i < jobs.size(); ++i) {
    const Mesh& mesh = scene.meshes[jobs[i].mesh];
    std::vector<size_t>& same = byInput[inputHash[i]];
    for (size_t j : same)
      if (sameChainInput(mesh, jobs[i].settings, scene.meshes[jobs[j].mesh], jobs[j].settings)) {
        jobs[i].sameChainAs = int(j);
        break;
      }
    if (jobs[i].sameChainAs >= 0) continue;
    same.push_back(i);
    order.push_back(i);
  }
  // Similar copies (similar_copy.h): a mesh that is an earlier chain's mesh
  // turned, moved and scaled uniformly gets that chain carried over instead
  // of its own (lod_chain.h, carryChain).
  std::vector<uint64_t> shapeHash(jobs.size(), 0);
  parallelFor(order.size(), threads,
              [&](size_t k) { shapeHash[order[k]] = similarShapeHash(scene.meshes[jobs[order[k]].mesh]); });
  std::unordered_map<uint64_t, std::vector<size_t>> byShape;
  std::vector<size_t> own, carried;
  for (size_t i : order) {
    for (size_t j : byShape[shapeHash[i]]) {
      if (!sameChainChoices(jobs[j].settings, jobs[i].settings)) continue;
      if (const std::optional<SimilarCopy> copy =
              similarCopy(scene.meshes[jobs[j].mesh], scene.meshes[jobs[i].mesh], carryTolerance(jobs[i].settings))) {
        jobs[i].copyOf = int(j);
        jobs[i].copy = *copy;
        break;
      }
    }
    if (jobs[i].copyOf >= 0) {
      carried.push_back(i);
      continue;
    }
    byShape[shapeHash[i]].push_back(i);
    own.push_back(i);
  }
  // Similar parts (similar_part.h): a mesh holding a similar copy of all of
  // an earlier chain's mesh, at least half its triangles and at least
  // kPartTriangles (a smaller chain costs less than the search), among
  // triangles of its own, carries that chain and simplifies only its own
  // triangles (lod_chain.h, carryChainToPart).
  constexpr size_t kPartTriangles = 4096;
  std::vector<size_t> size(jobs.size());
  for (size_t i : own) size[i] = triangleCount(scene.meshes[jobs[i].mesh]);
  // Smaller meshes first: each mesh's candidates are decided before it.
  std::stable_sort(own.begin(), own.end(), [&](size_t a, size_t b) { return size[a] < size[b]; });
  std::vector<MeshComponents> components(jobs.size());
  parallelFor(own.size(), threads, [&](size_t k) {
    if (size[own[k]] >= kPartTriangles) components[own[k]] = meshComponents(scene.meshes[jobs[own[k]].mesh]);
  });
  order.clear();
  std::vector<size_t> parts;
  for (size_t i : own) {
    for (size_t j : order) {
      if (size[j] < kPartTriangles || !(2 * size[j] >= size[i] && size[j] < size[i]) ||
          !sameChainChoices(jobs[j].settings, jobs[i].settings))
        continue;
      if (std::optional<SimilarPart> part = similarPart(scene.meshes[jobs[j].mesh], components[j],
                                                        scene.meshes[jobs[i].mesh], components[i],
                                                        carryTolerance(jobs[i].settings))) {
        jobs[i].partOf = int(j);
        jobs[i].part = std::move(*part);
        break;
      }
    }
    (jobs[i].partOf >= 0 ? parts : order).push_back(i);
  }
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return size[a] > size[b]; });
  const int innerThreads = order.size() > 1 ? 1 : threads;
  parallelFor(order.size(), order.size() > 1 ? threads : 1, [&](size_t i) {
    ChainJob& job = jobs[order[i]];
    job.settings.threads = innerThreads;
    job.chain = buildLodChain(scene.meshes[job.mesh], job.settings);
  });
  // A chain that cannot be carried closely enough is built after all.
  parallelFor(parts.size(), threads, [&](size_t k) {
    ChainJob& job = jobs[parts[k]];
    job.settings.threads = 1;
    const ChainJob& from = jobs[size_t(job.partOf)];
    if (std::optional<LodChain> chain = carryChainToPart(from.chain, scene.meshes[from.mesh], scene.meshes[job.mesh],
                                                         job.part, job.settings)) {
      job.chain = std::move(*chain);
    } else {
      job.partOf = -1;
      job.chain = buildLodChain(scene.meshes[job.mesh], job.settings);
    }
  });
  parallelFor(carried.size(), threads, [&](size_t k) {
    ChainJob& job = jobs[carried[k]];
    if (std::optional<LodChain> chain = carryChain(jobs[size_t(job.copyOf)].chain, scene.meshes[job.mesh],
                                                   job.copy.scale, job.copy.deviation, job.settings)) {
      job.chain = std::move(*chain);
    } else {
      job.copyOf = -1;
      job.settings.threads = 1;
      job.chain = buildLodChain(scene.meshes[job.mesh], job.settings);
    }
  });
}

// One node's levels: their chain indices and switch distances. Levels are
// kept while their switch distances increase and stay inside the view range;
// a level whose successor already switches in before the near distance is
// never seen and is dropped.
void selectLevels(const LodChain& chain, const LodChainSettings& mine, const ViewRange& range, double pxThreshold,
                  std::vector<size_t>& kept, std::vector<double>& sw) {
  kept = {0};
  sw = {0};
  for (size_t k = 1; k < chain.levels.size(); ++k) {
    const double s = switchDistance(chain.levels[k].hausdorff, mine, pxThreshold);
    if (!(s < range.farMetres)) break;
    while (kept.size() > 1 && s <= sw.back()) kept.pop_back(), sw.pop_back();
    kept.push_back(k), sw.push_back(s);
  }
  for (size_t i = 1; i + 1 < kept.size();)
    if (sw[i + 1] <= range.nearMetres) kept.erase(kept.begin() + ptrdiff_t(i)), sw.erase(sw.begin() + ptrdiff_t(i));
    else ++i;
}

// Bakes _CEL_NDOTL into a level mesh and measures it against the runtime's
// N·L (normalize(M^-T n) against the world light) for the node that draws it.
Json bakeAndMeasureCelNdotl(Mesh& lm, const Direction& keyLocal, const Node& node, const dvec3& keyLight,
                            size_t& ndotlVertices) {
  const CelNdotlStats st = bakeCelNdotl(lm, keyLocal);
  const glm::dmat3 invT = glm::transpose(glm::dmat3(inverseAffine(toGlm(node.world))));
  double maxErr = 0;
  for (const Primitive& p : lm.primitives) {
    const Attribute* nrm = p.find("NORMAL");
    const Attribute* baked = p.find("_CEL_NDOTL");
    if (!nrm || !baked) continue;
    for (size_t v = 0; v < baked->data.size(); ++v) {
      const dvec3 wn = invT * dvec3(nrm->data[3 * v], nrm->data[3 * v + 1], nrm->data[3 * v + 2]);
      const double len = glm::length(wn);
      const double exact = len > 0 ? glm::dot(wn, keyLight) / len : 0;
      maxErr = std::max(maxErr, std::abs(exact - double(baked->data[v])));
    }
  }
  ndotlVertices += st.vertices;
  return {{"vertices", st.vertices},
          {"bytesAdded", 4 * st.vertices},
          {"lightingSavedPerDraw", fmt::format("{} per-vertex normalize + N·L", st.vertices)},
          {"maxAbsNdotlError", maxErr},
          {"primitivesWithoutNormal", st.primitivesWithout}};
}

// The node that draws level `level` of `src`: the same transform, skin,
// weights, instances and cluster bounds, with the level's mesh.
Node levelNodeOf(const Node& src, size_t level, int mesh) {
  Node node;
  node.name = src.name.empty() ? "" : fmt::format("{}_LOD{}", src.name, level);
  node.hasMatrix = src.hasMatrix;
  node.matrix = src.matrix;
  node.translation = src.translation;
  node.rotation = src.rotation;
  node.scale = src.scale;
  node.mesh = mesh;
  node.skin = src.skin;
  node.weights = src.weights;
  node.instanceAttributes = src.instanceAttributes;
  if (hasKey(src.extensions, "TOONBAKE_cluster"))
    node.extensions["TOONBAKE_cluster"] = src.extensions["TOONBAKE_cluster"];
  node.world = src.world;
  return node;
}

}  // namespace

Json bakeCelLod(Scene& scene, const CelLodOptions& o) {
  computeWorldTransforms(scene);
  const ViewRange range =
      o.viewNear >= 0 && o.viewFar > o.viewNear ? ViewRange{o.viewNear, o.viewFar} : defaultViewRange(scene);
  const double tanHalf = std::tan(o.screen.fovYRadians / 2);

  Json details = Json::object();
  details["viewRange"] = {{"near", range.nearMetres},
                          {"far", range.farMetres},
                          {"source", o.viewNear >= 0 && o.viewFar > o.viewNear ? "option" : "scene bounds"}};
  details["display"] = {{"heightPx", o.screen.heightPx},
                        {"fovYDeg", o.screen.fovYRadians * 180 / M_PI},
                        {"pxThreshold", o.pxThreshold},
                        {"bandPxThreshold", o.bandPxThreshold}};
  Json skipped = Json::array(), chains = Json::array(), trials = Json::array();
  dvec3 keyLight{0.0};
  int keyLightNode = -1;
  const bool hasKeyLight = staticKeyLight(scene, keyLight, keyLightNode);
  details["staticKeyLight"] = hasKeyLight ? Json(keyLightNode) : Json(nullptr);
  size_t ndotlVertices = 0;

  const std::vector<std::vector<int>> users = chainUsers(scene, skipped);

  // 1. Per mesh, what its chain is built for; 2. the chains, in parallel.
  std::vector<ChainJob> jobs;
  const size_t originalMeshes = scene.meshes.size();
  size_t chainCount = 0, levelMeshes = 0, levelNodes = 0, chainsCopied = 0, chainsCarried = 0, partsCarried = 0;
  for (size_t m = 0; m < originalMeshes; ++m) {
    if (users[m].empty()) continue;
    ChainJob job;
    if (planChain(scene, m, users[m], range, o, hasKeyLight, keyLight, skipped, job)) jobs.push_back(std::move(job));
  }
  buildChains(scene, jobs, o.threads);

  // 3. Level meshes and nodes, in mesh order. Each level's mesh (an index
  // list over its LOD0's streams, which it copies) is made first, in
  // parallel, for every level of every chain; a level no node selects is
  // dropped unused.
  std::vector<std::vector<Mesh>> levelMeshesOf(jobs.size());
  parallelFor(jobs.size(), o.threads, [&](size_t j) {
    const ChainJob& job = jobs[j];
    const LodChain& chain = job.sameChainAs >= 0 ? jobs[size_t(job.sameChainAs)].chain : job.chain;
    for (size_t k = 1; chain.levels.size() >= 2 && k < chain.levels.size(); ++k)
      levelMeshesOf[j].push_back(indexLod0Streams(scene.meshes[job.mesh], chain.levels[k]));
  });
  for (size_t j = 0; j < jobs.size(); ++j) {
    ChainJob& job = jobs[j];
    const size_t m = job.mesh;
    const std::vector<NodeFrame>& frames = job.frames;
    const LodChainSettings& settings = job.settings;
    const bool keyLit = job.keyLit;
    const Direction keyLocal = job.keyLocal;
    // A mesh with the same chain input reads the earlier job's chain, and
    // lists no trials: it tried nothing.
    const bool shared = job.sameChainAs >= 0;
    const LodChain& chain = shared ? jobs[size_t(job.sameChainAs)].chain : job.chain;
    // A carried chain (a similar copy's) names the mesh it came from too.
    const int sharedFrom = shared              ? int(jobs[size_t(job.sameChainAs)].mesh)
                           : job.copyOf >= 0 ? int(jobs[size_t(job.copyOf)].mesh)
                           : job.partOf >= 0 ? int(jobs[size_t(job.partOf)].mesh)
                                             : -1;
    const std::string meshName = scene.meshes[m].name;
    if (job.copyOf >= 0) ++chainsCarried;
    if (job.partOf >= 0) ++partsCarried;
    if (shared) ++chainsCopied;
    else
      for (const LodTrial& t : chain.trials)
        trials.push_back({{"mesh", m},
                          {"meshName", meshName},
                          {"simplifier", "meshoptimizer"},
                          {"level", t.level},
                          {"inputTriangles", chain.levels.front().triangles},
                          {"triangles", t.triangles},
                          {"targetError", t.targetError * settings.metresPerUnit},
                          {"simplifierError", t.simplifierError * settings.metresPerUnit},
                          {"hausdorffError", t.hausdorff * settings.metresPerUnit},
                          {"simplifyMs", t.simplifyMs},
                          {"measureMs", t.measureMs},
                          {"kept", t.kept}});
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
      std::vector<size_t> kept;
      std::vector<double> sw;
      selectLevels(chain, mine, range, o.pxThreshold, kept, sw);
      if (kept.size() < 2) {
        skipped.push_back({{"node", n},
                           {"mesh", m},
                           {"meshName", meshName},
                           {"reason", "no level selected within the view range at this node's scale"}});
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
        levels.push_back({{"switchDistance", sw[i]},
                          {"vertexCelDistance", vcd},
                          {"shading", shading},
                          {"triangles", L.triangles},
                          {"vertices", L.vertices},
                          {"hausdorffError", errM},
                          {"hausdorffErrorPx", hPx},
                          {"bandErrorPx", bandPx}});
        coverage.push_back(i + 1 < kept.size() ? f.radiusMetres / (sw[i + 1] * tanHalf) : 0.0);
        Json ndotl = nullptr;
        if (o.celNdotl && keyLit && i > 0 && !vcd.is_null()) {
          // Added below once the level mesh exists; measured here against the runtime's N·L.
          ndotl = Json::object();
        }
        table.push_back({{"level", i},
                         {"triangles", L.triangles},
                         {"vertices", L.vertices},
                         {"hausdorffError", errM},
                         {"hausdorffErrorPx", hPx},
                         {"bandError", L.band >= 0 ? Json(L.band * f.metresPerUnit) : Json(nullptr)},
                         {"bandErrorPx", bandPx},
                         {"switchDistance", sw[i]},
                         {"vertexCelDistance", vcd},
                         {"shading", shading},
                         {"zeroAreaRemoved", L.zeroAreaRemoved},
                         {"milliseconds", sharedFrom >= 0 ? 0.0 : L.milliseconds},
                         {"celNdotl", ndotl}});
        if (i == 0) continue;
        auto [it, added] = levelMesh.try_emplace(kept[i], int(scene.meshes.size()));
        if (added) {
          Mesh copy = std::move(levelMeshesOf[j][kept[i] - 1]);
          copy.name = meshName.empty() ? "" : fmt::format("{}_LOD{}", meshName, kept[i]);
          copy.extensions = scene.meshes[m].extensions;
          copy.extras = scene.meshes[m].extras;
          scene.meshes.push_back(std::move(copy));
          ++levelMeshes;
        }
        if (table.back()["celNdotl"].is_object()) {
          table.back()["celNdotl"] = bakeAndMeasureCelNdotl(scene.meshes[size_t(it->second)], keyLocal,
                                                            scene.nodes[size_t(n)], keyLight, ndotlVertices);
        }
        Node level = levelNodeOf(scene.nodes[size_t(n)], i, it->second);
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
      chains.push_back({{"node", n},
                        {"nodeName", node.name},
                        {"mesh", m},
                        {"meshName", meshName},
                        {"instances", f.instances},
                        {"radiusMetres", f.radiusMetres},
                        {"bandLights", keyLit ? "static key light" : "32 directions"},
                        {"chainOfMesh", sharedFrom >= 0 ? Json(sharedFrom) : Json(nullptr)},
                        {"similarCopy", job.copyOf >= 0 ? Json{{"scale", job.copy.scale},
                                                                {"deviation", job.copy.deviation * f.metresPerUnit}}
                                        : job.partOf >= 0
                                            ? Json{{"scale", job.part.copy.scale},
                                                   {"deviation", job.part.copy.deviation * f.metresPerUnit},
                                                   {"extraTriangles", job.part.extraTriangles}}
                                            : Json(nullptr)},
                        {"levels", table}});
    }
  }
  details["chains"] = chains;
  details["skipped"] = skipped;
  details["trials"] = trials;
  details["totals"] = {{"chains", chainCount},
                       {"levelMeshes", levelMeshes},
                       {"levelNodes", levelNodes},
                       {"meshesWithACopiedChain", chainsCopied},
                       {"meshesWithACarriedChain", chainsCarried},
                       {"meshesWithACarriedPart", partsCarried},
                       {"celNdotlVertices", ndotlVertices}};
  return details;
}

std::string celLodTrialsCsv(const Json& details) {
  std::string csv =
      "mesh,meshName,simplifier,level,inputTriangles,triangles,targetError_m,simplifierError_m,hausdorffError_m,"
      "simplifyMs,measureMs,kept\n";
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
