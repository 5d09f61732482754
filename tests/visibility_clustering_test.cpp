// Tests for bake/batching/visibility_clustering: the exact nearest-neighbour
// search against comparing every pair, and clustering that gives the same
// clusters for any thread count.
#include <algorithm>
#include <random>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "bake/batching/visibility_clustering.h"

namespace toonbake {
namespace {

// What nearestByCentre must equal: every pair compared, the k smallest
// (distance, id) pairs kept.
std::vector<std::pair<double, size_t>> bruteNearest(const std::vector<glm::dvec3>& c, const std::vector<size_t>& id,
                                                    size_t p, size_t k) {
  std::vector<std::pair<double, size_t>> all;
  for (size_t q = 0; q < c.size(); ++q) {
    if (q == p) continue;
    double d = 0;
    for (int i = 0; i < 3; ++i) d += (c[p][i] - c[q][i]) * (c[p][i] - c[q][i]);
    all.push_back({d, id[q]});
  }
  std::sort(all.begin(), all.end());
  all.resize(std::min(k, all.size()));
  return all;
}

TEST(NearestByCentre, EqualsComparingEveryPairTiesIncluded) {
  std::mt19937 random(7);
  std::uniform_real_distribution<double> coordinate(-50.0, 50.0);
  std::vector<glm::dvec3> centre;
  for (int i = 0; i < 600; ++i) centre.push_back({coordinate(random), coordinate(random) * 0.01, coordinate(random)});
  // A lattice: many equal x and many equal distances, and repeated points.
  for (int x = 0; x < 12; ++x)
    for (int z = 0; z < 12; ++z) centre.push_back({double(x), 0.0, double(z)});
  for (int i = 0; i < 20; ++i) centre.push_back({3.0, 0.0, 4.0});
  std::vector<size_t> id(centre.size());
  for (size_t p = 0; p < id.size(); ++p) id[p] = (p * 7919) % 10007;  // ids out of position order
  for (size_t k : {size_t(1), size_t(8), size_t(30)}) {
    const auto nearest = nearestByCentre(centre, id, k);
    ASSERT_EQ(nearest.size(), centre.size());
    for (size_t p = 0; p < centre.size(); ++p) {
      std::vector<std::pair<double, size_t>> got = nearest[p];
      std::sort(got.begin(), got.end());
      ASSERT_EQ(got, bruteNearest(centre, id, p, k)) << "point " << p << ", k " << k;
    }
  }
}

TEST(NearestByCentre, FewerPointsThanNeighbours) {
  const std::vector<glm::dvec3> centre = {{0, 0, 0}, {1, 0, 0}, {0, 2, 0}};
  const auto nearest = nearestByCentre(centre, {10, 11, 12}, 8);
  ASSERT_EQ(nearest.size(), 3u);
  std::vector<std::pair<double, size_t>> first = nearest[0];
  std::sort(first.begin(), first.end());
  EXPECT_EQ(first, (std::vector<std::pair<double, size_t>>{{1.0, 11}, {4.0, 12}}));
  EXPECT_TRUE(nearestByCentre({{1, 2, 3}}, {0}, 8)[0].empty());
  EXPECT_TRUE(nearestByCentre(centre, {10, 11, 12}, 0)[1].empty());
}

TEST(VisibilityClustering, SameClustersForAnyThreadCount) {
  // Props along a street: 3 groups, 900 items, boxes of 1 m at random places.
  std::mt19937 random(11);
  std::uniform_real_distribution<double> along(0.0, 200.0), across(0.0, 20.0);
  std::vector<ClusterItem> items;
  for (int i = 0; i < 900; ++i) {
    ClusterItem item;
    item.group = i % 3;
    const glm::dvec3 c(along(random), 0.5, across(random));
    item.bounds.add(c - 0.5);
    item.bounds.add(c + 0.5);
    item.triangles = 100 + size_t(i % 7) * 50;
    item.vertices = item.triangles;
    items.push_back(item);
  }
  Aabb scene;
  for (const ClusterItem& item : items) scene.add(item.bounds);
  const VisibilityModel model(scene);
  const ClusteringResult one = clusterByVisibility(items, model, 5000.0, 6000, 8, 1);
  for (int threads : {2, 4}) {
    const ClusteringResult other = clusterByVisibility(items, model, 5000.0, 6000, 8, threads);
    EXPECT_EQ(other.clusters, one.clusters) << threads;
    EXPECT_EQ(other.costUsed, one.costUsed) << threads;
  }
  // A partition of the items into same-group clusters within the vertex cap,
  // which merged (fewer clusters than items) within the budget.
  std::set<size_t> seen;
  for (const std::vector<size_t>& cluster : one.clusters) {
    size_t vertices = 0;
    for (size_t i : cluster) {
      EXPECT_TRUE(seen.insert(i).second);
      EXPECT_EQ(items[i].group, items[cluster.front()].group);
      vertices += items[i].vertices;
    }
    EXPECT_LE(vertices, 6000u);
  }
  EXPECT_EQ(seen.size(), items.size());
  EXPECT_LT(one.clusters.size(), items.size() / 4);
  EXPECT_LE(one.costUsed, 5000.0);
  EXPECT_GT(one.costUsed, 0.0);
}

}  // namespace
}  // namespace toonbake
