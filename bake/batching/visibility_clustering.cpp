#include "bake/batching/visibility_clustering.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <queue>
#include <set>
#include <tuple>

#include "scene/parallel_for.h"

namespace toonbake {

VisibilityModel::VisibilityModel(const Aabb& b, int gridSize, int directions) {
  if (b.empty()) return;
  const double dx = b.max[0] - b.min[0], dy = b.max[1] - b.min[1], dz = b.max[2] - b.min[2];
  const double far = std::sqrt(dx * dx + dy * dy + dz * dz);
  for (int gx = 0; gx < gridSize; ++gx)
    for (int gz = 0; gz < gridSize; ++gz)
      for (int d = 0; d < directions; ++d) {
        CameraPose pose;
        pose.eye = {b.min[0] + dx * (gx + 0.5) / gridSize, b.min[1] + 1.6, b.min[2] + dz * (gz + 0.5) / gridSize};
        const double a = 2 * 3.14159265358979323846 * (d + 0.5 * ((gx + gz) & 1)) / directions;
        pose.forward = {std::cos(a), 0, std::sin(a)};
        frusta_.push_back(makeFrustum(pose, far));
      }
}

ViewSet VisibilityModel::visibleViews(const Aabb& box, const ViewSet* known) const {
  ViewSet set((frusta_.size() + 63) / 64, 0);
  for (size_t i = 0; i < frusta_.size(); ++i) {
    const uint64_t bit = uint64_t(1) << (i % 64);
    if ((known && ((*known)[i / 64] & bit)) || frusta_[i].intersects(box)) set[i / 64] |= bit;
  }
  return set;
}

double VisibilityModel::fraction(const ViewSet& views) const {
  if (frusta_.empty()) return 1.0;
  size_t seen = 0;
  for (uint64_t w : views) seen += size_t(__builtin_popcountll(w));
  return double(seen) / double(frusta_.size());
}

double VisibilityModel::visibleFraction(const Aabb& box) const { return fraction(visibleViews(box)); }

namespace {
struct Cluster {
  Aabb bounds;
  size_t triangles = 0, vertices = 0;
  double cost = 0;  // triangles x visible fraction
  ViewSet views;
  int version = 0;
  bool alive = true;
  std::vector<size_t> items;
  std::set<size_t> neighbours;
};
double centerDistance2(const glm::dvec3& ca, const glm::dvec3& cb) {
  double d = 0;
  for (int i = 0; i < 3; ++i) d += (ca[i] - cb[i]) * (ca[i] - cb[i]);
  return d;
}
double centerDistance2(const Aabb& a, const Aabb& b) { return centerDistance2(a.center(), b.center()); }
// The k smallest (distance, item) pairs of `near` in its first k places, in
// no particular order (callers keep them in a set); ties go to the lower item.
void keepNearest(std::vector<std::pair<double, size_t>>& near, size_t k) {
  if (k < near.size()) std::nth_element(near.begin(), near.begin() + std::ptrdiff_t(k), near.end());
  near.resize(std::min(k, near.size()));
}

}  // namespace

// Swept out from each point along x: a point farther in x alone than the
// k-th best so far cannot be nearer (the distance sums x's square first, and
// adding squares never makes it smaller). Comparing all n x n pairs was most
// of the clustering's time at fixture scale 10.
std::vector<std::vector<std::pair<double, size_t>>> nearestByCentre(const std::vector<glm::dvec3>& centre,
                                                                    const std::vector<size_t>& id, size_t k) {
  const size_t n = centre.size();
  std::vector<size_t> byX(n), rank(n);
  for (size_t p = 0; p < n; ++p) byX[p] = p;
  std::sort(byX.begin(), byX.end(),
            [&](size_t a, size_t b) { return std::pair(centre[a][0], a) < std::pair(centre[b][0], b); });
  for (size_t r = 0; r < n; ++r) rank[byX[r]] = r;
  std::vector<std::vector<std::pair<double, size_t>>> nearest(n);
  for (size_t p = 0; p < n; ++p) {
    std::vector<std::pair<double, size_t>>& best = nearest[p];  // a max-heap of at most k
    auto visit = [&](size_t q) {
      const double dx = centre[q][0] - centre[p][0];
      if (best.size() == k && dx * dx > best.front().first) return false;
      const std::pair<double, size_t> candidate{centerDistance2(centre[p], centre[q]), id[q]};
      if (best.size() < k) {
        best.push_back(candidate);
        std::push_heap(best.begin(), best.end());
      } else if (candidate < best.front()) {
        std::pop_heap(best.begin(), best.end());
        best.back() = candidate;
        std::push_heap(best.begin(), best.end());
      }
      return true;
    };
    if (k == 0) continue;
    for (size_t r = rank[p]; r-- > 0;)
      if (!visit(byX[r])) break;
    for (size_t r = rank[p] + 1; r < n; ++r)
      if (!visit(byX[r])) break;
  }
  return nearest;
}
ClusteringResult clusterByVisibility(const std::vector<ClusterItem>& items, const VisibilityModel& model, double budget,
                                     size_t maxVertices, int neighbours, int threads) {
  std::vector<Cluster> clusters(items.size());
  std::map<int, std::vector<size_t>> byGroup;
  parallelFor(items.size(), threads, [&](size_t i) {
    Cluster& c = clusters[i];
    c.bounds = items[i].bounds;
    c.triangles = items[i].triangles;
    c.vertices = items[i].vertices;
    c.views = model.visibleViews(c.bounds);
    c.cost = double(c.triangles) * model.fraction(c.views);
    c.items = {i};
  });
  for (size_t i = 0; i < items.size(); ++i) byGroup[items[i].group].push_back(i);
  // Candidate pairs: each item's nearest same-group neighbours by centre.
  // Exact for groups up to kExactGroup items; in larger groups searched among
  // the 4k items next to it in Morton (Z-curve) order of the centres, so a
  // group of 50k primitives costs O(n k), not O(n^2).
  constexpr size_t kExactGroup = 4096;
  // Groups in parallel: a group's candidates join only its own clusters.
  std::vector<const std::vector<size_t>*> groups;
  for (const auto& entry : byGroup) groups.push_back(&entry.second);
  parallelFor(groups.size(), threads, [&](size_t g) {
    const std::vector<size_t>& members = *groups[g];
    Aabb span;
    for (size_t a : members) span.add(items[a].bounds.center());
    auto morton = [&](size_t a) {
      const auto c = items[a].bounds.center();
      uint64_t code = 0;
      uint32_t q[3];
      for (int i = 0; i < 3; ++i) {
        const double extent = span.max[i] - span.min[i];
        const double t = extent > 0 ? (c[i] - span.min[i]) / extent : 0;
        q[i] = uint32_t(std::clamp(t, 0.0, 1.0) * 2097151.0);  // 21 bits
      }
      for (int bit = 20; bit >= 0; --bit)
        for (size_t i = 0; i < 3; ++i) code = (code << 1) | ((q[i] >> bit) & 1u);
      return code;
    };
    std::vector<std::pair<uint64_t, size_t>> order;
    for (size_t a : members) order.push_back({morton(a), a});
    std::sort(order.begin(), order.end());
    // Centres in Morton order, computed once: a group of n items compares
    // n x n pairs (the centres' arithmetic was most of this loop's time).
    std::vector<glm::dvec3> centre(order.size());
    for (size_t p = 0; p < order.size(); ++p) centre[p] = items[order[p].second].bounds.center();
    const bool exact = members.size() <= kExactGroup;
    std::vector<std::vector<std::pair<double, size_t>>> nearest;
    if (exact) {
      std::vector<size_t> id(order.size());
      for (size_t p = 0; p < order.size(); ++p) id[p] = order[p].second;
      nearest = nearestByCentre(centre, id, size_t(neighbours));
    }
    const size_t window = size_t(neighbours) * 2;
    std::vector<std::pair<double, size_t>> near;
    for (size_t p = 0; p < order.size(); ++p) {
      const size_t a = order[p].second;
      near.clear();
      if (exact) {
        near = std::move(nearest[p]);
      } else {
        const size_t lo = p >= window ? p - window : 0, hi = std::min(order.size(), p + window + 1);
        for (size_t q = lo; q < hi; ++q)
          if (q != p) near.push_back({centerDistance2(centre[p], centre[q]), order[q].second});
        keepNearest(near, size_t(neighbours));
      }
      for (const auto& candidate : near) {
        clusters[a].neighbours.insert(candidate.second);
        clusters[candidate.second].neighbours.insert(a);
      }
    }
  });

  // (cost growth, a, b, version a, version b, exact): smallest growth first.
  // Candidates are queued with a lower bound of their growth, and get the
  // exact one only when they reach the top: most are outdated by a merge
  // before that, and the exact growth (a visibility test of the merged
  // bounds) was most of the clustering's time. Every bound is at most its
  // exact growth, so an exact candidate on top is the one the eager order
  // (exact growth for every candidate) would take: the same merges.
  using Candidate = std::tuple<double, size_t, size_t, int, int, bool>;
  std::priority_queue<Candidate, std::vector<Candidate>, std::greater<Candidate>> queue;
  // Views that see either part see the merged bounds too: only the others
  // are tested. Their fraction also bounds the merged one from below (and
  // rounding keeps it so: the same operations on a smaller or equal fraction).
  auto eitherViews = [&](size_t a, size_t b) {
    ViewSet views = clusters[a].views;
    for (size_t w = 0; w < views.size(); ++w) views[w] |= clusters[b].views[w];
    return views;
  };
  auto mergedViews = [&](size_t a, size_t b, const Aabb& merged) {
    const ViewSet known = eitherViews(a, b);
    return model.visibleViews(merged, &known);
  };
  auto growthWith = [&](size_t a, size_t b, const ViewSet& views) {
    const size_t tris = clusters[a].triangles + clusters[b].triangles;
    return double(tris) * model.fraction(views) - clusters[a].cost - clusters[b].cost;
  };
  auto growth = [&](size_t a, size_t b) {
    Aabb merged = clusters[a].bounds;
    merged.add(clusters[b].bounds);
    return growthWith(a, b, mergedViews(a, b, merged));
  };
  auto growthBound = [&](size_t a, size_t b) { return growthWith(a, b, eitherViews(a, b)); };
  auto fits = [&](size_t a, size_t b) { return clusters[a].vertices + clusters[b].vertices <= maxVertices; };
  auto push = [&](size_t a, size_t b) {
    if (a > b) std::swap(a, b);
    if (!fits(a, b)) return;
    queue.push({growthBound(a, b), a, b, clusters[a].version, clusters[b].version, false});
  };
  for (size_t a = 0; a < clusters.size(); ++a)
    for (size_t b : clusters[a].neighbours)
      if (a < b) push(a, b);

  ClusteringResult result;
  while (!queue.empty()) {
    const auto [g, a, b, va, vb, exact] = queue.top();
    queue.pop();
    if (!clusters[a].alive || !clusters[b].alive || clusters[a].version != va || clusters[b].version != vb) continue;
    if (!exact) {
      queue.push({growth(a, b), a, b, va, vb, true});
      continue;
    }
    if (result.costUsed + std::max(g, 0.0) > budget) break;
    // Merge b into a.
    Cluster& ca = clusters[a];
    Cluster& cb = clusters[b];
    Aabb merged = ca.bounds;
    merged.add(cb.bounds);
    ca.views = mergedViews(a, b, merged);
    ca.bounds = merged;
    ca.triangles += cb.triangles;
    ca.vertices += cb.vertices;
    ca.cost = double(ca.triangles) * model.fraction(ca.views);
    ca.items.insert(ca.items.end(), cb.items.begin(), cb.items.end());
    ++ca.version;
    cb.alive = false;
    result.costUsed += std::max(g, 0.0);
    std::set<size_t> next;
    for (size_t n : ca.neighbours)
      if (n != b && clusters[n].alive) next.insert(n);
    for (size_t n : cb.neighbours)
      if (n != a && clusters[n].alive) next.insert(n);
    for (size_t n : cb.neighbours) clusters[n].neighbours.erase(b), clusters[n].neighbours.insert(a);
    // A grown cluster keeps its 2k nearest neighbours as candidates: the union
    // of both lists would grow without bound and cost a re-evaluation each.
    if (next.size() > size_t(2 * neighbours)) {
      std::vector<std::pair<double, size_t>> near;
      for (size_t n : next) near.push_back({centerDistance2(ca.bounds, clusters[n].bounds), n});
      keepNearest(near, size_t(2 * neighbours));
      next.clear();
      for (const auto& candidate : near) next.insert(candidate.second);
    }
    ca.neighbours = next;
    cb.neighbours.clear();
    for (size_t n : ca.neighbours) push(a, n);
  }
  for (Cluster& c : clusters)
    if (c.alive) {
      std::sort(c.items.begin(), c.items.end());
      result.clusters.push_back(std::move(c.items));
    }
  std::sort(result.clusters.begin(), result.clusters.end(),
            [](const auto& x, const auto& y) { return x.front() < y.front(); });
  return result;
}

}  // namespace toonbake
