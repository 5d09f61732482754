// Cluster merge: static primitives with the same material and attribute
// layout become one primitive per cluster; which primitives share a cluster
// is decided by measured cost (visibility_clustering.h).
//
// Changes: adds one root node per cluster, at the centre of its bounds (its
// local origin: coordinates stay small even when the level sits 1e5 m from
// the world origin), drawing a one-primitive mesh. World transforms are baked into the geometry
// (baked_transform.h); indices are reordered for the vertex cache and
// vertices for fetch (meshoptimizer), which the writer stores as 16-bit
// indices whenever a cluster has at most 65535 vertices. Each cluster node
// carries TOONBAKE_cluster bounds. Merged nodes stay in the hierarchy without
// their mesh.
// Refuses, per primitive: non-static nodes (static_objects.h), modes other
// than triangles, primitives with extensions (e.g. KHR_materials_variants),
// alpha-blended materials (their per-object back-to-front order would be
// lost), and, with a copy budget, the extra uses of shared meshes it does not
// pay for; those stay with their node in a mesh of their own, while the
// node's other primitives merge. Reports the vertices and bytes the copies of
// shared meshes add (each merged use beyond a mesh's first).
#include <algorithm>
#include <array>
#include <map>
#include <set>

#include <meshoptimizer.h>

#include "bake/batching/draw_batching.h"
#include "scene/parallel_for.h"

