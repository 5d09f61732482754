// Triangles submitted per frame with per-node frustum culling, averaged over a
// camera path at eye height: the figure batching must not blow up (merging
// everything into one mesh per material halves draw calls but makes every
// frame draw every triangle).
//
// The path: `views` viewpoints evenly spaced on the ellipse inscribed in the
// drawn scene's XZ bounds, inset by 20 %, at 1.6 m above the bounds' floor,
// each looking along the path (counter-clockwise) level with the ground;
// a symmetric perspective frustum of 90° vertical FOV, the default display's
// aspect (1832 x 1920) and a far plane at the scene diagonal. A drawn node is
// culled when its world bounds (TOONBAKE_cluster bounds when present, else
// its mesh's POSITION bounds, over all instances) miss the frustum; a node
// that is not culled submits all its triangles (every instance).
// This is the bake's own estimate, used to choose the cluster size; the
// runtime's `render --camera-path` counts the same on the GPU side.
#pragma once

#include <array>
#include <vector>

#include "bake/batching/baked_transform.h"
#include "scene/math.h"
#include "scene/scene.h"

namespace toonbake {

struct CameraPose {
  glm::dvec3 eye{0.0};
  glm::dvec3 forward{0.0};  // unit, horizontal
};

// The six planes of a pose's frustum (90° vertical FOV, default display
// aspect, near 0.01 m, far `farDistance`).
struct Frustum {
  struct Plane {
    glm::dvec3 n{0.0};
    double d = 0;  // inside when dot(n, p) + d >= 0
  };
  std::array<Plane, 6> planes;
  bool intersects(const Aabb& box) const;
};
Frustum makeFrustum(const CameraPose& pose, double farDistance);

// World bounds of a drawn node (TOONBAKE_cluster bounds when present, else
// its mesh's POSITION bounds, over all instances).
Aabb drawnNodeBounds(const Scene& scene, const Node& node);
// The drawn nodes that have a mesh, in forEachDrawnNode order, with their
// bounds, read on `threads` (scene/parallel_for.h; every vertex position is
// read, and the result is the same for any count). Read once and passed to
// the path, the frame cost and the batching's budget.
struct DrawnNodes {
  std::vector<int> nodes;
  std::vector<Aabb> bounds;
  // The drawn scene's bounds: the nodes' added in order (min and max keep
  // the first of equal values, as one loop over the nodes did).
  Aabb all() const;
};
DrawnNodes drawnNodesWithBounds(const Scene& scene, int threads = 1);

std::vector<CameraPose> eyeHeightCameraPath(const Aabb& drawnSceneBounds, int views);

struct FrameCost {
  double meanTriangles = 0;  // submitted per frame, mean over the path
  double meanDrawCalls = 0;
  int views = 0;
};

// `drawn`: drawnNodesWithBounds(scene), which requires Node::world to be current.
FrameCost estimateFrameCost(const Scene& scene, const DrawnNodes& drawn, const std::vector<CameraPose>& path);

}  // namespace toonbake
