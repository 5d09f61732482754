#include "mesh/outline_normals.h"

#include <chrono>
#include <cmath>

#include "mesh/angle_weighted_normals.h"
#include "mesh/outline_normal_storage.h"
#include "mesh/outline_selection.h"
#include "mesh/position_weld.h"

namespace toonbake {

namespace {

bool isOutlinable(const Primitive& p) {
  const Attribute* pos = p.find("POSITION");
  return p.mode == PrimitiveMode::Triangles && pos && pos->components == 3 && pos->count() > 0;
}

// Unit vector from three doubles; false when zero or not finite.
bool normalized(const double* s, float out[3]) {
  const double len = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
  if (!(len > 0) || !std::isfinite(len)) return false;
  const double inv = 1 / len;
  for (int k = 0; k < 3; ++k) out[k] = float(s[k] * inv);
  return std::isfinite(out[0]) && std::isfinite(out[1]) && std::isfinite(out[2]);
}

bool normalizedFloat(const float* v, float out[3]) {
  const double d[3] = {v[0], v[1], v[2]};
  return normalized(d, out);
}

double angleBetween(const float* a, const float* b) {
  const double a0 = a[0], a1 = a[1], a2 = a[2], b0 = b[0], b1 = b[1], b2 = b[2];
  const double c0 = a1 * b2 - a2 * b1, c1 = a2 * b0 - a0 * b2, c2 = a0 * b1 - a1 * b0;
  return angleFromSinCos(std::sqrt(c0 * c0 + c1 * c1 + c2 * c2), a0 * b0 + a1 * b1 + a2 * b2);
}

}  // namespace

bool parseOutlineNormalMode(const std::string& text, OutlineNormalOptions& options) {
  if (text == "none") {
    options.enabled = false;
    return true;
  }
  if (text == "auto") options.mode = OutlineNormalMode::Auto;
  else if (text == "object") options.mode = OutlineNormalMode::Object;
  else if (text == "tangent") options.mode = OutlineNormalMode::Tangent;
  else return false;
  options.enabled = true;
  return true;
}

const char* outlineNormalModeName(const OutlineNormalOptions& options) {
  if (!options.enabled) return "none";
  switch (options.mode) {
    case OutlineNormalMode::Auto: return "auto";
    case OutlineNormalMode::Object: return "object";
    case OutlineNormalMode::Tangent: return "tangent";
  }
  return "?";
}

MeshOutlineNormals computeOutlineNormals(const Mesh& mesh, double weldTolerance, int threads) {
  MeshOutlineNormals out;
  OutlineNormalStats& st = out.stats;
  out.perPrimitive.resize(mesh.primitives.size());

  // All triangle primitives as one vertex array and one triangle list.
  std::vector<size_t> base(mesh.primitives.size(), 0);
  size_t vertexCount = 0, triangleCount = 0;
  for (size_t p = 0; p < mesh.primitives.size(); ++p) {
    const Primitive& prim = mesh.primitives[p];
    if (!isOutlinable(prim)) continue;
    base[p] = vertexCount;
    vertexCount += prim.vertexCount();
    triangleCount += prim.elementCount() / 3;
  }
  st.vertices = vertexCount;
  st.triangles = triangleCount;
  if (vertexCount == 0) return out;
  if (vertexCount >= 0xFFFFFFFFull) throw AssetError("", "mesh has too many vertices for outline normals");

  std::vector<float> xyz(3 * vertexCount);
  std::vector<uint8_t> group(vertexCount);
  for (size_t p = 0; p < mesh.primitives.size(); ++p) {
    const Primitive& prim = mesh.primitives[p];
    if (!isOutlinable(prim)) continue;
    const Attribute& pos = *prim.find("POSITION");
    const size_t n = prim.vertexCount();
    std::copy(pos.data.begin(), pos.data.begin() + ptrdiff_t(3 * n), xyz.begin() + ptrdiff_t(3 * base[p]));
    // Never weld across skins: skinned and rigid geometry are separate groups.
    const uint8_t g = prim.find("JOINTS_0") ? 1 : 0;
    std::fill(group.begin() + ptrdiff_t(base[p]), group.begin() + ptrdiff_t(base[p] + n), g);
  }

  const WeldResult weld = weldPositions(xyz.data(), vertexCount, group.data(), weldTolerance);
  group = {};
  st.clusters = weld.clusterCount();
  st.weldedVertices = vertexCount - weld.clusterCount();
  st.tolerance = weld.tolerance;
  st.nonFinitePositions = weld.nonFinite;

  // Triangles over welded points, each point at its canonical position.
  const size_t clusters = weld.clusterCount();
  std::vector<float> clusterXyz(3 * clusters);
  for (size_t c = 0; c < clusters; ++c)
    for (int k = 0; k < 3; ++k) clusterXyz[3 * c + size_t(k)] = xyz[3 * size_t(weld.firstVertex[c]) + size_t(k)];
  // The triangles as global vertex ids (out-of-range ones dropped and counted);
  // As vertex ids they are only needed for own-face fallbacks (rare): built then.
  size_t badIndexTriangles = 0;
  auto gatherTriangles = [&](bool asClusters) {
    std::vector<uint32_t> tris;
    tris.reserve(3 * triangleCount);
    badIndexTriangles = 0;
    for (size_t p = 0; p < mesh.primitives.size(); ++p) {
      const Primitive& prim = mesh.primitives[p];
      if (!isOutlinable(prim)) continue;
      const size_t n = prim.vertexCount();
      const size_t elements = prim.elementCount() / 3 * 3;
      const uint32_t* idx = prim.hasIndices ? prim.indices.data() : nullptr;
      for (size_t e = 0; e < elements; e += 3) {
        const size_t l0 = idx ? idx[e] : e, l1 = idx ? idx[e + 1] : e + 1, l2 = idx ? idx[e + 2] : e + 2;
        if (l0 >= n || l1 >= n || l2 >= n) {
          ++badIndexTriangles;
          continue;
        }
        const size_t v0 = base[p] + l0, v1 = base[p] + l1, v2 = base[p] + l2;
        if (asClusters) tris.insert(tris.end(), {weld.cluster[v0], weld.cluster[v1], weld.cluster[v2]});
        else tris.insert(tris.end(), {uint32_t(v0), uint32_t(v1), uint32_t(v2)});
      }
    }
    return tris;
  };
  std::vector<uint8_t> referenced(clusters, 0);
  AngleWeightedSums sums;
  {
    const std::vector<uint32_t> clusterTris = gatherTriangles(true);
    for (uint32_t c : clusterTris) referenced[c] = 1;
    sums = angleWeightedSums(clusterXyz.data(), clusters, clusterTris.data(), clusterTris.size() / 3, threads);
  }
  clusterXyz = {};
  st.degenerateTriangles = sums.degenerateTriangles + badIndexTriangles;

  // Own-face sums (unwelded) for fallbacks without a NORMAL, computed once if needed.
  AngleWeightedSums own;
  bool ownDone = false;

  double angleSum = 0;
  for (size_t p = 0; p < mesh.primitives.size(); ++p) {
    const Primitive& prim = mesh.primitives[p];
    if (!isOutlinable(prim)) continue;
    const size_t n = prim.vertexCount();
    const Attribute* nrm = prim.find("NORMAL");
    if (nrm && (nrm->components != 3 || nrm->count() != n)) nrm = nullptr;
    std::vector<float>& result = out.perPrimitive[p];
    result.assign(3 * n, 0.0f);
    for (size_t i = 0; i < n; ++i) {
      const size_t v = base[p] + i;
      const uint32_t c = weld.cluster[v];
      float* o = &result[3 * i];
      float original[3];
      const bool hasOriginal = nrm && normalizedFloat(&nrm->data[3 * i], original);
      bool done = sumIsUsable(&sums.sum[3 * size_t(c)], sums.weight[c]) && normalized(&sums.sum[3 * size_t(c)], o);
      if (!done) {
        if (!referenced[c]) ++st.unreferencedVertices;
        if (hasOriginal) {
          std::copy(original, original + 3, o);
          done = true;
        } else if (referenced[c]) {
          if (!ownDone) {
            const std::vector<uint32_t> tris = gatherTriangles(false);
            own = angleWeightedSums(xyz.data(), vertexCount, tris.data(), tris.size() / 3, threads);
            ownDone = true;
          }
          done = sumIsUsable(&own.sum[3 * v], own.weight[v]) && normalized(&own.sum[3 * v], o);
          if (!done) o[0] = o[1] = o[2] = 0;
        }
        if (referenced[c]) ++(done ? st.fallbacks : st.unresolved);
      }
      if (done && hasOriginal) {
        const double a = angleBetween(o, original);
        angleSum += a;
        st.maxAngleDeg = std::max(st.maxAngleDeg, a);
        ++st.comparedNormals;
      }
    }
  }
  constexpr double kDeg = 57.29577951308232;
  st.meanAngleDeg = st.comparedNormals ? angleSum / double(st.comparedNormals) * kDeg : 0;
  st.maxAngleDeg *= kDeg;
  return out;
}

Json bakeOutlineNormals(Scene& scene, const OutlineNormalOptions& options) {
  Json report = Json::object();
  report["mode"] = outlineNormalModeName(options);
  report["weldTolerance"] = options.weldTolerance;
  Json meshes = Json::array();
  if (!options.enabled) {
    report["meshes"] = meshes;
    return report;
  }
  std::vector<bool> chosen(scene.meshes.size(), true);
  if (options.mode == OutlineNormalMode::Auto) chosen = meshesWithHullOutline(scene);
  const bool tangent =
      options.mode == OutlineNormalMode::Tangent || (options.mode == OutlineNormalMode::Auto && options.autoTangent);

  // Refuse before changing anything.
  if (tangent)
    for (size_t m = 0; m < scene.meshes.size(); ++m) {
      if (!chosen[m]) continue;
      for (size_t p = 0; p < scene.meshes[m].primitives.size(); ++p)
        if (isOutlinable(scene.meshes[m].primitives[p]))
          requireTangentFrame(scene.meshes[m].primitives[p],
                              "/meshes/" + std::to_string(m) + "/primitives/" + std::to_string(p));
    }

  size_t baked = 0, vertices = 0, triangles = 0, fallbacks = 0, unresolved = 0, degenerate = 0;
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    if (!chosen[m]) continue;
    Mesh& mesh = scene.meshes[m];
    const auto start = std::chrono::steady_clock::now();
    MeshOutlineNormals r = computeOutlineNormals(mesh, options.weldTolerance, options.threads);
    if (r.stats.vertices == 0) continue;
    Json sets = Json::array();
    size_t invalidFrames = 0;
    for (size_t p = 0; p < mesh.primitives.size(); ++p) {
      if (r.perPrimitive[p].empty()) continue;
      if (tangent)
        sets.push_back(storeTangentSpace(mesh.primitives[p], r.perPrimitive[p].data(),
                                         "/meshes/" + std::to_string(m) + "/primitives/" + std::to_string(p),
                                         invalidFrames));
      else storeObjectSpace(mesh.primitives[p], r.perPrimitive[p].data());
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    const OutlineNormalStats& s = r.stats;
    Json j = Json::object();
    j["mesh"] = m;
    j["name"] = mesh.name;
    j["storage"] = tangent ? "tangent" : "object";
    if (tangent) {
      j["texcoordSets"] = sets;
      j["invalidTangentFrames"] = invalidFrames;
    }
    j["vertices"] = s.vertices;
    j["triangles"] = s.triangles;
    j["clusters"] = s.clusters;
    j["weldedVertices"] = s.weldedVertices;
    j["tolerance"] = s.tolerance;
    j["degenerateTriangles"] = s.degenerateTriangles;
    j["fallbacks"] = s.fallbacks;
    j["unresolved"] = s.unresolved;
    j["unreferencedVertices"] = s.unreferencedVertices;
    j["nonFinitePositions"] = s.nonFinitePositions;
    j["comparedNormals"] = s.comparedNormals;
    j["maxAngleDeg"] = s.maxAngleDeg;
    j["meanAngleDeg"] = s.meanAngleDeg;
    j["milliseconds"] = ms;
    meshes.push_back(std::move(j));
    ++baked;
    vertices += s.vertices;
    triangles += s.triangles;
    fallbacks += s.fallbacks;
    unresolved += s.unresolved;
    degenerate += s.degenerateTriangles;
  }
  report["meshesBaked"] = baked;
  report["vertices"] = vertices;
  report["triangles"] = triangles;
  report["fallbacks"] = fallbacks;
  report["unresolved"] = unresolved;
  report["degenerateTriangles"] = degenerate;
  report["meshes"] = std::move(meshes);
  return report;
}

}  // namespace toonbake
