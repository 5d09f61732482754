// Outline-normal benchmark driver (not a test; run by outline_bench.sh).
//
//   outline_bench torus TRIANGLES OUT.glb   generated torus, >= TRIANGLES, no NORMAL,
//                                           vertices split along every 16th ring/segment
//                                           (hard edges / UV islands) and at the UV seam
//   outline_bench strip IN OUT.glb          IN without NORMAL and TANGENT (gltfpack input)
//   outline_bench run IN [--threads T] [--repeat R] [--tolerance X] [--load-only]
//                                           load, then time computeOutlineNormals on every
//                                           mesh R times; prints one JSON line: triangles,
//                                           vertices, clusters, median/min ms, triangles/s,
//                                           FNV-1a hash of all output floats, peak RSS
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "mesh/outline_normals.h"
#include "scene/loader.h"
#include "scene/writer.h"

using namespace toonbake;

namespace {

Scene torus(size_t minTriangles) {
  // U x V quads, 2 triangles each.
  size_t u = 16;
  while (2 * u * (u / 2) < minTriangles) u += 16;
  const size_t v = u / 2;
  const double R = 3, r = 1;
  // Vertex columns: every 16th ring and the seam get a duplicate column.
  auto columns = [](size_t n) {
    std::vector<size_t> firstCopy(n + 1);  // vertex column used by quad column i at its left edge
    size_t c = 0;
    for (size_t i = 0; i <= n; ++i) {
      firstCopy[i] = c;
      c += (i % 16 == 0 && i != 0 && i != n) ? 2 : 1;
    }
    return std::make_pair(firstCopy, c);
  };
  auto [uc, uCount] = columns(u);
  auto [vc, vCount] = columns(v);
  std::vector<double> uAngle(uCount), vAngle(vCount);
  for (size_t i = 0; i <= u; ++i) {
    uAngle[uc[i]] = 2 * M_PI * double(i) / double(u);
    if (i % 16 == 0 && i != 0 && i != u) uAngle[uc[i] + 1] = uAngle[uc[i]];
  }
  for (size_t j = 0; j <= v; ++j) {
    vAngle[vc[j]] = 2 * M_PI * double(j) / double(v);
    if (j % 16 == 0 && j != 0 && j != v) vAngle[vc[j] + 1] = vAngle[vc[j]];
  }
  Primitive p;
  Attribute pos{"POSITION", 3, {}}, uv{"TEXCOORD_0", 2, {}};
  for (size_t j = 0; j < vCount; ++j)
    for (size_t i = 0; i < uCount; ++i) {
      const double a = uAngle[i], b = vAngle[j];
      pos.data.insert(pos.data.end(), {float((R + r * std::cos(b)) * std::cos(a)), float(r * std::sin(b)),
                                       float((R + r * std::cos(b)) * std::sin(a))});
      uv.data.insert(uv.data.end(), {float(a / (2 * M_PI)), float(b / (2 * M_PI))});
    }
  p.hasIndices = true;
  for (size_t j = 0; j < v; ++j)
    for (size_t i = 0; i < u; ++i) {
      // Quad (i, j) uses the right-hand copy of its left column and the left-hand copy of its right one.
      const size_t i0 = (i % 16 == 0 && i != 0) ? uc[i] + 1 : uc[i], i1 = uc[i + 1];
      const size_t j0 = (j % 16 == 0 && j != 0) ? vc[j] + 1 : vc[j], j1 = vc[j + 1];
      const uint32_t a = uint32_t(j0 * uCount + i0), b = uint32_t(j0 * uCount + i1), c = uint32_t(j1 * uCount + i1),
                     d = uint32_t(j1 * uCount + i0);
      p.indices.insert(p.indices.end(), {a, d, c, a, c, b});
    }
  p.attributes = {std::move(pos), std::move(uv)};
  Scene s;
  Mesh m;
  m.name = "torus";
  m.primitives.push_back(std::move(p));
  s.meshes.push_back(std::move(m));
  Node n;
  n.mesh = 0;
  s.nodes.push_back(n);
  s.scenes.push_back(SceneRoot{"", {0}, {}, {}});
  s.defaultScene = 0;
  return s;
}

uint64_t fnv(uint64_t h, const void* data, size_t bytes) {
  const auto* b = static_cast<const uint8_t*>(data);
  for (size_t i = 0; i < bytes; ++i) h = (h ^ b[i]) * 0x100000001B3ull;
  return h;
}

long peakRssKiB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr,
                 "usage: outline_bench torus N OUT | strip IN OUT | run IN [--threads T] [--repeat R] [--tolerance X] "
                 "[--load-only]\n");
    return 2;
  }
  const std::string cmd = argv[1];
  if (cmd == "torus" && argc == 4) {
    writeAsset(torus(std::stoul(argv[2])), argv[3], WriteOptions{});
    return 0;
  }
  if (cmd == "strip" && argc == 4) {
    Scene s = loadAsset(argv[2]);
    for (Mesh& m : s.meshes)
      for (Primitive& p : m.primitives)
        std::erase_if(p.attributes,
                      [](const Attribute& a) { return a.semantic == "NORMAL" || a.semantic == "TANGENT"; });
    writeAsset(s, argv[3], WriteOptions{});
    return 0;
  }
  if (cmd != "run") return 2;
  int threads = 1, repeat = 5;
  double tolerance = OutlineNormalOptions{}.weldTolerance;
  bool loadOnly = false;
  for (int i = 3; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--threads" && i + 1 < argc) threads = std::stoi(argv[++i]);
    else if (a == "--repeat" && i + 1 < argc) repeat = std::stoi(argv[++i]);
    else if (a == "--tolerance" && i + 1 < argc) tolerance = std::stod(argv[++i]);
    else if (a == "--load-only") loadOnly = true;
    else return 2;
  }
  const Scene scene = loadAsset(argv[2]);
  size_t triangles = 0, vertices = 0, clusters = 0, fallbacks = 0, degenerate = 0;
  std::vector<double> ms;
  uint64_t hash = 0xcbf29ce484222325ull;
  for (int r = 0; r < (loadOnly ? 0 : repeat); ++r) {
    triangles = vertices = clusters = fallbacks = degenerate = 0;
    hash = 0xcbf29ce484222325ull;
    double elapsed = 0;
    for (const Mesh& m : scene.meshes) {
      const auto start = std::chrono::steady_clock::now();
      const MeshOutlineNormals out = computeOutlineNormals(m, tolerance, threads);
      elapsed += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      triangles += out.stats.triangles;
      vertices += out.stats.vertices;
      clusters += out.stats.clusters;
      fallbacks += out.stats.fallbacks;
      degenerate += out.stats.degenerateTriangles;
      for (const auto& p : out.perPrimitive) hash = fnv(hash, p.data(), p.size() * sizeof(float));
    }
    ms.push_back(elapsed);
  }
  std::sort(ms.begin(), ms.end());
  const double median = ms.empty() ? 0 : ms[ms.size() / 2];
  std::printf(
      "{\"input\":\"%s\",\"threads\":%d,\"tolerance\":%.9g,\"repeat\":%d,\"triangles\":%zu,\"vertices\":%zu,"
      "\"clusters\":%zu,\"fallbacks\":%zu,\"degenerate\":%zu,\"medianMs\":%.3f,\"minMs\":%.3f,"
      "\"mTrianglesPerS\":%.3f,\"hash\":\"%016llx\",\"peakRssKiB\":%ld}\n",
      argv[2], threads, tolerance, loadOnly ? 0 : repeat, triangles, vertices, clusters, fallbacks, degenerate, median,
      ms.empty() ? 0 : ms.front(), median > 0 ? double(triangles) / median / 1e3 : 0, (unsigned long long)hash,
      peakRssKiB());
  return 0;
}
