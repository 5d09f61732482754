// See flat_change_bound.h.
#include "mesh/flat_change_bound.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <numeric>
#include <tuple>
#include <vector>

namespace toonbake {

using glm::dvec3;

namespace {

using Key = std::array<uint32_t, 3>;

size_t hashKey(const Key& k) {
  return size_t((uint64_t(k[0]) * 0x9E3779B97F4A7C15ull) ^ (uint64_t(k[1]) * 0xC2B2AE3D27D4EB4Full) ^
                (uint64_t(k[2]) * 0x165667B19E3779F9ull));
}

// Open addressing from a key to a value, growing at half load: the slots
// hold positions in a dense list of entries (in insertion order), which is
// what visiting every entry walks.
template <class V>
class KeyTable {
 public:
  explicit KeyTable(size_t entries) {
    entries_.reserve(entries);
    resize(entries);
  }
  V& operator[](const Key& k) {
    if (2 * (entries_.size() + 1) > slots_.size()) resize(slots_.size());  // twice the slots
    uint32_t& slot = slots_[slotOf(k)];
    if (slot == 0) entries_.push_back({k, V{}}), slot = uint32_t(entries_.size());
    return entries_[slot - 1].second;
  }
  const V* find(const Key& k) const {
    const uint32_t slot = slots_[slotOf(k)];
    return slot ? &entries_[slot - 1].second : nullptr;
  }
  const std::vector<std::pair<Key, V>>& entries() const { return entries_; }

 private:
  size_t slotOf(const Key& k) const {
    const size_t mask = slots_.size() - 1;
    size_t i = hashKey(k) & mask;
    while (slots_[i] != 0 && entries_[slots_[i] - 1].first != k) i = (i + 1) & mask;
    return i;
  }
  void resize(size_t entries) {
    size_t capacity = 16;
    while (capacity < 2 * entries) capacity *= 2;
    slots_.assign(capacity, 0);
    const size_t mask = capacity - 1;
    for (size_t e = 0; e < entries_.size(); ++e) {
      size_t i = hashKey(entries_[e].first) & mask;
      while (slots_[i] != 0) i = (i + 1) & mask;
      slots_[i] = uint32_t(e + 1);
    }
  }
  std::vector<uint32_t> slots_;  // 0: empty; else 1 + the entry's position
  std::vector<std::pair<Key, V>> entries_;
};

uint32_t findRoot(std::vector<uint32_t>& parent, uint32_t t) {
  while (parent[t] != t) t = parent[t] = parent[parent[t]];
  return t;
}

struct Changed {
  Key corners;    // welded vertex ids, in the triangle's winding
  int side;       // +1: a's, -1: b's
  dvec3 unit;     // unit normal
};

// A group's vertices binned on a 2D grid in its plane, for finding the ones
// that lie on an edge. One object for every group of a pair (its arrays
// reused); a group of few vertices gets one cell.
class PlaneBins {
 public:
  void rebuild(const std::vector<uint32_t>& ids, const std::vector<dvec3>& at, const dvec3& normal) {
    const dvec3 helper = std::abs(normal.x) < 0.6 ? dvec3(1, 0, 0) : dvec3(0, 1, 0);
    e1_ = glm::normalize(glm::cross(normal, helper));
    e2_ = glm::cross(normal, e1_);
    origin_ = at[ids.front()];
    uv_.resize(ids.size());
    lo_ = {HUGE_VAL, HUGE_VAL};
    std::array<double, 2> hi = {-HUGE_VAL, -HUGE_VAL};
    for (size_t i = 0; i < ids.size(); ++i) {
      uv_[i] = project(at[ids[i]]);
      for (size_t k = 0; k < 2; ++k) lo_[k] = std::min(lo_[k], uv_[i][k]), hi[k] = std::max(hi[k], uv_[i][k]);
    }
    const double wx = hi[0] - lo_[0], wy = hi[1] - lo_[1];
    const double cell = ids.size() <= 32 ? 2 * std::max(wx, wy) + 1
                                         : std::max({std::sqrt(wx * wy / double(ids.size())), std::max(wx, wy) / 1024, 1e-30});
    perCell_ = 1 / cell;
    nx_ = std::min<size_t>(1024, size_t(wx * perCell_) + 1);
    ny_ = std::min<size_t>(1024, size_t(wy * perCell_) + 1);
    start_.assign(nx_ * ny_ + 1, 0);
    cellOf_.resize(ids.size());
    for (size_t i = 0; i < ids.size(); ++i) ++start_[(cellOf_[i] = index(uv_[i][1], 1) * nx_ + index(uv_[i][0], 0)) + 1];
    std::partial_sum(start_.begin(), start_.end(), start_.begin());
    members_.resize(ids.size());
    fill_.assign(start_.begin(), start_.end() - 1);
    for (size_t i = 0; i < ids.size(); ++i) members_[fill_[cellOf_[i]]++] = ids[i];
  }
  // Calls f(id) for every vertex in the cells that segment pq, widened by
  // `reach`, touches (some more than once): the segment in pieces no longer
  // than a cell, each piece's widened box.
  template <class F>
  void near(const dvec3& p, const dvec3& q, double reach, F&& f) const {
    const auto a = project(p), b = project(q);
    const size_t pieces = size_t(std::hypot(b[0] - a[0], b[1] - a[1]) * perCell_) + 1;
    for (size_t s = 0; s < pieces; ++s) {
      const double t0 = double(s) / double(pieces), t1 = double(s + 1) / double(pieces);
      std::array<size_t, 2> from, to;
      for (size_t k = 0; k < 2; ++k) {
        const double x0 = a[k] + t0 * (b[k] - a[k]), x1 = a[k] + t1 * (b[k] - a[k]);
        from[k] = index(std::min(x0, x1) - reach, k);
        to[k] = index(std::max(x0, x1) + reach, k);
      }
      for (size_t y = from[1]; y <= to[1]; ++y)
        for (size_t x = from[0]; x <= to[0]; ++x) {
          const size_t c = y * nx_ + x;
          for (size_t i = start_[c]; i < start_[c + 1]; ++i) f(members_[i]);
        }
    }
  }

