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

// threads (scene/parallel_for.h), here and below: for the drawn nodes'
// bounds (every vertex position read); the result is the same for any count.
std::vector<CameraPose> eyeHeightCameraPath(const Scene& scene, int views, int threads = 1);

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
// its mesh's POSITION bounds, over all instances) and of the drawn scene.
Aabb drawnNodeBounds(const Scene& scene, const Node& node);
Aabb drawnSceneBounds(const Scene& scene, int threads = 1);
// The drawn nodes that have a mesh, in forEachDrawnNode order, with their bounds.
struct DrawnNodes {
  std::vector<int> nodes;
  std::vector<Aabb> bounds;
};
DrawnNodes drawnNodesWithBounds(const Scene& scene, int threads = 1);

struct FrameCost {
  double meanTriangles = 0;  // submitted per frame, mean over the path
  double meanDrawCalls = 0;
  int views = 0;
};

// Requires Node::world to be current.
FrameCost estimateFrameCost(const Scene& scene, const std::vector<CameraPose>& path, int threads = 1);

}  // namespace toonbake
