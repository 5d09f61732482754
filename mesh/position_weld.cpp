#include "mesh/position_weld.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "scene/math.h"

namespace toonbake {

namespace {

constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();

bool finite3(const float* p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

struct Bounds {
  Aabb box;  // of the finite positions (0, 0 when there are none)
  double maxAbs = 0;
  bool any = false;
};

// Largest side of the box (0 at least).
double extentOf(const Aabb& box) {
  const glm::dvec3 size = box.size();
  double extent = 0;
  for (int k = 0; k < 3; ++k) extent = std::max(extent, size[k]);
  return extent;
}

Bounds boundsOf(const float* xyz, size_t count) {
  Bounds b;
  glm::vec3 lo(0.0f), hi(0.0f);  // float: min and max of the float positions
  for (size_t i = 0; i < count; ++i) {
    const float* p = xyz + 3 * i;
    if (!finite3(p)) continue;
    const glm::vec3 v = glm::make_vec3(p);
    if (!b.any) {
      lo = hi = v;
      b.any = true;
      continue;
    }
    lo = glm::min(lo, v);
    hi = glm::max(hi, v);
  }
  b.box = {glm::dvec3(lo), glm::dvec3(hi)};
  for (int k = 0; k < 3; ++k) b.maxAbs = std::max({b.maxAbs, std::fabs(b.box.min[k]), std::fabs(b.box.max[k])});
  return b;
}

double toleranceFor(const Bounds& b, double relative) {
  if (!(relative > 0) || !b.any) return 0;
  return std::max(relative * extentOf(b.box), std::ldexp(b.maxAbs, -22));
}

uint64_t mix(uint64_t h) {
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdull;
  h ^= h >> 33;
  return h;
}

uint32_t floatBits(float v) {
  if (v == 0) v = 0.0f;  // -0 and +0 are the same point
  uint32_t bits;
  std::memcpy(&bits, &v, 4);
  return bits;
}

size_t tableSize(size_t count) {
  size_t cap = 16;
  while (cap < count + count / 2) cap <<= 1;
  return cap;
}

uint32_t findRoot(std::vector<uint32_t>& parent, uint32_t v) {
  uint32_t r = v;
  while (parent[r] != r) r = parent[r];
  while (parent[v] != r) {
    const uint32_t next = parent[v];
    parent[v] = r;
    v = next;
  }
  return r;
}

void unite(std::vector<uint32_t>& parent, uint32_t a, uint32_t b) {
  a = findRoot(parent, a);
  b = findRoot(parent, b);
  if (a == b) return;
  if (a < b) parent[b] = a;
  else parent[a] = b;
}

}  // namespace

double weldTolerance(const float* xyz, size_t count, double relativeTolerance) {
  return toleranceFor(boundsOf(xyz, count), relativeTolerance);
}

WeldResult weldPositions(const float* xyz, size_t count, const uint8_t* group, double relativeTolerance) {
  WeldResult r;
  const Bounds b = boundsOf(xyz, count);
  const double tol = toleranceFor(b, relativeTolerance);
  r.tolerance = tol;

  // One pass over the vertices with a grid hash of "points" (distinct
  // positions). A vertex bit-identical to a point of its cell (most split
  // vertices) becomes that point; otherwise it is a new point, united with
  // every point within tol. Cell size >= tol, so such a point lies in the own
  // cell or, on an axis where the vertex is within tol of a cell face, in the
  // neighbour across it; cells up to 64 tol make that rare, the cap keeps them
  // small against the vertex spacing. tol == 0: the cell is the float bits.
  // Non-finite positions are each their own point and are never looked up.
  std::vector<uint32_t> uniqueOf(count);
  std::vector<uint32_t> uniqueFirst;  // first vertex of each point
  uniqueFirst.reserve(count);
  std::vector<uint32_t> parent;  // union-find over points; root = smallest id
  parent.reserve(count);
  std::vector<int32_t> cellOf;  // 3 per point
  cellOf.reserve(3 * count);
  std::vector<uint32_t> next;  // chain of points in one cell
  next.reserve(count);
  std::vector<uint32_t> table(tableSize(count), kNone);
  const size_t mask = table.size() - 1;

  const bool exact = !(tol > 0);
  const double extent = extentOf(b.box);
  // Cell coordinates stay below 2^30.
  const double cell = exact ? 1 : std::max({tol, std::min(64 * tol, extent / 4096), extent * 0x1p-30});
  const double inv = 1 / cell;
  const double reach = tol * (1 + 0x1p-20);  // looking into one cell too many costs nothing
  auto groupOf = [&](size_t v) -> uint32_t { return group ? group[v] : 0; };
  auto slotOf = [&](int32_t cx, int32_t cy, int32_t cz, uint32_t g) -> uint32_t& {
    size_t h = mix((uint64_t(uint32_t(cx)) * 0x9E3779B97F4A7C15ull) ^ (uint64_t(uint32_t(cy)) * 0xC2B2AE3D27D4EB4Full) ^
                   (uint64_t(uint32_t(cz)) * 0x165667B19E3779F9ull) ^ g) &
               mask;
    for (;;) {
      uint32_t& head = table[h];
      if (head == kNone) return head;
      const int32_t* c = &cellOf[3 * size_t(head)];
      if (c[0] == cx && c[1] == cy && c[2] == cz && groupOf(uniqueFirst[head]) == g) return head;
      h = (h + 1) & mask;
    }
  };
  auto newPoint = [&](size_t i, const int32_t* c) {
    const uint32_t u = uint32_t(uniqueFirst.size());
    uniqueOf[i] = u;
    uniqueFirst.push_back(uint32_t(i));
    parent.push_back(u);
    cellOf.insert(cellOf.end(), c, c + 3);
    next.push_back(kNone);
    return u;
  };

  for (size_t i = 0; i < count; ++i) {
    const float* p = xyz + 3 * i;
    if (!finite3(p)) {
      ++r.nonFinite;
      const int32_t none[3] = {0, 0, 0};
      newPoint(i, none);
      continue;
    }
    const uint32_t g = groupOf(i);
    const uint32_t x = floatBits(p[0]), y = floatBits(p[1]), z = floatBits(p[2]);
    int32_t c[3];
    int lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
    if (exact) {
      c[0] = int32_t(x), c[1] = int32_t(y), c[2] = int32_t(z);
    } else {
      for (int k = 0; k < 3; ++k) {
        const double d = double(p[k]) - b.box.min[k];
        c[k] = int32_t(std::floor(d * inv));
        const double local = d - double(c[k]) * cell;
        lo[k] = local <= reach ? -1 : 0;
        hi[k] = cell - local <= reach ? 1 : 0;
      }
    }
    uint32_t& own = slotOf(c[0], c[1], c[2], g);
    bool identical = false;
    for (uint32_t j = own; j != kNone; j = next[j]) {
      const float* q = xyz + 3 * size_t(uniqueFirst[j]);
      if (floatBits(q[0]) == x && floatBits(q[1]) == y && floatBits(q[2]) == z) {
        uniqueOf[i] = j;
        identical = true;
        break;
      }
    }
    if (identical) continue;
    const size_t ownSlot = size_t(&own - table.data());
    const uint32_t u = newPoint(i, c);
    if (!exact)
      for (int dx = lo[0]; dx <= hi[0]; ++dx)
        for (int dy = lo[1]; dy <= hi[1]; ++dy)
          for (int dz = lo[2]; dz <= hi[2]; ++dz) {
            const uint32_t head = (dx | dy | dz) == 0 ? table[ownSlot] : slotOf(c[0] + dx, c[1] + dy, c[2] + dz, g);
            for (uint32_t j = head; j != kNone; j = next[j]) {
              const float* q = xyz + 3 * size_t(uniqueFirst[j]);
              if (std::fabs(double(p[0]) - double(q[0])) <= tol && std::fabs(double(p[1]) - double(q[1])) <= tol &&
                  std::fabs(double(p[2]) - double(q[2])) <= tol)
                unite(parent, u, j);
            }
          }
    next[u] = table[ownSlot];
    table[ownSlot] = u;
  }
  const size_t uniques = uniqueFirst.size();

  // Clusters numbered by first vertex (unique ids already are: the root, the
  // smallest id of its set, comes first).
  std::vector<uint32_t> clusterOfUnique(uniques);
  for (size_t u = 0; u < uniques; ++u) {
    const uint32_t root = findRoot(parent, uint32_t(u));
    if (root == u) {
      clusterOfUnique[u] = uint32_t(r.firstVertex.size());
      r.firstVertex.push_back(uniqueFirst[u]);
    } else {
      clusterOfUnique[u] = clusterOfUnique[root];
    }
  }
  r.cluster.resize(count);
  for (size_t i = 0; i < count; ++i) r.cluster[i] = clusterOfUnique[uniqueOf[i]];
  return r;
}

}  // namespace toonbake
