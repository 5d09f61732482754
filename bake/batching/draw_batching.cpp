#include "bake/batching/draw_batching.h"

#include <cmath>

#include <fmt/format.h>

#include "bake/batching/frame_cost.h"
#include "material/toon_materials.h"
#include "scene/inspect.h"
#include "scene/parallel_for.h"
#include "scene/scene_ops.h"

namespace toonbake {

Json RuleTally::toJson() const {
  Json b = Json::object();
  for (const auto& [reason, count] : blocked) b[reason] = count;
  return {{"took", took}, {"blocked", b}};
}

bool isBlended(const Scene& scene, const Primitive& p) {
  return p.material >= 0 && size_t(p.material) < scene.materials.size() &&
         scene.materials[size_t(p.material)].alphaMode == AlphaMode::Blend;
}

Aabb nodeWorldBounds(const Scene& scene, const Node& node) {
  Aabb box;
  if (node.mesh < 0) return box;
  for (const Primitive& p : scene.meshes[size_t(node.mesh)].primitives)
    box.add(transformBounds(positionBounds(p), node.world));
  return box;
}

std::array<double, 3> floatExact(const glm::dvec3& p) {
  return {double(float(p.x)), double(float(p.y)), double(float(p.z))};
}

int addRootNode(Scene& scene, const std::string& name, const std::array<double, 3>& origin) {
  Node n;
  n.name = name;
  n.translation = origin;
  n.world = kIdentity;
  n.world[12] = origin[0];
  n.world[13] = origin[1];
  n.world[14] = origin[2];
  const int index = int(scene.nodes.size());
  scene.nodes.push_back(std::move(n));
  const int s = drawnSceneIndex(scene);
  if (s >= 0) scene.scenes[size_t(s)].nodes.push_back(index);
  return index;
}

void setClusterBounds(Node& node, const Aabb& b) {
  if (!node.extensions.is_object()) node.extensions = Json::object();
  Json mn = Json::array(), mx = Json::array();
  for (int i = 0; i < 3; ++i) {
    mn.push_back(double(float(b.min[i])));
    mx.push_back(double(float(b.max[i])));
  }
  node.extensions[kClusterExtension] = {{"bounds", {{"min", mn}, {"max", mx}}}};
}

namespace {

// Removes the meshes batching left unused (drawn by a node before, by none
// now), renumbering Node::mesh. Meshes no node used in the source stay (a mesh
// library); nothing is removed when root extensions or pointer channels may
// index meshes.
int removeUnusedMeshes(Scene& scene, const std::vector<bool>& usedBefore) {
  if (hasRootExtensions(scene) || animatesThroughPointers(scene)) return 0;
  std::vector<bool> used(scene.meshes.size(), false);
  for (const Node& n : scene.nodes)
    if (n.mesh >= 0) used[size_t(n.mesh)] = true;
  for (size_t i = 0; i < scene.meshes.size(); ++i)
    if (i >= usedBefore.size() || !usedBefore[i]) used[i] = true;  // new, or never used: keep
  const size_t before = scene.meshes.size();
  const std::vector<int> remap = keepMarked(scene.meshes, used);
  const int removed = int(before - scene.meshes.size());
  for (Node& n : scene.nodes)
    if (n.mesh >= 0) n.mesh = remap[size_t(n.mesh)];
  return removed;
}

constexpr int kFrameCostViews = 32;

// Removes the nodes batching emptied (they drew a mesh before and now draw
// nothing, with no children, camera, light, skin, weights, extensions or
// extras, and nothing refers to them), renumbering every node reference.
// Nodes that were empty in the source stay: an engine may look them up by name.
// Skipped when root extensions or KHR_animation_pointer may index nodes.
int removeEmptiedNodes(Scene& scene, const std::vector<bool>& hadMesh) {
  if (hasRootExtensions(scene) || animatesThroughPointers(scene)) return 0;
  const size_t n = scene.nodes.size();
  std::vector<bool> referenced(n, false);
  for (const Skin& s : scene.skins) {
    for (int j : s.joints) referenced[size_t(j)] = true;
    if (s.skeleton >= 0) referenced[size_t(s.skeleton)] = true;
  }
  for (const Animation& a : scene.animations)
    for (const AnimationChannel& c : a.channels)
      if (c.node >= 0) referenced[size_t(c.node)] = true;
  std::vector<bool> keep(n, true);
  for (size_t i = 0; i < n; ++i) {
    const Node& node = scene.nodes[i];
    keep[i] = !(i < hadMesh.size() && hadMesh[i] && node.mesh < 0 && node.children.empty() && node.camera < 0 &&
                node.light < 0 && node.skin < 0 && node.weights.empty() && node.instanceAttributes.empty() &&
                (node.extensions.is_null() || node.extensions.empty()) &&
                (node.extras.is_null() || node.extras.empty()) && !referenced[i]);
  }
  const std::vector<int> remap = keepMarked(scene.nodes, keep);
  const int removed = int(n - scene.nodes.size());
  if (removed == 0) return 0;
  auto renumber = [&](std::vector<int>& list) {
    std::vector<int> out;
    for (int i : list)
      if (remap[size_t(i)] >= 0) out.push_back(remap[size_t(i)]);
    list = std::move(out);
  };
  for (Node& node : scene.nodes) {
    if (node.parent >= 0) node.parent = remap[size_t(node.parent)];
    renumber(node.children);
    if (!node.extensions.is_object()) continue;
    auto lod = node.extensions.find("MSFT_lod");
    if (lod == node.extensions.end() || !lod->is_object()) continue;
    auto ids = lod->find("ids");
    if (ids == lod->end() || !ids->is_array()) continue;
    for (Json& id : *ids)
      if (id.is_number_integer() && id.get<int64_t>() >= 0 && size_t(id.get<int64_t>()) < n)
        id = remap[size_t(id.get<int64_t>())];
  }
  for (SceneRoot& root : scene.scenes) renumber(root.nodes);
  for (Skin& s : scene.skins) {
    for (int& j : s.joints) j = remap[size_t(j)];
    if (s.skeleton >= 0) s.skeleton = remap[size_t(s.skeleton)];
  }
  for (Animation& a : scene.animations)
    for (AnimationChannel& c : a.channels)
      if (c.node >= 0) c.node = remap[size_t(c.node)];
  return removed;
}

Json figures(const Scene& scene, const DrawnNodes& drawn, const std::vector<CameraPose>& path) {
  const InspectFigures f = inspectScene(scene);
  const FrameCost cost = estimateFrameCost(scene, drawn, path);
  return {{"drawCalls", f.drawCalls},
          {"materials", f.materials},
          {"pipelines", f.pipelines},
          {"triangles", f.triangles},
          {"cameraPath",
           {{"views", cost.views}, {"meanTriangles", cost.meanTriangles}, {"meanDrawCalls", cost.meanDrawCalls}}}};
}

}  // namespace

Json batchDrawCalls(Scene& scene, const BatchingOptions& options) {
  Json report = Json::object();
  report["frameCostBudget"] = options.frameCostBudget;
  computeWorldTransforms(scene);
  std::vector<bool> hadMesh(scene.nodes.size());
  for (size_t i = 0; i < scene.nodes.size(); ++i) hadMesh[i] = scene.nodes[i].mesh >= 0;
  std::vector<bool> meshUsedBefore(scene.meshes.size(), false);
  for (const Node& n : scene.nodes)
    if (n.mesh >= 0 && size_t(n.mesh) < meshUsedBefore.size()) meshUsedBefore[size_t(n.mesh)] = true;
  const DrawnNodes drawnBefore = drawnNodesWithBounds(scene, options.threads);
  const std::vector<CameraPose> path = eyeHeightCameraPath(drawnBefore.all(), kFrameCostViews);
  report["before"] = figures(scene, drawnBefore, path);

  if (options.materialFamilies) report["materialFamilies"] = mergeMaterialFamilies(scene);
  if (options.atlases) report["atlases"] = buildTextureAtlases(scene, options.atlas);

  const NodeMobility mobility = classifyNodeMobility(scene);
  std::map<std::string, int> notStatic;
  for (size_t i = 0; i < scene.nodes.size(); ++i)
    if (!mobility.isStatic[i] && !mobility.reason[i].empty()) ++notStatic[mobility.reason[i]];
  Json left = Json::object();
  for (const auto& [reason, count] : notStatic) left[reason] = count;
  report["notStatic"] = left;

  // The budget: a fraction of the unbatched scene's expected triangles per
  // frame. The drawn nodes and their bounds are those read above: families
  // and atlases change materials and texture coordinates only.
  const VisibilityModel visibility(drawnBefore.all());
  // Each node's share in parallel, added up in node order.
  std::vector<double> share(drawnBefore.nodes.size());
  parallelFor(drawnBefore.nodes.size(), options.threads, [&](size_t i) {
    const Node& node = scene.nodes[size_t(drawnBefore.nodes[i])];
    share[i] = double(drawnTriangles(scene, node)) * visibility.visibleFraction(drawnBefore.bounds[i]);
  });
  double expected = 0;
  for (double s : share) expected += s;
  BatchingContext context{mobility, std::vector<bool>(scene.nodes.size(), false), visibility,
                          options.frameCostBudget * expected, options.threads};
  report["expectedTrianglesPerFrame"] = {
      {"before", expected}, {"budget", context.budgetLeft}, {"views", visibility.views()}};
  if (options.instancing) report["instancing"] = instanceRepeatedMeshes(scene, context, options).toJson();
  if (options.merge) {
    const MergeTally m = mergeStaticClusters(scene, context, options.mergeCopyBudgetBytes);
    Json j = m.rule.toJson();
    j["clusters"] = m.clusters;
    j["primitivesIn"] = m.primitivesIn;
    j["primitivesOut"] = m.primitivesOut;
    j["costUsed"] = m.costUsed;
    j["copiedVertices"] = m.copiedVertices;
    j["bytesAddedByCopies"] = m.bytesAdded;
    j["primitivesKeptForBytes"] = m.primitivesKeptForBytes;
    report["merge"] = j;
  }
  report["meshesRemoved"] = removeUnusedMeshes(scene, meshUsedBefore);
  report["nodesRemoved"] = removeEmptiedNodes(scene, hadMesh);
  report["after"] = figures(scene, drawnNodesWithBounds(scene, options.threads), path);
  return report;
}

}  // namespace toonbake
