#include "scene/scene_ops.h"

#include <unordered_set>

namespace toonbake {

Mat4 multiply(const Mat4& a, const Mat4& b) {
  Mat4 r{};
  for (int c = 0; c < 4; ++c)
    for (int row = 0; row < 4; ++row) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += a[k * 4 + row] * b[c * 4 + k];
      r[c * 4 + row] = s;
    }
  return r;
}

Mat4 localMatrix(const Node& node) {
  if (node.hasMatrix) return node.matrix;
  const double x = node.rotation[0], y = node.rotation[1], z = node.rotation[2], w = node.rotation[3];
  const double sx = node.scale[0], sy = node.scale[1], sz = node.scale[2];
  Mat4 m{};
  m[0] = (1 - 2 * (y * y + z * z)) * sx;
  m[1] = (2 * (x * y + z * w)) * sx;
  m[2] = (2 * (x * z - y * w)) * sx;
  m[4] = (2 * (x * y - z * w)) * sy;
  m[5] = (1 - 2 * (x * x + z * z)) * sy;
  m[6] = (2 * (y * z + x * w)) * sy;
  m[8] = (2 * (x * z + y * w)) * sz;
  m[9] = (2 * (y * z - x * w)) * sz;
  m[10] = (1 - 2 * (x * x + y * y)) * sz;
  m[12] = node.translation[0];
  m[13] = node.translation[1];
  m[14] = node.translation[2];
  m[15] = 1;
  return m;
}

double determinant3x3(const Mat4& m) {
  return m[0] * (m[5] * m[10] - m[9] * m[6]) - m[4] * (m[1] * m[10] - m[9] * m[2]) + m[8] * (m[1] * m[6] - m[5] * m[2]);
}

void computeWorldTransforms(Scene& scene) {
  // Iterative over roots so deep hierarchies cannot overflow the stack.
  std::vector<int> stack;
  for (size_t i = 0; i < scene.nodes.size(); ++i)
    if (scene.nodes[i].parent < 0) stack.push_back(int(i));
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    Node& node = scene.nodes[size_t(n)];
    const Mat4 local = localMatrix(node);
    node.world = node.parent < 0 ? local : multiply(scene.nodes[size_t(node.parent)].world, local);
    for (int c : node.children) stack.push_back(c);
  }
}

int drawnSceneIndex(const Scene& scene) {
  if (scene.defaultScene >= 0) return scene.defaultScene;
  return scene.scenes.empty() ? -1 : 0;
}

void forEachDrawnNode(const Scene& scene, const std::function<void(int)>& visit) {
  const int s = drawnSceneIndex(scene);
  if (s < 0) return;
  // MSFT_lod: a node lists coarser levels in extensions.MSFT_lod.ids; those
  // nodes are alternatives to it and are not drawn in the same frame.
  std::unordered_set<int> lowerLevels;
  for (const Node& node : scene.nodes) {
    if (!node.extensions.is_object()) continue;
    auto it = node.extensions.find("MSFT_lod");
    if (it == node.extensions.end() || !it->is_object()) continue;
    auto ids = it->find("ids");
    if (ids == it->end() || !ids->is_array()) continue;
    for (const Json& id : *ids)
      if (id.is_number_integer()) lowerLevels.insert(id.get<int>());
  }
  std::vector<int> stack(scene.scenes[size_t(s)].nodes.rbegin(), scene.scenes[size_t(s)].nodes.rend());
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    if (lowerLevels.count(n)) continue;
    visit(n);
    const Node& node = scene.nodes[size_t(n)];
    for (auto it = node.children.rbegin(); it != node.children.rend(); ++it) stack.push_back(*it);
  }
}

size_t instanceCount(const Node& node) {
  return node.instanceAttributes.empty() ? 1 : node.instanceAttributes.front().count();
}

size_t drawnTriangles(const Scene& scene, const Node& node) {
  if (node.mesh < 0) return 0;
  size_t triangles = 0;
  for (const Primitive& p : scene.meshes[size_t(node.mesh)].primitives)
    if (p.mode == PrimitiveMode::Triangles) triangles += p.elementCount() / 3;
  return triangles * instanceCount(node);
}

bool animatesThroughPointers(const Scene& scene) {
  for (const Animation& a : scene.animations)
    for (const AnimationChannel& c : a.channels)
      if (c.path == "pointer") return true;
  return false;
}

bool hasRootExtensions(const Scene& scene) { return scene.extensions.is_object() && !scene.extensions.empty(); }

}  // namespace toonbake
