// Small, pass-independent helpers over the Scene model: transforms and the
// draw-call walk that `inspect` and later passes share.
#pragma once

#include <functional>

#include "scene.h"

namespace toonbake {

Mat4 multiply(const Mat4& a, const Mat4& b);
// T * R * S from a node's TRS (or its matrix when it has one).
Mat4 localMatrix(const Node& node);
double determinant3x3(const Mat4& m);

// Fills Node::world for every node from the parent links. Requires a forest
// (the loader guarantees it).
void computeWorldTransforms(Scene& scene);

// The scene `inspect` and the renderer draw: the default scene, else scene 0,
// else none (-1).
int drawnSceneIndex(const Scene& scene);

// Calls visit(nodeIndex) for every node reachable from the drawn scene, parents
// before children, skipping nodes that MSFT_lod replaces by a higher level.
void forEachDrawnNode(const Scene& scene, const std::function<void(int)>& visit);

}  // namespace toonbake
