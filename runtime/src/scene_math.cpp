// Transforms, bounds and the drawn-node walk over a BakedScene (declared in
// baked_scene.h). Column-major matrices, as glTF stores them; node transforms in double.
#include <cmath>

#include "toonbake/baked_scene.h"

namespace toonbake::rt {

namespace {

template <typename T>
std::array<T, 16> product(const std::array<T, 16>& a, const std::array<T, 16>& b) {
  std::array<T, 16> r{};
  for (int c = 0; c < 4; ++c)
    for (int row = 0; row < 4; ++row) {
      T s = 0;
      for (int k = 0; k < 4; ++k) s += a[size_t(k * 4 + row)] * b[size_t(c * 4 + k)];
      r[size_t(c * 4 + row)] = s;
    }
  return r;
}

}  // namespace

Mat4f multiply(const Mat4f& a, const Mat4f& b) { return product(a, b); }
Mat4d multiply(const Mat4d& a, const Mat4d& b) { return product(a, b); }

Mat4d multiply(const Mat4d& a, const Mat4f& b) {
  Mat4d wide;
  for (size_t i = 0; i < 16; ++i) wide[i] = b[i];
  return multiply(a, wide);
}

Mat4f toFloat(const Mat4d& m) {
  Mat4f r;
  for (size_t i = 0; i < 16; ++i) r[i] = float(m[i]);
  return r;
}

Mat4d trsMatrix(const std::array<double, 3>& t, const std::array<float, 4>& q, const std::array<float, 3>& s) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  const double len = std::sqrt(x * x + y * y + z * z + w * w);
  const double n = len > 0 ? 1.0 / len : 0.0;
  const double qx = x * n, qy = y * n, qz = z * n, qw = len > 0 ? w * n : 1.0;
  Mat4d m{};
  m[0] = (1 - 2 * (qy * qy + qz * qz)) * s[0];
  m[1] = (2 * (qx * qy + qz * qw)) * s[0];
  m[2] = (2 * (qx * qz - qy * qw)) * s[0];
  m[4] = (2 * (qx * qy - qz * qw)) * s[1];
  m[5] = (1 - 2 * (qx * qx + qz * qz)) * s[1];
  m[6] = (2 * (qy * qz + qx * qw)) * s[1];
  m[8] = (2 * (qx * qz + qy * qw)) * s[2];
  m[9] = (2 * (qy * qz - qx * qw)) * s[2];
  m[10] = (1 - 2 * (qx * qx + qy * qy)) * s[2];
  m[12] = t[0];
  m[13] = t[1];
  m[14] = t[2];
  m[15] = 1;
  return m;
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
      world[size_t(*it)] = node.parent >= 0 ? multiply(world[size_t(node.parent)], localMatrix(node)) : localMatrix(node);
      done[size_t(*it)] = 1;
    }
  }
  return world;
}

Vec3 transformPoint(const Mat4d& m, const Vec3& p) {
  return {float(m[0] * p[0] + m[4] * p[1] + m[8] * p[2] + m[12]), float(m[1] * p[0] + m[5] * p[1] + m[9] * p[2] + m[13]),
          float(m[2] * p[0] + m[6] * p[1] + m[10] * p[2] + m[14])};
}

Vec3 transformPoint(const Mat4f& m, const Vec3& p) {
  return {m[0] * p[0] + m[4] * p[1] + m[8] * p[2] + m[12], m[1] * p[0] + m[5] * p[1] + m[9] * p[2] + m[13],
          m[2] * p[0] + m[6] * p[1] + m[10] * p[2] + m[14]};
}

bool nodeLocalBounds(const BakedScene& scene, int nodeIndex, Vec3& lo, Vec3& hi) {
  const Node& node = scene.nodes[size_t(nodeIndex)];
  if (node.mesh < 0) return false;
  if (node.clusterBounds) {
    lo = (*node.clusterBounds)[0];
    hi = (*node.clusterBounds)[1];
    return true;
  }
  Vec3 a{INFINITY, INFINITY, INFINITY}, b{-INFINITY, -INFINITY, -INFINITY};
  for (const Primitive& p : scene.meshes[size_t(node.mesh)].primitives)
    for (size_t c = 0; c < 3; ++c) {
      a[c] = std::fmin(a[c], p.boundsMin[c]);
      b[c] = std::fmax(b[c], p.boundsMax[c]);
    }
  if (!node.instances.empty()) {
    // The union of every instance's transformed box corners.
    Vec3 ia{INFINITY, INFINITY, INFINITY}, ib{-INFINITY, -INFINITY, -INFINITY};
    for (const Mat4f& m : node.instances)
      for (int corner = 0; corner < 8; ++corner) {
        const Vec3 p{corner & 1 ? b[0] : a[0], corner & 2 ? b[1] : a[1], corner & 4 ? b[2] : a[2]};
        const Vec3 q = transformPoint(m, p);
        for (size_t c = 0; c < 3; ++c) {
          ia[c] = std::fmin(ia[c], q[c]);
          ib[c] = std::fmax(ib[c], q[c]);
        }
      }
    a = ia;
    b = ib;
  }
  lo = a;
  hi = b;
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
  if (times.size() < 2 || t <= times.front()) { k = 0; u = 0; return; }
  if (t >= times.back()) { k = times.size() - 1; u = 0; return; }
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
    auto value = [&](size_t key, size_t c) { return cubic ? ch.values[(key * 3 + 1) * n + c] : ch.values[key * n + c]; };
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
      case AnimationChannel::Path::Translation: node.hasMatrix = false; for (size_t c = 0; c < 3; ++c) node.translation[c] = v[c]; break;
      case AnimationChannel::Path::Rotation: node.hasMatrix = false; for (size_t c = 0; c < 4; ++c) node.rotation[c] = v[c]; break;
      case AnimationChannel::Path::Scale: node.hasMatrix = false; for (size_t c = 0; c < 3; ++c) node.scale[c] = v[c]; break;
      case AnimationChannel::Path::Weights: node.weights = v; break;
    }
  }
}

}  // namespace toonbake::rt
