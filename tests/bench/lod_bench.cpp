// Cel-LOD benchmark driver (not a test; run by lod_bench.sh).
//
//   lod_bench measure REF.glb OUT.glb [--level K]
//       one JSON line: triangles of OUT's drawn scene (or of level K of its
//       MSFT_lod chains: node ids[K-1] in place of each LOD0 node) and the
//       symmetric sampled Hausdorff distance to REF's drawn scene, both in
//       world space (mesh/hausdorff.h, the metric the bake itself uses)
//   lod_bench compare IN.glb RATIO...
//       meshoptimizer (lod_simplify.h) against OpenMesh's Decimater
//       (lod_simplify_openmesh.h) on every triangle primitive of IN, at each
//       triangle ratio: one JSON line per simplifier and ratio with
//       triangles, milliseconds and Hausdorff error vs IN
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "mesh/hausdorff.h"
#include "mesh/lod_simplify.h"
#include "mesh/lod_simplify_openmesh.h"
#include "scene/loader.h"
#include "scene/scene_ops.h"

using namespace toonbake;

namespace {

void append(TriangleSoup& all, const Mesh& mesh, const Mat4& m) {
  for (const Primitive& p : mesh.primitives) {
    const TriangleSoup s = triangleSoup(p);
    const uint32_t base = uint32_t(all.positions.size() / 3);
    for (size_t i = 0; i + 2 < s.positions.size(); i += 3) {
      const double x = s.positions[i], y = s.positions[i + 1], z = s.positions[i + 2];
      all.positions.insert(all.positions.end(), {float(m[0] * x + m[4] * y + m[8] * z + m[12]),
                                                 float(m[1] * x + m[5] * y + m[9] * z + m[13]),
                                                 float(m[2] * x + m[6] * y + m[10] * z + m[14])});
    }
    for (uint32_t i : s.indices) all.indices.push_back(base + i);
  }
}

// The drawn scene in world space; with level > 0 each chain's level replaces its LOD0.
TriangleSoup drawnSoup(Scene& scene, int level) {
  computeWorldTransforms(scene);
  TriangleSoup all;
  forEachDrawnNode(scene, [&](int n) {
    const Node& node = scene.nodes[size_t(n)];
    if (node.mesh < 0) return;
    int mesh = node.mesh;
    if (level > 0 && node.extensions.is_object() && node.extensions.contains("MSFT_lod")) {
      const Json& ids = node.extensions["MSFT_lod"]["ids"];
      if (size_t(level) <= ids.size()) mesh = scene.nodes[ids[size_t(level - 1)].get<size_t>()].mesh;
    }
    append(all, scene.meshes[size_t(mesh)], node.world);
  });
  return all;
}

double msSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 4 && std::string(argv[1]) == "measure") {
    Scene ref = loadAsset(argv[2]), out = loadAsset(argv[3]);
    const int level = argc == 6 && std::string(argv[4]) == "--level" ? std::stoi(argv[5]) : 0;
    const TriangleSoup a = drawnSoup(ref, 0), b = drawnSoup(out, level);
    const auto t = std::chrono::steady_clock::now();
    const HausdorffResult h = sampledHausdorff(a, b, 0, 0);
    std::printf(
        "{\"file\":\"%s\",\"level\":%d,\"triangles\":%zu,\"hausdorff\":%.9g,\"forward\":%.9g,\"backward\":%.9g,"
        "\"samples\":%zu,\"measureMs\":%.1f}\n",
        argv[3], level, b.triangleCount(), h.distance, h.forward, h.backward, h.samples, msSince(t));
    return 0;
  }
  if (argc >= 4 && std::string(argv[1]) == "compare") {
    Scene in = loadAsset(argv[2]);
    const TriangleSoup ref = drawnSoup(in, 0);
    for (int i = 3; i < argc; ++i) {
      const double ratio = std::stod(argv[i]);
      // meshoptimizer: every primitive to the ratio, error unbounded.
      TriangleSoup mo;
      auto t = std::chrono::steady_clock::now();
      std::vector<Mesh> simplified;
      for (const Mesh& m : in.meshes) {
        Mesh s;
        for (const Primitive& p : m.primitives)
          if (p.mode == PrimitiveMode::Triangles)
            s.primitives.push_back(simplifyPrimitive(p, size_t(double(p.elementCount() / 3) * ratio), 1e30).primitive);
        simplified.push_back(std::move(s));
      }
      const double moMs = msSince(t);
      Scene copy = in;
      for (size_t m = 0; m < copy.meshes.size(); ++m) copy.meshes[m].primitives = simplified[m].primitives;
      mo = drawnSoup(copy, 0);
      const double moErr = sampledHausdorff(ref, mo, 0, 0).distance;
      std::printf(
          "{\"input\":\"%s\",\"simplifier\":\"meshoptimizer\",\"ratio\":%g,\"triangles\":%zu,\"ms\":%.1f,\"hausdorff\":"
          "%.9g}\n",
          argv[2], ratio, mo.triangleCount(), moMs, moErr);
      // OpenMesh: the same primitives, positions welded, decimated to the same counts.
      t = std::chrono::steady_clock::now();
      size_t refused = 0;
      for (size_t m = 0; m < copy.meshes.size(); ++m) {
        copy.meshes[m].primitives.clear();
        for (const Primitive& p : in.meshes[m].primitives) {
          if (p.mode != PrimitiveMode::Triangles) continue;
          const OpenMeshSimplified om =
              simplifyWithOpenMesh(triangleSoup(p), size_t(double(p.elementCount() / 3) * ratio));
          refused += om.facesRefused;
          Primitive q;
          q.hasIndices = true;
          q.indices = om.soup.indices;
          q.attributes.push_back({"POSITION", 3, om.soup.positions});
          copy.meshes[m].primitives.push_back(std::move(q));
        }
      }
      const double omMs = msSince(t);
      const TriangleSoup om = drawnSoup(copy, 0);
      const double omErr = sampledHausdorff(ref, om, 0, 0).distance;
      std::printf(
          "{\"input\":\"%s\",\"simplifier\":\"openmesh\",\"ratio\":%g,\"triangles\":%zu,\"ms\":%.1f,\"hausdorff\":%.9g,"
          "\"facesRefused\":%zu}\n",
          argv[2], ratio, om.triangleCount(), omMs, omErr, refused);
      std::fflush(stdout);
    }
    return 0;
  }
  std::fprintf(stderr, "usage: lod_bench measure REF OUT [--level K] | compare IN RATIO...\n");
  return 2;
}
