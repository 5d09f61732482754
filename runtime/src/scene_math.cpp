// Transforms, bounds and the drawn-node walk over a BakedScene (declared in
// baked_scene.h). Column-major matrices, as glTF stores them; node transforms in double.
#include <cmath>

#include <glm/gtc/quaternion.hpp>

#include "glm_math.h"
#include "toonbake/baked_scene.h"

namespace toonbake::rt {

Mat4f multiply(const Mat4f& a, const Mat4f& b) { return fromGlm(product(toGlm(a), toGlm(b))); }
Mat4d multiply(const Mat4d& a, const Mat4d& b) { return fromGlm(product(toGlm(a), toGlm(b))); }
Mat4d multiply(const Mat4d& a, const Mat4f& b) { return fromGlm(product(toGlm(a), glm::dmat4(toGlm(b)))); }

Mat4f toFloat(const Mat4d& m) { return fromGlm(glm::mat4(toGlm(m))); }

Mat4d trsMatrix(const std::array<double, 3>& t, const std::array<float, 4>& q, const std::array<float, 3>& s) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  // The length summed x, y, z, w (glm::length of a quat sums (w + x) + (y + z)).
  const double len = std::sqrt(x * x + y * y + z * z + w * w);
  const double n = len > 0 ? 1.0 / len : 0.0;
  const glm::dquat unit(len > 0 ? w * n : 1.0, x * n, y * n, z * n);  // glm order: w, x, y, z
  const glm::dmat3 r = glm::mat3_cast(unit);
  // Scaled columns; the w row stays +0 (scaling it would make -0 for a negative scale).
  return fromGlm(glm::dmat4(glm::dvec4(r[0] * double(s[0]), 0), glm::dvec4(r[1] * double(s[1]), 0),
                            glm::dvec4(r[2] * double(s[2]), 0), glm::dvec4(glm::make_vec3(t.data()), 1)));
}

Mat4d localMatrix(const Node& node) {
  return node.hasMatrix ? node.matrix : trsMatrix(node.translation, node.rotation, node.scale);
}

std::vector<Mat4d> worldMatrices(const BakedScene& scene) {
  std::vector<Mat4d> world(scene.nodes.size());
  std::vector<char> done(scene.nodes.size(), 0);
  // Parents first: the loader guarantees a forest, so walking up terminates.
  std::vector<int> chain;
  for (size_t i = 0; i < scene.nodes.size(); ++i) {
    chain.clear();
    for (int n = int(i); n >= 0 && !done[size_t(n)]; n = scene.nodes[size_t(n)].parent) chain.push_back(n);
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
      const Node& node = scene.nodes[size_t(*it)];
      world[size_t(*it)] =
          node.parent >= 0 ? multiply(world[size_t(node.parent)], localMatrix(node)) : localMatrix(node);
      done[size_t(*it)] = 1;
    }
  }
  return world;
}

Vec3 transformPoint(const Mat4d& m, const Vec3& p) { return fromGlm(transformToFloat(toGlm(m), toGlm(p))); }

Vec3 transformPoint(const Mat4f& m, const Vec3& p) { return fromGlm(transformPoint(toGlm(m), toGlm(p))); }

bool nodeLocalBounds(const BakedScene& scene, int nodeIndex, Vec3& lo, Vec3& hi) {
  const Node& node = scene.nodes[size_t(nodeIndex)];
  if (node.mesh < 0) return false;
  if (node.clusterBounds) {
    lo = (*node.clusterBounds)[0];
    hi = (*node.clusterBounds)[1];
    return true;
  }
  glm::vec3 a(INFINITY), b(-INFINITY);
  for (const Primitive& p : scene.meshes[size_t(node.mesh)].primitives) {
    growMin(a, toGlm(p.boundsMin));
    growMax(b, toGlm(p.boundsMax));
  }
  if (!node.instances.empty()) {
    // The union of every instance's transformed box corners.
    glm::vec3 ia(INFINITY), ib(-INFINITY);
    for (const Mat4f& m : node.instances) growByTransformedBox(toGlm(m), a, b, ia, ib);
    a = ia;
    b = ib;
  }
  lo = fromGlm(a);
  hi = fromGlm(b);
  return true;
}

