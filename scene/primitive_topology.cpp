#include "scene/primitive_topology.h"

namespace toonbake {

PrimitiveMode toListTopology(int mode, Primitive& prim) {
  if (mode != 5 && mode != 6) return static_cast<PrimitiveMode>(mode);
  std::vector<uint32_t> source = prim.indices;
  if (!prim.hasIndices) {
    source.resize(prim.vertexCount());
    for (size_t i = 0; i < source.size(); ++i) source[i] = uint32_t(i);
  }
  std::vector<uint32_t> list;
  if (source.size() >= 3) list.reserve((source.size() - 2) * 3);
  for (size_t i = 2; i < source.size(); ++i) {
    uint32_t a, b, c;
    if (mode == 5) {
      // Strips alternate winding; swapping the first two of every odd
      // triangle keeps them all facing the same way.
      a = source[i % 2 ? i - 1 : i - 2];
      b = source[i % 2 ? i - 2 : i - 1];
      c = source[i];
    } else {
      a = source[0];
      b = source[i - 1];
      c = source[i];
    }
    list.insert(list.end(), {a, b, c});
  }
  prim.indices = std::move(list);
  prim.hasIndices = true;
  return PrimitiveMode::Triangles;
}

}  // namespace toonbake
