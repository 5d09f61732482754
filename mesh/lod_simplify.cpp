#include "mesh/lod_simplify.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <meshoptimizer.h>

#include "mesh/position_weld.h"

namespace toonbake {

bool isZeroAreaTriangle(const float* a, const float* b, const float* c) {
  double u[3], v[3], w[3];
  for (int k = 0; k < 3; ++k) u[k] = double(b[k]) - a[k], v[k] = double(c[k]) - a[k], w[k] = double(c[k]) - b[k];
  const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  const double longest = std::max({u[0] * u[0] + u[1] * u[1] + u[2] * u[2], v[0] * v[0] + v[1] * v[1] + v[2] * v[2],
                                   w[0] * w[0] + w[1] * w[1] + w[2] * w[2]});
  const double area2 = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  return !(area2 > 1e-12 * longest);
}

TriangleSoup triangleSoup(const Primitive& p) {
  TriangleSoup s;
  const Attribute* pos = p.find("POSITION");
  if (p.mode != PrimitiveMode::Triangles || !pos || pos->components != 3) return s;
  s.positions = pos->data;
  if (p.hasIndices) {
    s.indices.assign(p.indices.begin(), p.indices.begin() + ptrdiff_t(p.indices.size() / 3 * 3));
  } else {
    s.indices.resize(pos->count() / 3 * 3);
    std::iota(s.indices.begin(), s.indices.end(), 0u);
  }
  return s;
}

TriangleSoup triangleSoup(const Mesh& mesh) {
  TriangleSoup all;
  for (const Primitive& p : mesh.primitives) {
    TriangleSoup s = triangleSoup(p);
    const uint32_t base = uint32_t(all.positions.size() / 3);
    all.positions.insert(all.positions.end(), s.positions.begin(), s.positions.end());
    for (uint32_t i : s.indices) all.indices.push_back(base + i);
  }
  return all;
}

namespace {

// An attribute like a (semantic, shape, source type) with room for `count`
// values and none copied.
Attribute attributeShell(const Attribute& a, size_t count) {
  Attribute b;
  b.semantic = a.semantic;
  b.components = a.components;
  b.sourceType = a.sourceType;
  b.sourceNormalized = a.sourceNormalized;
  b.data.resize(count * size_t(a.components));
  return b;
}

// Every attribute stream remapped through `remap` (old vertex -> new, ~0u = dropped).
Primitive withVertices(const Primitive& src, const std::vector<unsigned int>& remap, size_t newCount,
                       std::vector<uint32_t> indices) {
  Primitive out;
  out.mode = src.mode;
  out.material = src.material;
  out.extensions = src.extensions;
  out.extras = src.extras;
  out.hasIndices = true;
  out.indices = std::move(indices);
  for (const Attribute& a : src.attributes) {
    Attribute b = attributeShell(a, newCount);
    const size_t n = a.count(), c = size_t(a.components);
    for (size_t v = 0; v < n; ++v)
      if (remap[v] != ~0u) std::copy_n(a.data.begin() + ptrdiff_t(v * c), c, b.data.begin() + ptrdiff_t(remap[v] * c));
    out.attributes.push_back(std::move(b));
  }
  return out;
}

}  // namespace

std::vector<uint32_t> compactIndices(const std::vector<uint32_t>& indices, size_t vertexCount,
                                     std::vector<uint32_t>& used) {
  std::vector<uint32_t> slot(vertexCount, UINT32_MAX), out;
  out.reserve(indices.size());
  for (uint32_t v : indices) {
    if (slot[v] == UINT32_MAX) slot[v] = uint32_t(used.size()), used.push_back(v);
    out.push_back(slot[v]);
  }
  return out;
}

Primitive primitiveOverVertices(const Primitive& src, const std::vector<uint32_t>& vertices,
                                std::vector<uint32_t> indices) {
  Primitive out;
  out.mode = src.mode;
  out.material = src.material;
  out.hasIndices = true;
  out.indices = std::move(indices);
  for (const Attribute& a : src.attributes) {
    Attribute b = attributeShell(a, vertices.size());
    b.encoding = a.encoding;
    b.encodingNormalized = a.encodingNormalized;
    const size_t c = size_t(a.components);
    for (size_t k = 0; k < vertices.size(); ++k)
      std::copy_n(a.data.begin() + ptrdiff_t(c * vertices[k]), c, b.data.begin() + ptrdiff_t(c * k));
    out.attributes.push_back(std::move(b));
  }
  return out;
}

SimplifyInput prepareSimplify(const Primitive& p) {
  SimplifyInput in;
  const Attribute* pos = p.find("POSITION");
  const size_t vertexCount = p.vertexCount();
  if (p.mode != PrimitiveMode::Triangles || !pos || pos->components != 3 || vertexCount == 0) {
    in.primitive = p;
    return in;
  }
  in.simplifiable = true;
  std::vector<uint32_t> indices;
  if (p.hasIndices) indices = p.indices;
  else {
    indices.resize(vertexCount);
    std::iota(indices.begin(), indices.end(), 0u);
  }
  indices.resize(indices.size() / 3 * 3);

  // 1. Merge vertices equal in every attribute (lossless; non-indexed input
  //    would otherwise be all seams to meshopt and never simplify).
  std::vector<meshopt_Stream> streams;
  for (const Attribute& a : p.attributes)
    streams.push_back({a.data.data(), sizeof(float) * size_t(a.components), sizeof(float) * size_t(a.components)});
  std::vector<unsigned int> remap(vertexCount);
  const size_t unique = meshopt_generateVertexRemapMulti(remap.data(), indices.data(), indices.size(), vertexCount,
                                                         streams.data(), streams.size());
  std::vector<uint32_t> merged(indices.size());
  meshopt_remapIndexBuffer(merged.data(), indices.data(), indices.size(), remap.data());
  in.primitive = withVertices(p, remap, unique, std::move(merged));
  in.sourceOf.assign(unique, ~0u);
  for (size_t v = 0; v < vertexCount; ++v)
    if (remap[v] != ~0u && in.sourceOf[remap[v]] == ~0u) in.sourceOf[remap[v]] = uint32_t(v);  // ~0u: no index uses v
  const std::vector<float>& positions = in.primitive.find("POSITION")->data;

  // 2. Positions that are the same point up to float rounding (a seam whose
  //    two copies were computed separately, e.g. sin(2 pi) != 0) are given
  //    one value for the simplifier only: meshopt then sees a seam, which it
  //    collapses on both sides alike, instead of two open borders it must
  //    lock. The level's vertices keep their own bits (only indices change).
  const WeldResult weld = weldPositions(positions.data(), unique, nullptr, kDefaultWeldTolerance);
  in.seamPositions.resize(positions.size());
  for (size_t v = 0; v < unique; ++v)
    std::copy_n(&positions[3 * size_t(weld.firstVertex[weld.cluster[v]])], 3, &in.seamPositions[3 * v]);
  in.scale = meshopt_simplifyScale(positions.data(), unique, 12);
  return in;
}

SimplifiedIndices simplifyIndices(const SimplifyInput& in, size_t targetTriangles, double targetError,
                                  bool lockBorder) {
  SimplifiedIndices r;
  if (!in.simplifiable) {
    if (in.primitive.mode == PrimitiveMode::Triangles) r.triangles = in.primitive.elementCount() / 3;
    return r;
  }
  const Primitive& compact = in.primitive;
  const std::vector<float>& positions = compact.find("POSITION")->data;
  const std::vector<uint32_t>& merged = compact.indices;
  const size_t unique = compact.vertexCount();

  // 3. Simplify.
  const float relative = in.scale > 0 ? float(targetError / double(in.scale)) : 0.0f;
  std::vector<uint32_t> out(merged.size());
  float resultError = 0;
  const size_t targetIndices = targetTriangles * 3;
  out.resize(meshopt_simplify(out.data(), merged.data(), merged.size(), in.seamPositions.data(), unique, 12,
                              targetIndices, relative, lockBorder ? unsigned(meshopt_SimplifyLockBorder) : 0u,
                              &resultError));
  r.simplifierError = double(resultError) * double(in.scale);

  // 4. Drop zero-area triangles (in place: the kept ones move forward).
  size_t kept = 0;
  for (size_t t = 0; t + 2 < out.size(); t += 3) {
    const uint32_t a = out[t], b = out[t + 1], c = out[t + 2];
    if (a == b || b == c || a == c ||
        isZeroAreaTriangle(&positions[3 * size_t(a)], &positions[3 * size_t(b)], &positions[3 * size_t(c)])) {
      ++r.zeroAreaRemoved;
      continue;
    }
    out[kept++] = a, out[kept++] = b, out[kept++] = c;
  }
  out.resize(kept);
  r.triangles = kept / 3;
  r.indices = std::move(out);
  return r;
}

SimplifiedPrimitive finishSimplified(const SimplifyInput& in, SimplifiedIndices simplified) {
  SimplifiedPrimitive r;
  r.simplifierError = simplified.simplifierError;
  r.zeroAreaRemoved = simplified.zeroAreaRemoved;
  if (!in.simplifiable) {
    r.primitive = in.primitive;
    return r;
  }
  // 5. Order for the vertex cache, compact.
  const Primitive& compact = in.primitive;
  const size_t unique = compact.vertexCount();
  std::vector<uint32_t>& kept = simplified.indices;
  meshopt_optimizeVertexCache(kept.data(), kept.data(), kept.size(), unique);
  std::vector<unsigned int> fetch(unique);
  const size_t used = meshopt_optimizeVertexFetchRemap(fetch.data(), kept.data(), kept.size(), unique);
  std::vector<uint32_t> final(kept.size());
  meshopt_remapIndexBuffer(final.data(), kept.data(), kept.size(), fetch.data());
  r.primitive = withVertices(compact, fetch, used, std::move(final));
  r.sourceVertex.resize(used);
  for (size_t m = 0; m < unique; ++m)
    if (fetch[m] != ~0u) r.sourceVertex[fetch[m]] = in.sourceOf[m];
  return r;
}

SimplifiedPrimitive simplifyPrepared(const SimplifyInput& in, size_t targetTriangles, double targetError,
                                     bool lockBorder) {
  return finishSimplified(in, simplifyIndices(in, targetTriangles, targetError, lockBorder));
}

SimplifiedPrimitive simplifyPrimitive(const Primitive& p, size_t targetTriangles, double targetError, bool lockBorder) {
  return simplifyPrepared(prepareSimplify(p), targetTriangles, targetError, lockBorder);
}

}  // namespace toonbake
