#include "baked_transform.h"

#include <algorithm>
#include <cmath>

#include "scene_ops.h"

namespace toonbake {

void Aabb::add(const std::array<double, 3>& p) {
  for (size_t i = 0; i < 3; ++i) {
    min[i] = std::min(min[i], p[i]);
    max[i] = std::max(max[i], p[i]);
  }
}

void Aabb::add(const Aabb& b) {
  if (b.empty()) return;
  add(b.min);
  add(b.max);
}

std::array<double, 3> Aabb::center() const {
  return {(min[0] + max[0]) * 0.5, (min[1] + max[1]) * 0.5, (min[2] + max[2]) * 0.5};
}

Aabb positionBounds(const Primitive& p) {
  Aabb box;
  const Attribute* pos = p.find("POSITION");
  if (!pos || pos->components != 3) return box;
  for (size_t v = 0; v < pos->count(); ++v)
    box.add(std::array<double, 3>{double(pos->data[v * 3]), double(pos->data[v * 3 + 1]), double(pos->data[v * 3 + 2])});
  return box;
}

namespace {
std::array<double, 3> transformPoint(const Mat4& m, double x, double y, double z) {
  return {m[0] * x + m[4] * y + m[8] * z + m[12], m[1] * x + m[5] * y + m[9] * z + m[13],
          m[2] * x + m[6] * y + m[10] * z + m[14]};
}

// Inverse transpose of the 3x3 part, up to a positive factor (the adjugate
// transpose divided by |det|): renormalised afterwards, so the scale is moot,
// but the sign must not flip with a mirror.
std::array<double, 9> normalMatrix(const Mat4& m) {
  const double a = m[0], b = m[4], c = m[8], d = m[1], e = m[5], f = m[9], g = m[2], h = m[6], i = m[10];
  // cofactor matrix (row-major here: r[row*3+col])
  std::array<double, 9> cof = {e * i - f * h, -(d * i - f * g), d * h - e * g, -(b * i - c * h), a * i - c * g,
                               -(a * h - b * g),  b * f - c * e,  -(a * f - c * d), a * e - b * d};
  const double det = a * cof[0] + b * cof[1] + c * cof[2];
  const double s = det < 0 ? -1.0 : 1.0;
  for (double& v : cof) v *= s;
  return cof;  // n' = cof * n (row-major)
}

void normalize3(double v[3]) {
  const double len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (len > 0 && std::isfinite(len))
    for (int k = 0; k < 3; ++k) v[k] /= len;
}
}  // namespace

Aabb transformBounds(const Aabb& box, const Mat4& m) {
  Aabb out;
  if (box.empty()) return out;
  for (int c = 0; c < 8; ++c)
    out.add(transformPoint(m, (c & 1) ? box.max[0] : box.min[0], (c & 2) ? box.max[1] : box.min[1],
                           (c & 4) ? box.max[2] : box.min[2]));
  return out;
}

Mat4 relativeTo(const std::array<double, 3>& origin, const Mat4& m) {
  Mat4 t = kIdentity;
  t[12] = -origin[0];
  t[13] = -origin[1];
  t[14] = -origin[2];
  return multiply(t, m);
}

void appendTransformed(const Primitive& src, const Mat4& m, Primitive& dst) {
  const size_t base = dst.vertexCount();
  const size_t n = src.vertexCount();
  const double det = determinant3x3(m);
  const std::array<double, 9> nm = normalMatrix(m);
  const double handedness = det < 0 ? -1.0 : 1.0;

  for (Attribute& out : dst.attributes) {
    const Attribute* in = src.find(out.semantic);
    const size_t k = size_t(out.components);
    out.data.reserve(out.data.size() + n * k);
    if (!in) {  // only COLOR_0 may be missing (the caller groups by the rest)
      for (size_t v = 0; v < n * k; ++v) out.data.push_back(1.0f);
      continue;
    }
    const float* d = in->data.data();
    if (out.semantic == "POSITION") {
      for (size_t v = 0; v < n; ++v) {
        const auto p = transformPoint(m, d[v * 3], d[v * 3 + 1], d[v * 3 + 2]);
        for (double c : p) out.data.push_back(float(c));
      }
    } else if (out.semantic == "NORMAL" || out.semantic == "_OUTLINE_NORMAL") {
      for (size_t v = 0; v < n; ++v) {
        const double x = d[v * 3], y = d[v * 3 + 1], z = d[v * 3 + 2];
        double r[3] = {nm[0] * x + nm[1] * y + nm[2] * z, nm[3] * x + nm[4] * y + nm[5] * z,
                       nm[6] * x + nm[7] * y + nm[8] * z};
        // A zero outline normal means "none computed": keep it zero.
        normalize3(r);
        for (double c : r) out.data.push_back(float(c));
      }
    } else if (out.semantic == "TANGENT" && in->components == 4) {
      for (size_t v = 0; v < n; ++v) {
        const double x = d[v * 4], y = d[v * 4 + 1], z = d[v * 4 + 2];
        double r[3] = {m[0] * x + m[4] * y + m[8] * z, m[1] * x + m[5] * y + m[9] * z, m[2] * x + m[6] * y + m[10] * z};
        normalize3(r);
        for (double c : r) out.data.push_back(float(c));
        out.data.push_back(float(d[v * 4 + 3] * handedness));
      }
    } else if (in->components == out.components) {
      out.data.insert(out.data.end(), in->data.begin(), in->data.end());
    } else {  // COLOR_0 VEC3 into a VEC4 layout
      for (size_t v = 0; v < n; ++v) {
        for (size_t c = 0; c < 3; ++c) out.data.push_back(d[v * 3 + c]);
        out.data.push_back(1.0f);
      }
    }
  }

  const size_t elements = src.elementCount();
  dst.indices.reserve(dst.indices.size() + elements);
  for (size_t t = 0; t + 3 <= elements; t += 3) {
    uint32_t a = src.hasIndices ? src.indices[t] : uint32_t(t);
    uint32_t b = src.hasIndices ? src.indices[t + 1] : uint32_t(t + 1);
    uint32_t c = src.hasIndices ? src.indices[t + 2] : uint32_t(t + 2);
    if (det < 0) std::swap(b, c);
    dst.indices.push_back(uint32_t(base) + a);
    dst.indices.push_back(uint32_t(base) + b);
    dst.indices.push_back(uint32_t(base) + c);
  }
  dst.hasIndices = true;
}

std::optional<Trs> decomposeTrs(const Mat4& m) {
  Trs r;
  r.translation = {m[12], m[13], m[14]};
  double cols[3][3];
  for (int c = 0; c < 3; ++c) {
    double len = 0;
    for (int k = 0; k < 3; ++k) len += m[c * 4 + k] * m[c * 4 + k];
    len = std::sqrt(len);
    if (!(len > 1e-12) || !std::isfinite(len)) return std::nullopt;
    r.scale[size_t(c)] = len;
    for (int k = 0; k < 3; ++k) cols[c][k] = m[c * 4 + k] / len;
  }
  for (int a = 0; a < 3; ++a)
    for (int b = a + 1; b < 3; ++b) {
      const double dot = cols[a][0] * cols[b][0] + cols[a][1] * cols[b][1] + cols[a][2] * cols[b][2];
      if (std::fabs(dot) > 1e-5) return std::nullopt;  // shear
    }
  if (determinant3x3(m) <= 0) return std::nullopt;  // mirrored
  // Rotation matrix R[row][col] = cols[col][row] to a quaternion (Shepperd).
  const double r00 = cols[0][0], r11 = cols[1][1], r22 = cols[2][2];
  const double r01 = cols[1][0], r10 = cols[0][1], r02 = cols[2][0], r20 = cols[0][2], r12 = cols[2][1], r21 = cols[1][2];
  double x, y, z, w;
  const double trace = r00 + r11 + r22;
  if (trace > 0) {
    const double s = std::sqrt(trace + 1.0) * 2;
    w = 0.25 * s, x = (r21 - r12) / s, y = (r02 - r20) / s, z = (r10 - r01) / s;
  } else if (r00 > r11 && r00 > r22) {
    const double s = std::sqrt(1.0 + r00 - r11 - r22) * 2;
    w = (r21 - r12) / s, x = 0.25 * s, y = (r01 + r10) / s, z = (r02 + r20) / s;
  } else if (r11 > r22) {
    const double s = std::sqrt(1.0 + r11 - r00 - r22) * 2;
    w = (r02 - r20) / s, x = (r01 + r10) / s, y = 0.25 * s, z = (r12 + r21) / s;
  } else {
    const double s = std::sqrt(1.0 + r22 - r00 - r11) * 2;
    w = (r10 - r01) / s, x = (r02 + r20) / s, y = (r12 + r21) / s, z = 0.25 * s;
  }
  const double len = std::sqrt(x * x + y * y + z * z + w * w);
  r.rotation = {x / len, y / len, z / len, w / len};
  return r;
}

}  // namespace toonbake
