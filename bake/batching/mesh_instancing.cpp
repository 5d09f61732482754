// Instancing: one mesh drawn by many static nodes becomes, per cluster of
// its uses (visibility_clustering.h, the pass's shared cost budget), one node
// with EXT_mesh_gpu_instancing (TRANSLATION, ROTATION, SCALE relative to
// the cluster's centre).
//
// Changes: adds one root node per (mesh, cluster) carrying the mesh, the
// instance attributes and TOONBAKE_cluster bounds; the original nodes keep
// their place in the hierarchy (children, cameras, lights, names) but no
// longer draw the mesh. Instances are ordered as the nodes were (node index).
// Refuses, per use: non-static nodes (static_objects.h), mirrored or sheared
// world transforms (the extension's TRS cannot hold them; cluster merge bakes
// those instead), meshes with fewer uses or vertices than the options ask for
// (cheaper merged than instanced), and clusters of fewer uses than that.
#include <map>

#include "bake/batching/draw_batching.h"

namespace toonbake {

RuleTally instanceRepeatedMeshes(Scene& scene, BatchingContext& context, const BatchingOptions& options) {
  RuleTally tally;
  struct Use {
    int node;
    Trs world;
  };
  const size_t nodeCount = context.mobility.isStatic.size();
  std::map<int, std::vector<Use>> byMesh;  // ordered: deterministic
  for (size_t i = 0; i < nodeCount; ++i) {
    const Node& node = scene.nodes[i];
    if (node.mesh < 0 || !context.mobility.isStatic[i] || context.claimed[i]) continue;
    const auto trs = decomposeTrs(node.world);
    if (!trs) {
      ++tally.blocked["mirrored or sheared"];
      continue;
    }
    byMesh[node.mesh].push_back({int(i), *trs});
  }

  // Every use of every mesh worth instancing, one clustering group per mesh.
  std::vector<ClusterItem> items;
  std::vector<Use> uses;
  std::vector<int> meshOf;
  std::vector<Aabb> meshBoxes;
  for (const auto& [meshIndex, allUses] : byMesh) {
    if (allUses.size() < 2) continue;  // not repeated: cluster merge's business
    const Mesh& mesh = scene.meshes[size_t(meshIndex)];
    size_t vertices = 0, triangles = 0;
    Aabb meshBox;
    bool blended = false;
    for (const Primitive& p : mesh.primitives) {
      vertices += p.vertexCount();
      triangles += p.mode == PrimitiveMode::Triangles ? p.elementCount() / 3 : 0;
      meshBox.add(positionBounds(p));
      blended = blended || isBlended(scene, p);
    }
    if (meshBox.empty()) continue;  // nothing to place or cull
    if (blended) {
      tally.blocked["alpha blend"] += int(allUses.size());
      continue;
    }
    if (int(allUses.size()) < options.instanceMinUses) {
      tally.blocked["too few uses"] += int(allUses.size());
      continue;
    }
    if (vertices * allUses.size() < size_t(options.instanceMinVertices)) {
      tally.blocked["small enough to merge"] += int(allUses.size());
      continue;
    }
    for (const Use& u : allUses) {
      items.push_back({meshIndex, transformBounds(meshBox, scene.nodes[size_t(u.node)].world), triangles, 0});
      uses.push_back(u);
      meshOf.push_back(meshIndex);
      meshBoxes.push_back(meshBox);
    }
  }
  // Instancing's share of the budget is in proportion to the expected
  // triangles of its candidates; no vertex limit (instances share vertices).
  double expected = 0;
  for (const ClusterItem& it : items) expected += double(it.triangles) * context.visibility.visibleFraction(it.bounds);
  const double budget = std::min(std::max(context.budgetLeft, 0.0), options.frameCostBudget * expected);
  const ClusteringResult clustering = clusterByVisibility(items, context.visibility, budget, size_t(-1), 8, context.threads);

  for (const std::vector<size_t>& group : clustering.clusters) {
    const int meshIndex = meshOf[group.front()];
    if (int(group.size()) < options.instanceMinUses) {
      tally.blocked["too few uses in its cluster"] += int(group.size());
      continue;
    }
    // Only clusters that become instances spend budget.
    Aabb all;
    double alone = 0;
    for (size_t g : group) {
      all.add(items[g].bounds);
      alone += double(items[g].triangles) * context.visibility.visibleFraction(items[g].bounds);
    }
    context.budgetLeft -=
        double(items[group.front()].triangles * group.size()) * context.visibility.visibleFraction(all) - alone;
    // Local origin: the centre of the instances' bounds, so the per-instance
    // translations stay small.
    Aabb spread;
    for (size_t g : group) spread.add(items[g].bounds);
    const std::array<double, 3> origin = floatExact(spread.center());
    Attribute t{"TRANSLATION", 3, {}}, r{"ROTATION", 4, {}}, s{"SCALE", 3, {}};
    Aabb local;
    for (size_t g : group) {
      const Use& u = uses[g];
      for (size_t c = 0; c < 3; ++c) t.data.push_back(float(u.world.translation[c] - origin[c]));
      for (double q : u.world.rotation) r.data.push_back(float(q));
      for (double v : u.world.scale) s.data.push_back(float(v));
      local.add(transformBounds(meshBoxes[g], relativeTo(origin, scene.nodes[size_t(u.node)].world)));
    }
    const std::string name = scene.meshes[size_t(meshIndex)].name + "_instances_" + std::to_string(scene.nodes.size());
    const int index = addRootNode(scene, name, origin);
    Node& inst = scene.nodes[size_t(index)];
    inst.mesh = meshIndex;
    inst.instanceAttributes = {std::move(t), std::move(r), std::move(s)};
    setClusterBounds(inst, local);
    for (size_t g : group) {
      scene.nodes[size_t(uses[g].node)].mesh = -1;
      context.claimed[size_t(uses[g].node)] = true;
    }
    tally.took += int(group.size());
  }
  return tally;
}

}  // namespace toonbake
