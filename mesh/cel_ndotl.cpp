#include "mesh/cel_ndotl.h"

#include <cmath>

namespace toonbake {

CelNdotlStats bakeCelNdotl(Mesh& mesh, const Direction& L) {
  CelNdotlStats stats;
  for (Primitive& p : mesh.primitives) {
    if (p.mode != PrimitiveMode::Triangles) continue;
    const Attribute* n = p.find("NORMAL");
    if (!n || n->components != 3) {
      ++stats.primitivesWithout;
      continue;
    }
    Attribute a{"_CEL_NDOTL", 1, {}};
    a.data.resize(n->count());
    for (size_t v = 0; v < n->count(); ++v) {
      const double x = n->data[3 * v], y = n->data[3 * v + 1], z = n->data[3 * v + 2];
      const double len = std::sqrt(x * x + y * y + z * z);
      a.data[v] = len > 0 ? float((x * L[0] + y * L[1] + z * L[2]) / len) : 0.0f;
    }
    stats.vertices += a.data.size();
    if (Attribute* old = p.find("_CEL_NDOTL")) *old = std::move(a);
    else p.attributes.push_back(std::move(a));
  }
  return stats;
}

}  // namespace toonbake
