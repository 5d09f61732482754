// The batching pass: fewer draw calls and state changes without drawing much
// more geometry per frame. In order:
//   1. material families (material/material_families.cpp): toon materials that
//      differ only in colour factors become one, factors move into COLOR_0;
//   1b. texture atlases (material/texture_atlas.cpp): toon materials that differ
//      only in their base-colour texture share one atlas (UVs remapped);
//   2. instancing (mesh_instancing.cpp): a mesh drawn by several static nodes in
//      one spatial cell becomes one EXT_mesh_gpu_instancing node per cell;
//   3. cluster merge (cluster_merge.cpp): the remaining static primitives with
//      the same material and attribute layout merge per spatial cell, with the
//      world transform baked in and a local origin per cluster.
// Static means what static_objects.h says; everything else is left alone.
// Which objects share a draw is decided by measured cost
// (visibility_clustering.h): merges are made cheapest first until the expected
// triangles per frame have grown by `frameCostBudget`, so the runtime can
// still cull clusters (each new node carries TOONBAKE_cluster bounds).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "bake/batching/baked_transform.h"
#include "bake/batching/static_objects.h"
#include "bake/batching/visibility_clustering.h"
#include "material/toon_materials.h"
#include "scene/scene.h"

namespace toonbake {

inline constexpr const char* kClusterExtension = "TOONBAKE_cluster";

struct BatchingOptions {
  bool enabled = true;
  // Who draws the file. Merged: static batching in the file (families,
  // atlases, instancing, cluster merge), for renderers that issue a draw per
  // primitive. GpuDriven: none of that; the scene keeps its meshes and
  // materials and the `draw-table` pass records TOONBAKE_gpu_driven for a
  // renderer that batches at draw time (docs/batching.md "Targets").
  enum class Target { Merged, GpuDriven } target = Target::Merged;
  bool materialFamilies = true;
  bool atlases = true;
  AtlasOptions atlas;
  bool instancing = true;
  bool merge = true;
  // Allowed growth of the expected triangles drawn per frame, as a fraction of
  // the unbatched scene's (default chosen by measurement: docs/batching.md).
  double frameCostBudget = 0.08;
  // A mesh is instanced when it has at least this many static uses and the
  // copies a merge would make exceed instanceMinVertices; its uses are then
  // clustered like merged primitives (one instanced node per cluster).
  int instanceMinUses = 4;
  int instanceMinVertices = 4096;
  // Bytes the cluster merge may add by copying a mesh that several merged
  // nodes draw (each use beyond the first is a copy of its vertices and
  // indices, counted as FLOAT streams and 32-bit indices). < 0: no limit
  // (the default: it keeps the per-frame draw counts). When the copies would
  // exceed it, the meshes whose copies save the fewest draws per byte stay
  // on their nodes instead (largest meshes first).
  double mergeCopyBudgetBytes = -1;
  int threads = 0;  // scene/parallel_for.h; the output is the same for any count
};

// Per rule: how many objects it took and, per reason, how many it left.
struct RuleTally {
  int took = 0;
  std::map<std::string, int> blocked;
  Json toJson() const;
};

// Whether a primitive uses an alpha-blended material: blended objects are
// sorted back to front per object at run time, and merging or instancing
// them would lose that order.
bool isBlended(const Scene& scene, const Primitive& primitive);

// World-space bounds of a node's mesh (all its primitives).
Aabb nodeWorldBounds(const Scene& scene, const Node& node);

// `p` rounded to the nearest values a float holds exactly: cluster and
// instance origins are rounded so that a runtime reading the node
// translation as float places the cluster exactly where its vertices were
// baked relative to (a 1e5 m origin would otherwise move by up to 4 mm).
std::array<double, 3> floatExact(const glm::dvec3& p);

// A new root node at `origin`, added to the drawn scene; returns its index.
int addRootNode(Scene& scene, const std::string& name, const std::array<double, 3>& origin);
// Stores TOONBAKE_cluster bounds (node-local) on a node.
void setClusterBounds(Node& node, const Aabb& localBounds);

// The pass's shared state: which nodes a rule has taken, and the cost budget
// (expected triangles per frame) left for the next rule.
struct BatchingContext {
  const NodeMobility& mobility;
  std::vector<bool> claimed;
  const VisibilityModel& visibility;
  double budgetLeft = 0;
  int threads = 0;
};

// --- mesh_instancing.cpp
RuleTally instanceRepeatedMeshes(Scene& scene, BatchingContext& context, const BatchingOptions& options);
// --- cluster_merge.cpp
struct MergeTally {
  RuleTally rule;
  int clusters = 0;
  int primitivesIn = 0;
  int primitivesOut = 0;
  double costUsed = 0;  // growth in expected triangles per frame
  size_t copiedVertices = 0, bytesAdded = 0;  // by copies of meshes several merged nodes draw
  int primitivesKeptForBytes = 0;             // left on their nodes by mergeCopyBudgetBytes
};
MergeTally mergeStaticClusters(Scene& scene, BatchingContext& context, double copyBudgetBytes = -1);

// The pass. Returns its report: before/after figures and per-rule tallies.
Json batchDrawCalls(Scene& scene, const BatchingOptions& options);

}  // namespace toonbake
