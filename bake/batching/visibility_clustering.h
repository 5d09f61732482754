// Which objects to merge into one draw: agglomerative clustering against a
// measured cost, shared by instancing and cluster merge.
//
// Merging objects saves draw calls but draws the whole cluster whenever any
// part of its bounds is in view. That cost is measured, not guessed: a
// VisibilityModel samples player viewpoints over the scene (a grid of eye
// positions 1.6 m above the floor of the scene bounds, several yaw
// directions each, the same frustum as frame_cost.h) and gives, for any box,
// the fraction of views that would draw it. The expected triangles per frame
// of a cluster is then triangles x visibleFraction(bounds).
//
// clusterByVisibility() starts from every item alone and repeatedly performs
// the cheapest merge of two clusters of the same group (only near neighbours
// are candidates), where the cost of a merge is the growth in expected
// triangles per frame. It stops before the total growth exceeds the budget,
// or when no merge is left that keeps a cluster within maxVertices (16-bit
// indices). Deterministic: ties break by item index.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "bake/batching/baked_transform.h"
#include "bake/batching/frame_cost.h"

namespace toonbake {

// Which sampled views see a box, one bit per view.
using ViewSet = std::vector<uint64_t>;

class VisibilityModel {
 public:
  VisibilityModel(const Aabb& sceneBounds, int gridSize = 6, int directions = 8);
  double visibleFraction(const Aabb& box) const;
  // The views that see `box`; views in `known` are taken as seeing it
  // without a test (a box containing another is seen wherever that one is).
  ViewSet visibleViews(const Aabb& box, const ViewSet* known = nullptr) const;
  double fraction(const ViewSet& views) const;
  size_t views() const { return frusta_.size(); }

 private:
  std::vector<Frustum> frusta_;
};

struct ClusterItem {
  int group = 0;  // only items of the same group merge
  Aabb bounds;
  size_t triangles = 0;
  size_t vertices = 0;
};

struct ClusteringResult {
  std::vector<std::vector<size_t>> clusters;  // item indices, ascending; ordered by first item
  double costUsed = 0;                        // growth in expected triangles per frame
};

// For each point, its k nearest other points: the k smallest (squared
// centre distance, id) pairs, so ties go to the lower id; in no particular
// order. Exact (what comparing every pair would pick).
std::vector<std::vector<std::pair<double, size_t>>> nearestByCentre(const std::vector<glm::dvec3>& centre,
                                                                    const std::vector<size_t>& id, size_t k);

// threads (scene/parallel_for.h): for the views of every item; the result
// is the same for any count.
ClusteringResult clusterByVisibility(const std::vector<ClusterItem>& items, const VisibilityModel& model,
                                     double budgetTriangles, size_t maxVertices = 65535, int neighbours = 8,
                                     int threads = 1);

}  // namespace toonbake
