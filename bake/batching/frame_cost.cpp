#include "bake/batching/frame_cost.h"

#include <cmath>

#include "bake/batching/baked_transform.h"
#include "scene/parallel_for.h"
#include "scene/scene_ops.h"

namespace toonbake {

namespace {

constexpr double kEyeHeight = 1.6;
constexpr double kFovY = 1.5707963267948966;  // 90°
constexpr double kAspect = 1832.0 / 1920.0;

// The node's drawn bounds in world space (all instances).
}  // namespace

Aabb drawnNodeBounds(const Scene& scene, const Node& node) {
  Aabb local;
  const Json* cluster = node.extensions.is_object() && node.extensions.contains("TOONBAKE_cluster")
                            ? &node.extensions["TOONBAKE_cluster"]
                            : nullptr;
  if (cluster && cluster->is_object() && cluster->contains("bounds")) {
    // Used only when well-formed: three finite numbers each, min <= max.
    const Json& b = (*cluster)["bounds"];
    auto vec3 = [&](const char* key, glm::dvec3& out) {
      if (!b.is_object() || !b.contains(key) || !b[key].is_array() || b[key].size() != 3) return false;
      for (int i = 0; i < 3; ++i) {
        const Json& v = b[key][size_t(i)];
        if (!v.is_number()) return false;
        out[i] = v.get<double>();
        if (!std::isfinite(out[i])) return false;
      }
      return true;
    };
    Aabb box;
    if (vec3("min", box.min) && vec3("max", box.max) && !box.empty()) return transformBounds(box, node.world);
  }
  for (const Primitive& p : scene.meshes[size_t(node.mesh)].primitives) local.add(positionBounds(p));
  if (node.instanceAttributes.empty()) return transformBounds(local, node.world);
  // Instances: bounds of each instance's TRS applied to the mesh bounds.
  const Attribute *t = nullptr, *r = nullptr, *s = nullptr;
  for (const Attribute& a : node.instanceAttributes) {
    if (a.semantic == "TRANSLATION") t = &a;
    if (a.semantic == "ROTATION") r = &a;
    if (a.semantic == "SCALE") s = &a;
  }
  Aabb all;
  const size_t count = node.instanceAttributes.front().count();
  for (size_t i = 0; i < count; ++i) {
    Node inst;
    if (t) inst.translation = {t->data[i * 3], t->data[i * 3 + 1], t->data[i * 3 + 2]};
    if (r) inst.rotation = {r->data[i * 4], r->data[i * 4 + 1], r->data[i * 4 + 2], r->data[i * 4 + 3]};
    if (s) inst.scale = {s->data[i * 3], s->data[i * 3 + 1], s->data[i * 3 + 2]};
    all.add(transformBounds(local, multiply(node.world, localMatrix(inst))));
  }
  return all;
}

DrawnNodes drawnNodesWithBounds(const Scene& scene, int threads) {
  DrawnNodes drawn;
  forEachDrawnNode(scene, [&](int n) {
    if (scene.nodes[size_t(n)].mesh >= 0) drawn.nodes.push_back(n);
  });
  drawn.bounds.resize(drawn.nodes.size());
  parallelFor(drawn.nodes.size(), threads,
              [&](size_t i) { drawn.bounds[i] = drawnNodeBounds(scene, scene.nodes[size_t(drawn.nodes[i])]); });
  return drawn;
}

Aabb DrawnNodes::all() const {
  Aabb box;
  for (const Aabb& b : bounds) box.add(b);
  return box;
}

Frustum makeFrustum(const CameraPose& c, double farDistance) {
  const glm::dvec3 up(0, 1, 0);
  const glm::dvec3 f = c.forward;
  const glm::dvec3 right = glm::cross(f, up);
  const double ty = std::tan(kFovY / 2), tx = ty * kAspect;
  auto along = [](const glm::dvec3& a, const glm::dvec3& b, double s) { return a + b * s; };
  // Side planes pass through the eye; normals point inwards. Divided by the
  // length (glm::normalize multiplies by inversesqrt: other bits).
  auto side = [&](const glm::dvec3& n) {
    const glm::dvec3 unit = n / glm::length(n);
    return Frustum::Plane{unit, -glm::dot(unit, c.eye)};
  };
  Frustum fr;
  fr.planes[0] = side(glm::cross(up, along(f, right, tx)));
  fr.planes[1] = side(glm::cross(along(f, right, -tx), up));
  fr.planes[2] = side(glm::cross(along(f, up, ty), right));
  fr.planes[3] = side(glm::cross(right, along(f, up, -ty)));
  fr.planes[4] = {f, -glm::dot(f, c.eye) - 0.01};
  fr.planes[5] = {-f, glm::dot(f, c.eye) + farDistance};
  return fr;
}

bool Frustum::intersects(const Aabb& b) const {
  for (const Plane& p : planes) {
    // The box corner furthest along the normal.
    const glm::dvec3 v(p.n.x >= 0 ? b.max.x : b.min.x, p.n.y >= 0 ? b.max.y : b.min.y, p.n.z >= 0 ? b.max.z : b.min.z);
    if (glm::dot(p.n, v) + p.d < 0) return false;
  }
  return true;
}

std::vector<CameraPose> eyeHeightCameraPath(const Aabb& box, int views) {
  std::vector<CameraPose> path;
  if (box.empty() || views <= 0) return path;
  const double cx = (box.min[0] + box.max[0]) / 2, cz = (box.min[2] + box.max[2]) / 2;
  const double rx = (box.max[0] - box.min[0]) / 2 * 0.8, rz = (box.max[2] - box.min[2]) / 2 * 0.8;
  for (int i = 0; i < views; ++i) {
    const double a = 2 * 3.14159265358979323846 * i / views;
    CameraPose c;
    c.eye = {cx + rx * std::cos(a), box.min[1] + kEyeHeight, cz + rz * std::sin(a)};
    glm::dvec3 f(-rx * std::sin(a), 0, rz * std::cos(a));
    const double len = glm::length(f);
    if (len > 0) f /= len;
    else f = {0, 0, -1};
    c.forward = f;
    path.push_back(c);
  }
  return path;
}

FrameCost estimateFrameCost(const Scene& scene, const DrawnNodes& nodes, const std::vector<CameraPose>& path) {
  FrameCost cost;
  cost.views = int(path.size());
  if (path.empty()) return cost;
  const double far = glm::length(nodes.all().size());
  struct Drawn {
    Aabb bounds;
    size_t triangles;
    size_t draws;
  };
  std::vector<Drawn> drawn;
  for (size_t i = 0; i < nodes.nodes.size(); ++i) {
    const Node& node = scene.nodes[size_t(nodes.nodes[i])];
    drawn.push_back({nodes.bounds[i], drawnTriangles(scene, node), scene.meshes[size_t(node.mesh)].primitives.size()});
  }
  double tris = 0, draws = 0;
  for (const CameraPose& c : path) {
    const Frustum frustum = makeFrustum(c, far);
    for (const Drawn& d : drawn)
      if (frustum.intersects(d.bounds)) {
        tris += double(d.triangles);
        draws += double(d.draws);
      }
  }
  cost.meanTriangles = tris / double(path.size());
  cost.meanDrawCalls = draws / double(path.size());
  return cost;
}

}  // namespace toonbake