namespace toonbake {

namespace {

// Attribute layout identity; COLOR_0 is left out because a missing one is
// filled with white (and a VEC3 one widened) when merging.
std::string layoutKey(const Primitive& p) {
  std::vector<std::string> parts;
  for (const Attribute& a : p.attributes)
    if (a.semantic != "COLOR_0") parts.push_back(a.semantic + ":" + std::to_string(a.components));
  std::sort(parts.begin(), parts.end());
  std::string key;
  for (const std::string& s : parts) key += s + ";";
  return key;
}

// Reorders triangles for the post-transform cache and vertices for fetch.
// The FIFO variant: what tiled mobile GPUs (the Quest's Adreno) have, and
// several times faster to compute than the LRU model on big clusters.
void optimizeForGpu(Primitive& p) {
  const size_t n = p.vertexCount();
  if (n == 0 || p.indices.empty()) return;
  std::vector<uint32_t> cached(p.indices.size());
  meshopt_optimizeVertexCacheFifo(cached.data(), p.indices.data(), p.indices.size(), n, 16);
  std::vector<uint32_t> remap(n);
  const size_t unique = meshopt_optimizeVertexFetchRemap(remap.data(), cached.data(), cached.size(), n);
  meshopt_remapIndexBuffer(p.indices.data(), cached.data(), cached.size(), remap.data());
  for (Attribute& a : p.attributes) {
    std::vector<float> out(unique * size_t(a.components));
    meshopt_remapVertexBuffer(out.data(), a.data.data(), n, sizeof(float) * size_t(a.components), remap.data());
    a.data = std::move(out);
  }
}

// What one more copy of a primitive costs in the file, before quantization.
size_t copyBytes(const Primitive& p) {
  size_t floats = 0;
  for (const Attribute& a : p.attributes) floats += a.data.size();
  return floats * 4 + p.elementCount() * 4;
}

// (mesh, primitive) pairs whose extra uses the copy budget does not pay for:
// the pairs are admitted cheapest copy first (small props repeated many
// times save the most draws per byte) until the budget is spent.
std::set<std::pair<int, int>> overCopyBudget(const Scene& scene, const BatchingContext& context, double budget) {
  std::set<std::pair<int, int>> refused;
  if (budget < 0) return refused;
  std::map<std::pair<int, int>, size_t> uses;
  for (size_t i = 0; i < context.mobility.isStatic.size(); ++i) {
    const Node& node = scene.nodes[i];
    if (node.mesh < 0 || !context.mobility.isStatic[i] || context.claimed[i]) continue;
    for (size_t p = 0; p < scene.meshes[size_t(node.mesh)].primitives.size(); ++p) ++uses[{node.mesh, int(p)}];
  }
  std::vector<std::pair<size_t, std::pair<int, int>>> byCost;  // bytes per copy, pair
  for (const auto& [key, n] : uses)
    if (n > 1) byCost.push_back({copyBytes(scene.meshes[size_t(key.first)].primitives[size_t(key.second)]), key});
  std::stable_sort(byCost.begin(), byCost.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  double spent = 0;
  for (const auto& [bytes, key] : byCost) {
    const double cost = double(bytes) * double(uses[key] - 1);
    if (spent + cost <= budget) spent += cost;
    else refused.insert(key);
  }
  return refused;
}

}  // namespace

MergeTally mergeStaticClusters(Scene& scene, BatchingContext& context, double copyBudgetBytes) {
  MergeTally tally;
  const size_t nodeCount = context.mobility.isStatic.size();
  struct Member {
    int node;
    int primitive;
  };
  std::map<std::pair<int, std::string>, int> groupIds;  // (material, layout) -> group
  std::vector<std::pair<int, std::string>> groupKeys;
  std::vector<Member> members;
  std::vector<ClusterItem> items;
  std::vector<int> mergedNodes;
  std::vector<std::pair<int, Mesh>> partial;  // nodes that keep some primitives
  const std::set<std::pair<int, int>> overBudget = overCopyBudget(scene, context, copyBudgetBytes);
  std::set<std::pair<int, int>> mergedOnce;   // (mesh, primitive) already in a cluster
  for (size_t i = 0; i < nodeCount; ++i) {
    const Node& node = scene.nodes[i];
    if (node.mesh < 0 || !context.mobility.isStatic[i] || context.claimed[i]) continue;
    const Mesh& mesh = scene.meshes[size_t(node.mesh)];
    // Primitives that cannot merge stay with the node, in a mesh of their own
    // (the source mesh may be shared); the others join clusters.
    std::vector<size_t> stay;
    for (size_t p = 0; p < mesh.primitives.size(); ++p) {
      const Primitive& prim = mesh.primitives[p];
      const char* blocked = nullptr;
      if (prim.mode != PrimitiveMode::Triangles) blocked = "not triangles";
      else if (prim.extensions.is_object() && !prim.extensions.empty()) blocked = "primitive extension";
      else if (!prim.find("POSITION")) blocked = "no POSITION";
      else if (isBlended(scene, prim)) blocked = "alpha blend";
      else if (overBudget.count({node.mesh, int(p)})) blocked = "copies over the byte budget";
      if (blocked) {
        ++tally.rule.blocked[blocked];
        if (std::string(blocked) == "copies over the byte budget") ++tally.primitivesKeptForBytes;
        stay.push_back(p);
      }
    }
    if (stay.size() == mesh.primitives.size()) continue;
    for (size_t p = 0; p < mesh.primitives.size(); ++p) {
      if (std::find(stay.begin(), stay.end(), p) != stay.end()) continue;
      const Primitive& prim = mesh.primitives[p];
      const std::pair<int, std::string> key{prim.material, layoutKey(prim)};
      auto [it, added] = groupIds.emplace(key, int(groupKeys.size()));
      if (added) groupKeys.push_back(key);
      members.push_back({int(i), int(p)});
      if (!mergedOnce.insert({node.mesh, int(p)}).second) {
        tally.copiedVertices += prim.vertexCount();
        tally.bytesAdded += copyBytes(prim);
      }
      items.push_back(
          {it->second, transformBounds(positionBounds(prim), node.world), prim.elementCount() / 3, prim.vertexCount()});
    }
    if (!stay.empty()) {
      Mesh rest;
      rest.name = mesh.name + "_unmerged";
      rest.extensions = mesh.extensions;
      rest.extras = mesh.extras;
      for (size_t p : stay) rest.primitives.push_back(mesh.primitives[p]);
      partial.push_back({int(i), std::move(rest)});
    }
    context.claimed[i] = true;
    mergedNodes.push_back(int(i));
    ++tally.rule.took;
  }

  const ClusteringResult clustering =
      clusterByVisibility(items, context.visibility, std::max(context.budgetLeft, 0.0), 65535, 8, context.threads);
  context.budgetLeft -= clustering.costUsed;
  tally.costUsed = clustering.costUsed;

  // Each cluster's geometry on its own, in parallel (reading the scene only);
  // meshes and nodes appended afterwards in cluster order.
  struct Built {
    Primitive primitive;
    std::array<double, 3> origin{};
  };
  std::vector<Built> built(clustering.clusters.size());
  parallelFor(built.size(), context.threads, [&](size_t c) {
    const std::vector<size_t>& cluster = clustering.clusters[c];
    const int material = groupKeys[size_t(items[cluster.front()].group)].first;
    Aabb world;
    bool anyColor = false;
    for (size_t i : cluster) {
      world.add(items[i].bounds);
      const Node& node = scene.nodes[size_t(members[i].node)];
      if (scene.meshes[size_t(node.mesh)].primitives[size_t(members[i].primitive)].find("COLOR_0")) anyColor = true;
    }
    // The local origin: the cluster's centre, so coordinates stay small even
    // when the level sits 1e5 m from the world origin.
    const std::array<double, 3> origin = floatExact(world.center());
    const Node& firstNode = scene.nodes[size_t(members[cluster.front()].node)];
    const Primitive& first =
        scene.meshes[size_t(firstNode.mesh)].primitives[size_t(members[cluster.front()].primitive)];
    Primitive out;
    out.material = material;
    for (const Attribute& a : first.attributes)
      if (a.semantic != "COLOR_0")
        out.attributes.push_back({a.semantic, a.components, {}, a.sourceType, a.sourceNormalized});
    if (anyColor) out.attributes.push_back({"COLOR_0", 4, {}});
    size_t vertices = 0, elements = 0;
    for (size_t i : cluster) {
      const Primitive& src =
          scene.meshes[size_t(scene.nodes[size_t(members[i].node)].mesh)].primitives[size_t(members[i].primitive)];
      vertices += src.vertexCount();
      elements += src.elementCount();
    }
    for (Attribute& a : out.attributes) a.data.reserve(vertices * size_t(a.components));
    out.indices.reserve(elements);
    for (size_t i : cluster) {
      const Node& node = scene.nodes[size_t(members[i].node)];
      appendTransformed(scene.meshes[size_t(node.mesh)].primitives[size_t(members[i].primitive)],
                        relativeTo(origin, node.world), out);
    }
    optimizeForGpu(out);
    built[c] = {std::move(out), origin};
  });
  for (size_t c = 0; c < built.size(); ++c) {
    tally.primitivesIn += int(clustering.clusters[c].size());
    Primitive& out = built[c].primitive;
    const int material = out.material;
    const std::string materialName = material >= 0 && size_t(material) < scene.materials.size()
                                         ? scene.materials[size_t(material)].name
                                         : "nomaterial";
    Mesh mesh;
    mesh.name = "cluster_" + std::to_string(tally.clusters) + "_" + materialName;
    const Aabb local = positionBounds(out);
    mesh.primitives.push_back(std::move(out));
    const int index = addRootNode(scene, mesh.name, built[c].origin);
    scene.nodes[size_t(index)].mesh = int(scene.meshes.size());
    setClusterBounds(scene.nodes[size_t(index)], local);
    scene.meshes.push_back(std::move(mesh));
    ++tally.clusters;
    ++tally.primitivesOut;
  }
  for (int node : mergedNodes) scene.nodes[size_t(node)].mesh = -1;
  for (auto& [node, rest] : partial) {
    scene.nodes[size_t(node)].mesh = int(scene.meshes.size());
    scene.meshes.push_back(std::move(rest));
  }
  return tally;
}

}  // namespace toonbake

