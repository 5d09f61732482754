// Which drawn nodes are static, and why the others are not.
//
// Batching may bake a node's world transform into its geometry only when
// nothing can move or deform it at run time. A node is static when it draws
// a mesh and none of these hold (the first that does is its reason):
//   "animated"          an animation channel targets it
//   "under animated"    an animation channel targets one of its ancestors
//   "skinned"           it has a skin
//   "joint"             it is a joint or skeleton root of a skin
//   "under joint"       one of its ancestors is (it follows the skeleton)
//   "morph targets"     its mesh has morph targets
//   "instanced"         it already has EXT_mesh_gpu_instancing
//   "lod"               it takes part in MSFT_lod, or is under a node that does
//   "node extension"    it carries another node extension we do not model
//   "pointer animation" the file animates through KHR_animation_pointer
//                       (any node or mesh may be addressed by index)
//   "root extension"    the file has root extensions (VRMC_vrm, spring bones,
//                       ...) that may index or move nodes and meshes
//   "in another scene"  a scene other than the drawn one shows it
// Nodes outside the drawn scene are never touched ("not drawn").
#pragma once

#include <string>
#include <vector>

#include "scene/scene.h"

namespace toonbake {

struct NodeMobility {
  std::vector<bool> isStatic;       // per node
  std::vector<std::string> reason;  // per node: empty when static or without a mesh
};

// Requires Node::world to be current (computeWorldTransforms).
NodeMobility classifyNodeMobility(const Scene& scene);

}  // namespace toonbake
