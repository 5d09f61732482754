#include "bake/batching/baked_transform.h"

#include <algorithm>
#include <cmath>

#include "scene/scene_ops.h"

namespace toonbake {

Aabb positionBounds(const Primitive& p) {
  Aabb box;
  const Attribute* pos = p.find("POSITION");
  if (!pos || pos->components != 3) return box;
  for (size_t v = 0; v < pos->count(); ++v) box.add(glm::dvec3(glm::make_vec3(&pos->data[v * 3])));
  return box;
}

namespace {
// Inverse transpose of the 3x3 part, up to a positive factor (the adjugate
// transpose divided by |det|): renormalised afterwards, so the scale is moot,
// but the sign must not flip with a mirror. Written out: glm::inverseTranspose
// would also divide by det (other bits, and nothing gained).
glm::dmat3 normalMatrix(const Mat4& m) {
  const double a = m[0], b = m[4], c = m[8], d = m[1], e = m[5], f = m[9], g = m[2], h = m[6], i = m[10];
  // cofactor matrix, one row per glm::dvec3
  const glm::dvec3 row0(e * i - f * h, -(d * i - f * g), d * h - e * g);
  const glm::dvec3 row1(-(b * i - c * h), a * i - c * g, -(a * h - b * g));
  const glm::dvec3 row2(b * f - c * e, -(a * f - c * d), a * e - b * d);
  const double det = glm::dot(glm::dvec3(a, b, c), row0);
  const double s = det < 0 ? -1.0 : 1.0;
  // n' = cof * n: GLM is column-major, so the rows go in transposed.
  return glm::transpose(glm::dmat3(row0 * s, row1 * s, row2 * s));
}

// Divides by the length (not glm::normalize: that multiplies by inversesqrt).
void normalize3(glm::dvec3& v) {
  const double len = glm::length(v);
  if (len > 0 && std::isfinite(len)) v /= len;
}
}  // namespace

Aabb transformBounds(const Aabb& box, const Mat4& m) {
  Aabb out;
  if (box.empty()) return out;
  const glm::dmat4 g = toGlm(m);
  for (int c = 0; c < 8; ++c) out.add(transformPoint(g, box.corner(c)));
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
  const glm::dmat4 g = toGlm(m);
  const glm::dmat3 nm = normalMatrix(m), linear(g);
  const double handedness = det < 0 ? -1.0 : 1.0;

  for (Attribute& out : dst.attributes) {
    const Attribute* in = src.find(out.semantic);
    const size_t k = size_t(out.components);
    if (!in) {  // only COLOR_0 may be missing (the caller groups by the rest)
      for (size_t v = 0; v < n * k; ++v) out.data.push_back(1.0f);
      continue;
    }
    const float* d = in->data.data();
    // The transformed streams are written in place (one resize, no
    // per-vertex insert).
    auto grow = [&](size_t components) {
      const size_t at = out.data.size();
      out.data.resize(at + n * components);
      return out.data.data() + at;
    };
    if (out.semantic == "POSITION") {
      float* w = grow(3);
      for (size_t v = 0; v < n; ++v, w += 3) {
        const glm::dvec3 p = transformPoint(g, glm::dvec3(glm::make_vec3(d + v * 3)));
        w[0] = float(p.x), w[1] = float(p.y), w[2] = float(p.z);
      }
    } else if (out.semantic == "NORMAL" || out.semantic == "_OUTLINE_NORMAL") {
      float* w = grow(3);
      for (size_t v = 0; v < n; ++v, w += 3) {
        glm::dvec3 r = nm * glm::dvec3(glm::make_vec3(d + v * 3));
        // A zero outline normal means "none computed": keep it zero.
        normalize3(r);
        w[0] = float(r.x), w[1] = float(r.y), w[2] = float(r.z);
      }
    } else if (out.semantic == "TANGENT" && in->components == 4) {
      float* w = grow(4);
      for (size_t v = 0; v < n; ++v, w += 4) {
        glm::dvec3 r = linear * glm::dvec3(glm::make_vec3(d + v * 4));
        normalize3(r);
        w[0] = float(r.x), w[1] = float(r.y), w[2] = float(r.z), w[3] = float(d[v * 4 + 3] * handedness);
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
  const glm::dmat4 g = toGlm(m);
  glm::dvec3 cols[3];
  for (int c = 0; c < 3; ++c) {
    // 0 + x*x + y*y + z*z before: the same bits (a square is never -0).
    const double len = glm::length(glm::dvec3(g[c]));
    if (!(len > 1e-12) || !std::isfinite(len)) return std::nullopt;
    r.scale[size_t(c)] = len;
    cols[c] = glm::dvec3(g[c]) / len;
  }
  for (int a = 0; a < 3; ++a)
    for (int b = a + 1; b < 3; ++b)
      if (std::fabs(glm::dot(cols[a], cols[b])) > 1e-5) return std::nullopt;  // shear
  if (determinant3x3(m) <= 0) return std::nullopt;                            // mirrored
  // Rotation matrix R[row][col] = cols[col][row] to a quaternion (Shepperd).
  const double r00 = cols[0][0], r11 = cols[1][1], r22 = cols[2][2];
  const double r01 = cols[1][0], r10 = cols[0][1], r02 = cols[2][0], r20 = cols[0][2], r12 = cols[2][1],
               r21 = cols[1][2];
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
