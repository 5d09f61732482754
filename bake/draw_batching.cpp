#include "draw_batching.h"

#include <cmath>

#include <fmt/format.h>

#include "frame_cost.h"
#include "inspect.h"
#include "scene_ops.h"
#include "toon_materials.h"

namespace toonbake {

Json RuleTally::toJson() const {
  Json b = Json::object();
  for (const auto& [reason, count] : blocked) b[reason] = count;
  return {{"took", took}, {"blocked", b}};
}

Aabb nodeWorldBounds(const Scene& scene, const Node& node) {
  Aabb box;
  if (node.mesh < 0) return box;
  for (const Primitive& p : scene.meshes[size_t(node.mesh)].primitives)
    box.add(transformBounds(positionBounds(p), node.world));
  return box;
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
  for (size_t i = 0; i < 3; ++i) {
    mn.push_back(double(float(b.min[i])));
    mx.push_back(double(float(b.max[i])));
  }
  node.extensions[kClusterExtension] = {{"bounds", {{"min", mn}, {"max", mx}}}};
}

namespace {

// Removes meshes no node draws any more, renumbering Node::mesh.
int removeUnusedMeshes(Scene& scene) {
  std::vector<bool> used(scene.meshes.size(), false);
  for (const Node& n : scene.nodes)
    if (n.mesh >= 0) used[size_t(n.mesh)] = true;
  std::vector<int> remap(scene.meshes.size(), -1);
  std::vector<Mesh> kept;
  for (size_t i = 0; i < scene.meshes.size(); ++i)
    if (used[i]) {
      remap[i] = int(kept.size());
      kept.push_back(std::move(scene.meshes[i]));
    }
  const int removed = int(scene.meshes.size() - kept.size());
  scene.meshes = std::move(kept);
  for (Node& n : scene.nodes)
    if (n.mesh >= 0) n.mesh = remap[size_t(n.mesh)];
  return removed;
}

constexpr int kFrameCostViews = 32;

Json figures(const Scene& scene, const std::vector<CameraPose>& path) {
  const InspectFigures f = inspectScene(scene);
  const FrameCost cost = estimateFrameCost(scene, path);
  return {{"drawCalls", f.drawCalls},
          {"materials", f.materials},
          {"pipelines", f.pipelines},
          {"triangles", f.triangles},
          {"cameraPath", {{"views", cost.views}, {"meanTriangles", cost.meanTriangles}, {"meanDrawCalls", cost.meanDrawCalls}}}};
}

}  // namespace

Json batchDrawCalls(Scene& scene, const BatchingOptions& options) {
  Json report = Json::object();
  report["frameCostBudget"] = options.frameCostBudget;
  computeWorldTransforms(scene);
  const std::vector<CameraPose> path = eyeHeightCameraPath(scene, kFrameCostViews);
  report["before"] = figures(scene, path);

  if (options.materialFamilies) report["materialFamilies"] = mergeMaterialFamilies(scene);
  if (options.atlases) report["atlases"] = buildTextureAtlases(scene, options.atlas);

  const NodeMobility mobility = classifyNodeMobility(scene);
  std::map<std::string, int> notStatic;
  for (size_t i = 0; i < scene.nodes.size(); ++i)
    if (!mobility.isStatic[i] && !mobility.reason[i].empty()) ++notStatic[mobility.reason[i]];
  Json left = Json::object();
  for (const auto& [reason, count] : notStatic) left[reason] = count;
  report["notStatic"] = left;

  // The budget: a fraction of the unbatched scene's expected triangles per frame.
  const VisibilityModel visibility(drawnSceneBounds(scene));
  double expected = 0;
  forEachDrawnNode(scene, [&](int n) {
    const Node& node = scene.nodes[size_t(n)];
    if (node.mesh < 0) return;
    const size_t instances = node.instanceAttributes.empty() ? 1 : node.instanceAttributes.front().count();
    size_t tris = 0;
    for (const Primitive& p : scene.meshes[size_t(node.mesh)].primitives)
      if (p.mode == PrimitiveMode::Triangles) tris += p.elementCount() / 3 * instances;
    expected += double(tris) * visibility.visibleFraction(drawnNodeBounds(scene, node));
  });
  BatchingContext context{mobility, std::vector<bool>(scene.nodes.size(), false), visibility,
                          options.frameCostBudget * expected};
  report["expectedTrianglesPerFrame"] = {{"before", expected}, {"budget", context.budgetLeft}, {"views", visibility.views()}};
  if (options.instancing) report["instancing"] = instanceRepeatedMeshes(scene, context, options).toJson();
  if (options.merge) {
    const MergeTally m = mergeStaticClusters(scene, context);
    Json j = m.rule.toJson();
    j["clusters"] = m.clusters;
    j["primitivesIn"] = m.primitivesIn;
    j["primitivesOut"] = m.primitivesOut;
    j["costUsed"] = m.costUsed;
    report["merge"] = j;
  }
  report["meshesRemoved"] = removeUnusedMeshes(scene);
  report["after"] = figures(scene, path);
  return report;
}

}  // namespace toonbake
