// See similar_part.h.
#include "mesh/similar_part.h"

#include <algorithm>
#include <numeric>

#include "mesh/lod_simplify.h"
#include "scene/fnv1a.h"
#include "scene/math.h"

namespace toonbake {

namespace {

bool indexedTriangles(const Primitive& p) {
  return p.mode == PrimitiveMode::Triangles && p.hasIndices && p.targets.empty() && p.indices.size() % 3 == 0;
}

PrimitiveComponents componentsOf(const Primitive& p) {
  PrimitiveComponents out;
  if (!indexedTriangles(p)) return out;
  const size_t vertices = p.vertexCount(), triangles = p.indices.size() / 3;
  for (uint32_t v : p.indices)
    if (v >= vertices) return out;
  std::vector<uint32_t> parent(vertices);
  std::iota(parent.begin(), parent.end(), 0u);
  auto root = [&](uint32_t v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (size_t t = 0; t < triangles; ++t)
    for (size_t k = 1; k < 3; ++k) {
      const uint32_t a = root(p.indices[3 * t]), b = root(p.indices[3 * t + k]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  // Components numbered by first triangle; triangles bucketed by component.
  std::vector<uint32_t> slot(vertices, UINT32_MAX), of(triangles);
  std::vector<uint32_t> count;
  for (size_t t = 0; t < triangles; ++t) {
    const uint32_t r = root(p.indices[3 * t]);
    if (slot[r] == UINT32_MAX) slot[r] = uint32_t(count.size()), count.push_back(0), out.lowest.push_back(UINT32_MAX);
    of[t] = slot[r];
    ++count[of[t]];
    for (size_t k = 0; k < 3; ++k) out.lowest[of[t]] = std::min(out.lowest[of[t]], p.indices[3 * t + k]);
  }
  out.start.assign(count.size() + 1, 0);
  for (size_t c = 0; c < count.size(); ++c) out.start[c + 1] = out.start[c] + count[c];
  out.triangles.resize(triangles);
  std::vector<uint32_t> fill(out.start.begin(), out.start.end() - 1);
  for (size_t t = 0; t < triangles; ++t) out.triangles[fill[of[t]]++] = uint32_t(t);
  out.shape.resize(count.size());
  for (size_t c = 0; c < count.size(); ++c) {
    uint64_t h = fnv1a64(&count[c], sizeof count[c]);
    for (uint32_t i = out.start[c]; i < out.start[c + 1]; ++i) {
      const uint32_t rel[3] = {p.indices[3 * size_t(out.triangles[i])] - out.lowest[c],
                               p.indices[3 * size_t(out.triangles[i]) + 1] - out.lowest[c],
                               p.indices[3 * size_t(out.triangles[i]) + 2] - out.lowest[c]};
      h = fnv1a64Words(rel, sizeof rel, h);
    }
    out.shape[c] = h;
  }
  return out;
}

// Whether component b of q is component a of p shifted by one vertex offset.
bool sameShifted(const Primitive& p, const PrimitiveComponents& pc, size_t a, const Primitive& q,
                 const PrimitiveComponents& qc, size_t b) {
  const uint32_t na = pc.start[a + 1] - pc.start[a], nb = qc.start[b + 1] - qc.start[b];
  if (na != nb || pc.shape[a] != qc.shape[b]) return false;
  for (uint32_t i = 0; i < na; ++i)
    for (size_t k = 0; k < 3; ++k)
      if (p.indices[3 * size_t(pc.triangles[pc.start[a] + i]) + k] - pc.lowest[a] !=
          q.indices[3 * size_t(qc.triangles[qc.start[b] + i]) + k] - qc.lowest[b])
        return false;
  return true;
}

}  // namespace

MeshComponents meshComponents(const Mesh& mesh) {
  MeshComponents out;
  for (const Primitive& p : mesh.primitives) out.push_back(componentsOf(p));
  return out;
}

std::optional<SimilarPart> similarPart(const Mesh& original, const MeshComponents& oc, const Mesh& mesh,
                                       const MeshComponents& mc, double tolerance) {
  if (original.primitives.size() != mesh.primitives.size() || original.weights != mesh.weights ||
      oc.size() != original.primitives.size() || mc.size() != mesh.primitives.size())
    return std::nullopt;
  SimilarPart part;
  // The original's used vertices, and the same as the mesh has them: similarCopy compares the two.
  Mesh referenced, image;
  referenced.weights = image.weights = original.weights;
  for (size_t i = 0; i < original.primitives.size(); ++i) {
    const Primitive& p = original.primitives[i];
    const Primitive& q = mesh.primitives[i];
    if (!indexedTriangles(p) || !indexedTriangles(q) || oc[i].shape.empty() || p.indices.size() > q.indices.size() ||
        p.attributes.size() != q.attributes.size())
      return std::nullopt;
    for (size_t k = 0; k < p.attributes.size(); ++k)
      if (p.attributes[k].semantic != q.attributes[k].semantic ||
          p.attributes[k].components != q.attributes[k].components)
        return std::nullopt;
    const size_t n = p.vertexCount();

    // The original's components, each matched to the mesh's next one of the
    // same shape (sameShifted compares the shapes' hashes first).
    const PrimitiveComponents &mine = oc[i], &theirs = mc[i];
    std::vector<uint8_t> matched(theirs.shape.size(), 0);
    std::vector<uint32_t> vertexOf(n, UINT32_MAX);
    size_t next = 0;
    for (size_t a = 0; a < mine.shape.size(); ++a) {
      while (next < theirs.shape.size() && !sameShifted(p, mine, a, q, theirs, next)) ++next;
      if (next == theirs.shape.size()) return std::nullopt;
      const size_t b = next++;
      matched[b] = 1;
      for (uint32_t j = mine.start[a]; j < mine.start[a + 1]; ++j)
        for (size_t k = 0; k < 3; ++k) {
          const uint32_t v = p.indices[3 * size_t(mine.triangles[j]) + k];
          vertexOf[v] = v - mine.lowest[a] + theirs.lowest[b];
        }
    }
    // Cheap before the copy below: distances from the first component's
    // first vertex to up to 32 others' scale alike (one similarity), or the
    // shapes match but the parts are arranged differently.
    if (const Attribute *pa = p.find("POSITION"), *qa = q.find("POSITION"); pa && qa && pa->components == 3) {
      auto at = [](const Attribute& a, uint32_t v) {
        return glm::dvec3(a.data[3 * size_t(v)], a.data[3 * size_t(v) + 1], a.data[3 * size_t(v) + 2]);
      };
      const size_t count = mine.shape.size(), step = std::max<size_t>(1, count / 32);
      const uint32_t v0 = mine.lowest[0];
      double scale = -1, far = 0;
      for (size_t c = step; c < count; c += step) {
        const double d = glm::length(at(*pa, mine.lowest[c]) - at(*pa, v0));
        if (d > far) far = d, scale = glm::length(at(*qa, vertexOf[mine.lowest[c]]) - at(*qa, vertexOf[v0])) / d;
      }
      for (size_t c = step; scale >= 0 && c < count; c += step) {
        const double d = glm::length(at(*pa, mine.lowest[c]) - at(*pa, v0));
        const double e = glm::length(at(*qa, vertexOf[mine.lowest[c]]) - at(*qa, vertexOf[v0]));
        // Each distance within 2 tolerances of s times the original's, and the scale read off the
        // farthest pair within 2 tolerances over its length: 4 in all.
        if (!(std::abs(e - scale * d) <= 4 * tolerance + 1e-9 * (e + scale * d))) return std::nullopt;
      }
    }
    std::vector<uint32_t> extra;
    for (size_t c = 0; c < theirs.shape.size(); ++c)
      if (!matched[c])
        for (uint32_t j = theirs.start[c]; j < theirs.start[c + 1]; ++j)
          extra.insert(extra.end(), q.indices.begin() + ptrdiff_t(3 * size_t(theirs.triangles[j])),
                       q.indices.begin() + ptrdiff_t(3 * size_t(theirs.triangles[j]) + 3));
    part.extraTriangles += extra.size() / 3;
    part.extra.push_back(std::move(extra));

    // The vertices the original's triangles use (the others have no place
    // in the mesh, and no level uses them), in both: similarCopy compares
    // those.
    std::vector<uint32_t> used;
    std::vector<uint32_t> indices = compactIndices(p.indices, n, used);
    std::vector<uint32_t> theirVertices(used.size());
    for (size_t u = 0; u < used.size(); ++u) {
      theirVertices[u] = vertexOf[used[u]];
      if (theirVertices[u] >= q.vertexCount()) return std::nullopt;
    }
    referenced.primitives.push_back(primitiveOverVertices(p, used, indices));
    image.primitives.push_back(primitiveOverVertices(q, theirVertices, std::move(indices)));
    part.vertexOf.push_back(std::move(vertexOf));
  }
  if (part.extraTriangles == 0) return std::nullopt;
  const std::optional<SimilarCopy> copy = similarCopy(referenced, image, tolerance);
  if (!copy) return std::nullopt;
  part.copy = *copy;
  return part;
}

std::optional<SimilarPart> similarPart(const Mesh& original, const Mesh& mesh, double tolerance) {
  return similarPart(original, meshComponents(original), mesh, meshComponents(mesh), tolerance);
}

}  // namespace toonbake