 private:
  std::array<double, 2> project(const dvec3& p) const {
    return {glm::dot(p - origin_, e1_), glm::dot(p - origin_, e2_)};
  }
  // The cell column (k = 0) or row (k = 1) of a coordinate, clamped to the
  // grid (truncation is the floor for the positive ones).
  size_t index(double coordinate, size_t k) const {
    const double f = (coordinate - lo_[k]) * perCell_;
    const size_t n = k == 0 ? nx_ : ny_;
    return f <= 0 ? 0 : std::min(n - 1, size_t(f));
  }

  dvec3 e1_{0.0}, e2_{0.0}, origin_{0.0};
  std::array<double, 2> lo_{};
  double perCell_ = 1;
  size_t nx_ = 1, ny_ = 1;
  std::vector<std::array<double, 2>> uv_;
  std::vector<size_t> start_, cellOf_, fill_;
  std::vector<uint32_t> members_;
};

}  // namespace

std::optional<FlatChangeBound> flatChangeBound(const TriangleSoup& a, const TriangleSoup& b, double absolute) {
  // Weld both sides' vertices by their positions' bits.
  const size_t va = a.positions.size() / 3, vb = b.positions.size() / 3;
  KeyTable<uint32_t> weld(va + vb);
  std::vector<dvec3> at;
  auto weldAll = [&](const TriangleSoup& s, size_t count) {
    std::vector<uint32_t> id(count);
    for (size_t v = 0; v < count; ++v) {
      Key bits;
      std::memcpy(bits.data(), &s.positions[3 * v], sizeof bits);
      uint32_t& slot = weld[bits];
      if (slot == 0) slot = uint32_t(at.size() + 1), at.push_back(soupVertex(s, uint32_t(v)));
      id[v] = slot - 1;
    }
    return id;
  };
  const std::vector<uint32_t> idA = weldAll(a, va), idB = weldAll(b, vb);
  auto corners = [](const TriangleSoup& s, const std::vector<uint32_t>& id, size_t t) {
    return Key{id[s.indices[3 * t]], id[s.indices[3 * t + 1]], id[s.indices[3 * t + 2]]};
  };
  auto sorted = [](Key k) {
    std::sort(k.begin(), k.end());
    return k;
  };
  // Which sides have a triangle with these corners (bit 1: a, bit 2: b).
  KeyTable<uint8_t> sides(a.triangleCount() + b.triangleCount());
  for (size_t t = 0; t < a.triangleCount(); ++t) sides[sorted(corners(a, idA, t))] |= 1;
  for (size_t t = 0; t < b.triangleCount(); ++t) sides[sorted(corners(b, idB, t))] |= 2;

  FlatChangeBound out;
  std::vector<Changed> changed;
  bool degenerate = false;
  auto collect = [&](const TriangleSoup& s, const std::vector<uint32_t>& id, int side, uint8_t other) {
    for (size_t t = 0; t < s.triangleCount() && !degenerate; ++t) {
      const Key c = corners(s, id, t);
      if (*sides.find(sorted(c)) & other) continue;
      const dvec3 p = at[c[0]], u = at[c[1]] - p, v = at[c[2]] - p;
      const dvec3 n = glm::cross(u, v);
      const double longest = std::max({glm::dot(u, u), glm::dot(v, v), glm::dot(v - u, v - u)});
      const double area2 = glm::dot(n, n);
      // A zero-area changed triangle covers a segment the winding argument
      // does not see.
      if (c[0] == c[1] || c[1] == c[2] || c[0] == c[2] || !(area2 > 1e-24 * longest * longest)) {
        degenerate = true;
        break;
      }
      changed.push_back({c, side, n / std::sqrt(area2)});
      (side > 0 ? out.changedA : out.changedB)++;
    }
  };
  collect(a, idA, 1, 2);
  collect(b, idB, -1, 1);
  if (degenerate) return std::nullopt;
  if (changed.empty()) return out;

  // Groups: changed triangles that share a corner and face the same way.
  const size_t n = changed.size();
  std::vector<uint32_t> incidenceStart(at.size() + 1, 0), incident(3 * n);
  for (const Changed& c : changed)
    for (uint32_t v : c.corners) ++incidenceStart[v + 1];
  std::partial_sum(incidenceStart.begin(), incidenceStart.end(), incidenceStart.begin());
  {
    std::vector<uint32_t> fill(incidenceStart.begin(), incidenceStart.end() - 1);
    for (size_t t = 0; t < n; ++t)
      for (uint32_t v : changed[t].corners) incident[fill[v]++] = uint32_t(t);
  }
  std::vector<uint32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0u);
  const double sameWay = std::cos(2.5 * 3.14159265358979323846 / 180);
  std::vector<uint32_t> planes;  // at one vertex: a triangle per direction seen
  for (size_t v = 0; v < at.size(); ++v) {
    planes.clear();
    for (uint32_t i = incidenceStart[v]; i < incidenceStart[v + 1]; ++i) {
      const uint32_t t = incident[i];
      bool joined = false;
      for (uint32_t p : planes)
        if (glm::dot(changed[t].unit, changed[p].unit) >= sameWay) {
          parent[findRoot(parent, t)] = findRoot(parent, p);
          joined = true;
          break;
        }
      if (!joined) planes.push_back(t);
    }
  }
  std::vector<uint32_t> groupOf(n), groupStart, members(n);
  {
    std::vector<int64_t> groupOfRoot(n, -1);
    std::vector<uint32_t> count;
    for (size_t t = 0; t < n; ++t) {
      const uint32_t r = findRoot(parent, uint32_t(t));
      if (groupOfRoot[r] < 0) groupOfRoot[r] = int64_t(count.size()), count.push_back(0);
      ++count[size_t(groupOf[t] = uint32_t(groupOfRoot[r]))];
    }
    groupStart.assign(count.size() + 1, 0);
    for (size_t g = 0; g < count.size(); ++g) groupStart[g + 1] = groupStart[g] + count[g];
    std::vector<uint32_t> fill(groupStart.begin(), groupStart.end() - 1);
    for (size_t t = 0; t < n; ++t) members[fill[groupOf[t]]++] = uint32_t(t);
  }
  out.groups = groupStart.size() - 1;

