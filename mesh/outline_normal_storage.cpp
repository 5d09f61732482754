#include "mesh/outline_normal_storage.h"

#include <cmath>

namespace toonbake {

namespace {

double signNotZero(double x) { return x < 0 ? -1.0 : 1.0; }

}  // namespace

void octEncode(const double v[3], float out[2]) {
  const double l1 = std::fabs(v[0]) + std::fabs(v[1]) + std::fabs(v[2]);
  if (!(l1 > 0)) {
    out[0] = out[1] = 0;
    return;
  }
  double x = v[0] / l1, y = v[1] / l1;
  if (v[2] < 0) {
    const double ox = (1 - std::fabs(y)) * signNotZero(x);
    const double oy = (1 - std::fabs(x)) * signNotZero(y);
    x = ox;
    y = oy;
  }
  out[0] = float(x);
  out[1] = float(y);
}

void octDecode(const float in[2], double v[3]) {
  double x = in[0], y = in[1];
  const double z = 1 - std::fabs(x) - std::fabs(y);
  if (z < 0) {
    const double ox = (1 - std::fabs(y)) * signNotZero(x);
    const double oy = (1 - std::fabs(x)) * signNotZero(y);
    x = ox;
    y = oy;
  }
  const double len = std::sqrt(x * x + y * y + z * z);
  v[0] = x / len;
  v[1] = y / len;
  v[2] = z / len;
}

void requireTangentFrame(const Primitive& primitive, const std::string& where) {
  const Attribute* nrm = primitive.find("NORMAL");
  const Attribute* tan = primitive.find("TANGENT");
  if (!nrm || nrm->components != 3)
    throw AssetError(where, "--outline-normals tangent needs NORMAL on every outlined primitive; this one has none");
  if (!tan || tan->components != 4)
    throw AssetError(where,
                     "--outline-normals tangent needs TANGENT (no MikkTSpace generator is available on this "
                     "system): export tangents with the model, or use --outline-normals object");
}

void storeObjectSpace(Primitive& primitive, const float* normals) {
  const size_t n = primitive.vertexCount();
  Attribute* a = primitive.find(kOutlineNormalSemantic);
  if (!a) {
    primitive.attributes.push_back(Attribute{});
    a = &primitive.attributes.back();
    a->semantic = kOutlineNormalSemantic;
  }
  a->components = 3;
  a->sourceType = ComponentType::Float;
  a->sourceNormalized = false;
  a->data.assign(normals, normals + 3 * n);
}

int storeTangentSpace(Primitive& primitive, const float* normals, const std::string& where, size_t& invalidFrames) {
  requireTangentFrame(primitive, where);
  const Attribute* nrm = primitive.find("NORMAL");
  const Attribute* tan = primitive.find("TANGENT");
  const size_t n = primitive.vertexCount();
  std::vector<float> uv(2 * n);
  for (size_t i = 0; i < n; ++i) {
    const float* N = &nrm->data[3 * i];
    const float* T = &tan->data[4 * i];
    const float* o = normals + 3 * i;
    double nx = N[0], ny = N[1], nz = N[2];
    const double nl = std::sqrt(nx * nx + ny * ny + nz * nz);
    double tx = T[0], ty = T[1], tz = T[2];
    bool ok = nl > 0 && std::isfinite(nl);
    if (ok) {
      nx /= nl, ny /= nl, nz /= nl;
      const double d = tx * nx + ty * ny + tz * nz;
      tx -= d * nx, ty -= d * ny, tz -= d * nz;
      const double tl = std::sqrt(tx * tx + ty * ty + tz * tz);
      ok = tl > 1e-6 && std::isfinite(tl);
      if (ok) tx /= tl, ty /= tl, tz /= tl;
    }
    if (!ok || (o[0] == 0 && o[1] == 0 && o[2] == 0)) {
      if (!ok) ++invalidFrames;
      uv[2 * i] = uv[2 * i + 1] = 0;  // decodes to N itself
      continue;
    }
    const double w = T[3] < 0 ? -1.0 : 1.0;
    const double bx = (ny * tz - nz * ty) * w, by = (nz * tx - nx * tz) * w, bz = (nx * ty - ny * tx) * w;
    const double local[3] = {o[0] * tx + o[1] * ty + o[2] * tz, o[0] * bx + o[1] * by + o[2] * bz,
                             o[0] * nx + o[1] * ny + o[2] * nz};
    octEncode(local, &uv[2 * i]);
  }
  int set = 0;
  while (primitive.find("TEXCOORD_" + std::to_string(set))) ++set;
  Attribute a;
  a.semantic = "TEXCOORD_" + std::to_string(set);
  a.components = 2;
  a.data = std::move(uv);
  primitive.attributes.push_back(std::move(a));
  return set;
}

}  // namespace toonbake
