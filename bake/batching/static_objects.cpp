#include "bake/batching/static_objects.h"

#include "scene/scene_ops.h"

namespace toonbake {

NodeMobility classifyNodeMobility(const Scene& scene) {
  const size_t n = scene.nodes.size();
  NodeMobility m;
  m.isStatic.assign(n, false);
  m.reason.assign(n, "");

  std::vector<bool> animated(n, false), joint(n, false), drawn(n, false), lod(n, false), otherScene(n, false);
  const bool pointer = animatesThroughPointers(scene);
  for (const Animation& a : scene.animations)
    for (const AnimationChannel& c : a.channels)
      if (c.node >= 0 && size_t(c.node) < n) animated[size_t(c.node)] = true;
  for (const Skin& s : scene.skins) {
    for (int j : s.joints)
      if (j >= 0 && size_t(j) < n) joint[size_t(j)] = true;
    if (s.skeleton >= 0 && size_t(s.skeleton) < n) joint[size_t(s.skeleton)] = true;
  }
  for (size_t i = 0; i < n; ++i) {
    const Json& ext = scene.nodes[i].extensions;
    if (!ext.is_object() || !ext.contains("MSFT_lod")) continue;
    lod[i] = true;
    const Json& ids = ext["MSFT_lod"].value("ids", Json::array());
    if (ids.is_array())
      for (const Json& id : ids)
        if (id.is_number_integer() && id.get<int64_t>() >= 0 && size_t(id.get<int64_t>()) < n)
          lod[size_t(id.get<int64_t>())] = true;
  }
  forEachDrawnNode(scene, [&](int i) { drawn[size_t(i)] = true; });
  // Nodes another scene shows: that scene must keep seeing them where they are.
  const int drawnScene = drawnSceneIndex(scene);
  for (size_t si = 0; si < scene.scenes.size(); ++si) {
    if (int(si) == drawnScene) continue;
    std::vector<int> stack(scene.scenes[si].nodes.begin(), scene.scenes[si].nodes.end());
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      if (i < 0 || size_t(i) >= n || otherScene[size_t(i)]) continue;
      otherScene[size_t(i)] = true;
      for (int c : scene.nodes[size_t(i)].children) stack.push_back(c);
    }
  }
  // A rigid mesh under a joint follows the skeleton; the subtree of an
  // MSFT_lod level switches with it.
  auto spreadToDescendants = [&](std::vector<bool>& flag) {
    std::vector<int> stack;
    for (size_t i = 0; i < n; ++i)
      if (flag[i]) stack.push_back(int(i));
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      for (int c : scene.nodes[size_t(i)].children)
        if (!flag[size_t(c)]) {
          flag[size_t(c)] = true;
          stack.push_back(c);
        }
    }
  };
  std::vector<bool> underJoint = joint;
  spreadToDescendants(underJoint);
  spreadToDescendants(lod);
  // Root extensions (VRMC_vrm, VRMC_springBone, VRM, ...) may index nodes and
  // meshes, and spring bones move nodes at run time.
  const bool rootExtension = hasRootExtensions(scene);

  for (size_t i = 0; i < n; ++i) {
    const Node& node = scene.nodes[i];
    if (node.mesh < 0) continue;
    bool underAnimated = false;
    for (int p = node.parent; p >= 0; p = scene.nodes[size_t(p)].parent)
      if (animated[size_t(p)]) underAnimated = true;
    bool morph = false;
    if (size_t(node.mesh) < scene.meshes.size())
      for (const Primitive& prim : scene.meshes[size_t(node.mesh)].primitives)
        if (!prim.targets.empty()) morph = true;
    const char* why = nullptr;
    if (!drawn[i]) why = "not drawn";
    else if (pointer) why = "pointer animation";
    else if (rootExtension) why = "root extension";
    else if (otherScene[i]) why = "in another scene";
    else if (animated[i]) why = "animated";
    else if (underAnimated) why = "under animated";
    else if (node.skin >= 0) why = "skinned";
    else if (joint[i]) why = "joint";
    else if (underJoint[i]) why = "under joint";
    else if (morph) why = "morph targets";
    else if (!node.instanceAttributes.empty()) why = "instanced";
    else if (lod[i]) why = "lod";
    else if (node.extensions.is_object() && !node.extensions.empty()) why = "node extension";
    if (why) m.reason[i] = why;
    else m.isStatic[i] = true;
  }
  return m;
}

}  // namespace toonbake