  // Per group: flat, one-sided, and its split edges cancel.
  const double splitReach = 0.25 * absolute;
  double thickest = 0, farthestSplit = 0, extent = 0;
  for (const dvec3& p : at) extent = std::max({extent, std::abs(p.x), std::abs(p.y), std::abs(p.z)});
  // Each group's oriented edges, a's counted +1 and b's -1 (an edge (u, v)
  // as u < v, reversed -1). Splitting an edge is linear, so only the sum
  // needs splitting: the edges that do not already cancel (the changed
  // regions' boundaries), not every interior edge twice.
  KeyTable<int32_t> net(3 * n);
  std::vector<dvec3> normals(groupStart.size() - 1);
  std::vector<uint32_t> ids;
  std::vector<uint32_t> seenIn(at.size(), UINT32_MAX);  // the last group a vertex was listed for
  auto groupIds = [&](size_t g) {
    ids.clear();
    for (uint32_t i = groupStart[g]; i < groupStart[g + 1]; ++i)
      for (uint32_t v : changed[members[i]].corners)
        if (seenIn[v] != g) seenIn[v] = uint32_t(g), ids.push_back(v);
  };
  for (size_t g = 0; g + 1 < groupStart.size(); ++g) {
    dvec3 normal(0.0);
    for (uint32_t i = groupStart[g]; i < groupStart[g + 1]; ++i) normal += changed[members[i]].unit;
    if (!(glm::length(normal) > 0)) return std::nullopt;
    normals[g] = normal = glm::normalize(normal);
    // The slab: heights over the group's first corner.
    const dvec3 origin = at[changed[members[groupStart[g]]].corners[0]];
    double low = 0, high = 0;
    for (uint32_t i = groupStart[g]; i < groupStart[g + 1]; ++i) {
      const Changed& c = changed[members[i]];
      if (glm::dot(c.unit, normal) < 0.5) return std::nullopt;
      for (size_t k = 0; k < 3; ++k) {
        const double h = glm::dot(at[c.corners[k]] - origin, normal);
        low = std::min(low, h), high = std::max(high, h);
        const uint32_t u = c.corners[k], w = c.corners[(k + 1) % 3];
        net[Key{std::min(u, w), std::max(u, w), uint32_t(g)}] += u < w ? c.side : -c.side;
      }
    }
    thickest = std::max(thickest, high - low);
    if (thickest > 0.5 * absolute) return std::nullopt;
  }
  struct Open {
    Key edge;
    int32_t count;
  };
  std::vector<Open> open;
  for (const auto& [k, count] : net.entries())
    if (count != 0) open.push_back({k, count});
  std::sort(open.begin(), open.end(), [](const Open& x, const Open& y) {
    return std::tie(x.edge[2], x.edge[0], x.edge[1]) < std::tie(y.edge[2], y.edge[0], y.edge[1]);
  });
  KeyTable<int32_t> split(2 * open.size());
  struct Hit {
    double t;
    uint32_t id;
  };
  std::vector<Hit> hits;
  PlaneBins bins;
  for (size_t i = 0; i < open.size(); ++i) {
    const uint32_t from = open[i].edge[0], to = open[i].edge[1], g = open[i].edge[2];
    if (i == 0 || open[i - 1].edge[2] != g) groupIds(g), bins.rebuild(ids, at, normals[g]);
    const dvec3 p = at[from], d = at[to] - p;
    const double lengthSq = glm::dot(d, d);
    hits.clear();
    bins.near(p, at[to], splitReach, [&](uint32_t v) {
      if (v == from || v == to) return;
      const dvec3 q = at[v] - p;
      const double t = glm::dot(q, d) / lengthSq;
      if (!(t > 0 && t < 1)) return;
      const dvec3 off = q - t * d;
      const double offSq = glm::dot(off, off);
      if (offSq > splitReach * splitReach) return;
      farthestSplit = std::max(farthestSplit, std::sqrt(offSq));
      hits.push_back({t, v});
    });
    std::sort(hits.begin(), hits.end(),
              [](const Hit& x, const Hit& y) { return x.t < y.t || (x.t == y.t && x.id < y.id); });
    hits.erase(std::unique(hits.begin(), hits.end(), [](const Hit& x, const Hit& y) { return x.id == y.id; }),
               hits.end());
    out.edgeSplits += hits.size();
    uint32_t last = from;
    auto add = [&](uint32_t x, uint32_t y) {
      split[Key{std::min(x, y), std::max(x, y), g}] += x < y ? open[i].count : -open[i].count;
    };
    for (const Hit& h : hits) add(last, h.id), last = h.id;
    add(last, to);
  }
  for (const auto& entry : split.entries())
    if (entry.second != 0) return std::nullopt;
  // Plus the rounding of the heights and offsets (double arithmetic on
  // float positions: relative 1e-16; 1e-12 of the extent is far above it).
  out.bound = thickest + 2 * farthestSplit + 1e-12 * (1 + extent);
  if (out.bound > absolute) return std::nullopt;
  return out;
}

}  // namespace toonbake