std::vector<int> drawnNodes(const BakedScene& scene) {
  std::vector<int> out, stack(scene.roots.rbegin(), scene.roots.rend());
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    const Node& node = scene.nodes[size_t(n)];
    if (node.mesh >= 0 && !node.lodLevelOnly) out.push_back(n);
    for (auto it = node.children.rbegin(); it != node.children.rend(); ++it) stack.push_back(*it);
  }
  return out;
}

namespace {

// Key interval for t: index k with times[k] <= t < times[k+1], and the fraction.
void keyAt(const std::vector<float>& times, float t, size_t& k, float& u) {
  if (times.size() < 2 || t <= times.front()) {
    k = 0;
    u = 0;
    return;
  }
  if (t >= times.back()) {
    k = times.size() - 1;
    u = 0;
    return;
  }
  k = 0;
  while (k + 1 < times.size() && times[k + 1] <= t) ++k;
  const float span = times[k + 1] - times[k];
  u = span > 0 ? (t - times[k]) / span : 0;
}

}  // namespace

void applyAnimation(BakedScene& scene, int index, float t) {
  if (index < 0 || size_t(index) >= scene.animations.size()) return;
  for (const AnimationChannel& ch : scene.animations[size_t(index)].channels) {
    if (ch.times.empty()) continue;
    const size_t n = ch.components;
    const bool cubic = ch.interpolation == AnimationChannel::Interpolation::CubicSpline;
    size_t k;
    float u;
    keyAt(ch.times, t, k, u);
    std::vector<float> v(n);
    auto value = [&](size_t key, size_t c) {
      return cubic ? ch.values[(key * 3 + 1) * n + c] : ch.values[key * n + c];
    };
    if (ch.interpolation == AnimationChannel::Interpolation::Step || u == 0 || k + 1 >= ch.times.size()) {
      for (size_t c = 0; c < n; ++c) v[c] = value(k, c);
    } else if (cubic) {
      const float dt = ch.times[k + 1] - ch.times[k];
      const float u2 = u * u, u3 = u2 * u;
      for (size_t c = 0; c < n; ++c) {
        const float p0 = value(k, c), p1 = value(k + 1, c);
        const float m0 = ch.values[(k * 3 + 2) * n + c] * dt, m1 = ch.values[((k + 1) * 3) * n + c] * dt;
        v[c] = (2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * p1 + (u3 - u2) * m1;
      }
    } else if (ch.path == AnimationChannel::Path::Rotation) {
      // Normalized lerp along the shorter arc (close to slerp for key spacing in practice).
      float dot = 0;
      for (size_t c = 0; c < 4; ++c) dot += value(k, c) * value(k + 1, c);
      const float sign = dot < 0 ? -1.0f : 1.0f;
      for (size_t c = 0; c < 4; ++c) v[c] = value(k, c) * (1 - u) + sign * value(k + 1, c) * u;
    } else {
      for (size_t c = 0; c < n; ++c) v[c] = value(k, c) * (1 - u) + value(k + 1, c) * u;
    }
    Node& node = scene.nodes[size_t(ch.node)];
    switch (ch.path) {
      case AnimationChannel::Path::Translation:
        node.hasMatrix = false;
        for (size_t c = 0; c < 3; ++c) node.translation[c] = v[c];
        break;
      case AnimationChannel::Path::Rotation:
        node.hasMatrix = false;
        for (size_t c = 0; c < 4; ++c) node.rotation[c] = v[c];
        break;
      case AnimationChannel::Path::Scale:
        node.hasMatrix = false;
        for (size_t c = 0; c < 3; ++c) node.scale[c] = v[c];
        break;
      case AnimationChannel::Path::Weights: node.weights = v; break;
    }
  }
}

}  // namespace toonbake::rt
