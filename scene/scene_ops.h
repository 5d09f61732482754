// Small, pass-independent helpers over the Scene model: transforms and the
// draw-call walk that `inspect` and later passes share.
#pragma once

#include <functional>

#include "scene/scene.h"

namespace toonbake {

Mat4 multiply(const Mat4& a, const Mat4& b);
// T * R * S from a node's TRS (or its matrix when it has one).
Mat4 localMatrix(const Node& node);
double determinant3x3(const Mat4& m);

// Fills Node::world for every node from the parent links. Requires a forest
// (the loader guarantees it).
void computeWorldTransforms(Scene& scene);

// The scene `inspect` and the renderer draw: the default scene, else scene 0,
// else none (-1).
int drawnSceneIndex(const Scene& scene);

// Calls visit(nodeIndex) for every node reachable from the drawn scene, parents
// before children, skipping nodes that MSFT_lod replaces by a higher level.
void forEachDrawnNode(const Scene& scene, const std::function<void(int)>& visit);

// How many instances a node draws: EXT_mesh_gpu_instancing's count, else 1.
size_t instanceCount(const Node& node);
// Triangles one draw of the node's mesh submits, every instance counted.
size_t drawnTriangles(const Scene& scene, const Node& node);

// Whether an animation addresses objects through KHR_animation_pointer: then
// any node, mesh or material may be reached by its index, and passes that
// renumber or merge them must leave them alone.
bool animatesThroughPointers(const Scene& scene);
// Whether the file has root extensions we keep verbatim (VRM, spring bones,
// ...): they may index nodes, meshes, materials or images.
bool hasRootExtensions(const Scene& scene);

// Drops the items whose `keep` is false, in order; returns old index -> new
// index (-1 for dropped ones) for the caller to renumber references with.
template <typename T>
std::vector<int> keepMarked(std::vector<T>& items, const std::vector<bool>& keep) {
  std::vector<int> remap(items.size(), -1);
  size_t next = 0;
  for (size_t i = 0; i < items.size(); ++i)
    if (keep[i]) {
      remap[i] = int(next);
      if (next != i) items[next] = std::move(items[i]);
      ++next;
    }
  items.resize(next);
  return remap;
}

}  // namespace toonbake
