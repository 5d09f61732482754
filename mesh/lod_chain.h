// The LOD chain of one mesh: coarser levels chosen by target error, each
// level's real error measured (sampled Hausdorff against LOD0, hausdorff.h)
// and its cel band error (cel_band_error.h); levels that would never be
// selected in the view range are not made.
//
// Level k (1..maxLevels) aims at the error one pixel allows at a distance
// spread geometrically between the last kept level's switch distance (at
// first the largest of near, the radius and far / 2^(maxLevels + 1)) and far:
// from * (far / from)^(1 / (levels left + 1)). The aim is divided by how
// much the last measured error exceeded meshopt's own estimate (about 3x on
// smooth surfaces). Each level is simplified from LOD0 (simplifier:
// lod_simplify.h): simplifying from the previous level made levels 2-3 cost
// milliseconds but measured 1.85x / 2.1x gltfpack's error on the benchmark torus. Its switch distance comes from the
// measured error, not the aim:
//   s = hausdorff_m · H / (2 · tan(fovY/2) · px) + radius_m
// (the radius makes it hold for the nearest point of the bounding sphere,
// since the runtime measures d to the sphere's centre). A level is kept when
// it has at most 80 % of the previous level's triangles and s < far; one whose
// successor switches at or before `near` is dropped (never selected). No level
// is tried once 80 % of the previous level's triangles is fewer than the
// simplifier leaves with no error limit (locked borders and seams): such a
// trial could only come back too close to the previous level. (That limit is
// found first for small meshes, and for large ones once a trial has failed.)
// Refuses (noChainReason, no levels): meshes without triangle primitives,
// meshes with morph targets (their targets would need the same simplification
// and their error under every weight; left as they are), meshes where no level
// is kept (e.g. a 2-triangle quad, which no trial can reduce). Changes nothing
// in the input.
#pragma once

#include <cstdint>
#include <string>
#include <optional>
#include <vector>

#include "mesh/cel_band_error.h"
#include "scene/scene.h"

namespace toonbake {

// docs/design-notes.md's screen-space error: px = err · H / (2 · d · tan(fovY/2)).
struct ScreenModel {
  double heightPx = 1920;         // one Quest 2 eye, 1832 x 1920
  double fovYRadians = M_PI / 2;  // 90 degrees
  double pixels(double errMetres, double distance) const;
  double distanceFor(double errMetres, double px) const;  // d where err is px pixels
  double errorFor(double px, double distance) const;      // the error that is px pixels at d
};

struct LodChainSettings {
  double nearMetres = 0.3, farMetres = 50;
  double metresPerUnit = 1;    // largest world scale among the mesh's nodes
  double radiusMetres = 0;     // bounding-sphere radius, largest among them
  double pxThreshold = 1;      // geometric error allowed at the switch distance
  double bandPxThreshold = 1;  // band displacement allowed for vertex cel
  int maxLevels = 3;
  ScreenModel screen;
  std::vector<Direction> lights;                            // mesh space
  std::vector<double> bandThresholds = {1.0 / 3, 2.0 / 3};  // N·L where bands change (cel_band_error.h)
  int threads = 1;
};

struct LodLevel {
  Mesh mesh;  // level 0: empty (the input mesh itself)
  size_t triangles = 0, vertices = 0;
  double targetError = 0;      // what the simplifier aimed at, mesh units
  double simplifierError = 0;  // what it estimated, mesh units
  double hausdorff = 0;        // measured vs LOD0, mesh units
  double band = -1;            // band displacement, mesh units; < 0: no NORMAL
  size_t zeroAreaRemoved = 0;
  double milliseconds = 0;  // simplify + measure
  // Per primitive: level vertex -> LOD0 vertex (empty: the primitive was passed through).
  std::vector<std::vector<uint32_t>> sourceVertex;
};

// Every simplification tried, kept or not: the speed-against-error data.
struct LodTrial {
  int level = 0;
  double targetError = 0, simplifierError = 0, hausdorff = 0;  // mesh units
  size_t triangles = 0;
  double simplifyMs = 0, measureMs = 0;
  bool kept = false;
};

struct LodChain {
  std::vector<LodLevel> levels;  // [0] = LOD0 figures
  std::vector<LodTrial> trials;
  std::string noChainReason;  // set when levels.size() < 2
};

double switchDistance(double errorUnits, const LodChainSettings& s, double pxThreshold);

LodChain buildLodChain(const Mesh& mesh, const LodChainSettings& settings);

// What buildLodChain reads, so that meshes equal after batching (copies of a
// part in many clusters, the same prop in many rooms) get one chain built
// and copied: the geometry (mode, indices, every attribute's bits, morph
// targets, default weights) and every setting except the thread count.
// Names, materials, extensions and extras are not read by the chain
// (indexLod0Streams takes them from the mesh the level is for).
uint64_t chainInputHash(const Mesh& mesh, const LodChainSettings& settings);
bool sameChainInput(const Mesh& a, const LodChainSettings& sa, const Mesh& b, const LodChainSettings& sb);

// Carrying a chain to a similar copy (similar_copy.h) instead of building
// one. The copy's settings must agree with the original's in everything the
// chain's choices read (all but the key light, which only the band errors
// read, and the radius: the levels are selected per node from the carried
// errors anyway); its vertices may be carryTolerance from the original's
// image (a quarter of the bound's slack, or a millionth of the radius: the
// float rounding of the positions batching baked).
bool sameChainChoices(const LodChainSettings& a, const LodChainSettings& b);
double carryTolerance(const LodChainSettings& settings);

// The chain carried to the copy: the same levels as index lists over the
// copy's streams, each level's Hausdorff error the original's times the
// scale plus twice the copy's deviation (certified: the copy's level and
// LOD0 are each within the deviation of the original's under the
// similarity), band errors measured on the copy (its normals, its light
// directions); no trials listed (it tried nothing). nullopt when that would
// move a level's error by more than half a percent (or half the slack): the
// copy builds its own chain then.
std::optional<LodChain> carryChain(const LodChain& chain, const Mesh& copy, double scale, double deviation,
                                   const LodChainSettings& settings);

// Carrying a chain to a mesh that holds a similar copy of the chain's whole
// mesh among extra triangles of its own (similar_part.h; settings as for
// carryChain): each level is the original's level on the mesh's vertices
// plus the extra triangles simplified alone (aiming at the original level's
// aim, then once more at the carried error if they came out above it), its
// error the larger of the carried error (as carryChain's) and the extra
// triangles' own, measured against their LOD0 (certified: the distance of
// a union is at most the larger of its parts'). A level keeping more than
// 80 % of the previous one's triangles is left out. Trials list the levels
// made, band errors are measured on the mesh. nullopt when the original has
// no chain, or carryChain's deviation test fails, or no level is left.
struct SimilarPart;
std::optional<LodChain> carryChainToPart(const LodChain& chain, const Mesh& original, const Mesh& mesh,
                                         const SimilarPart& part, const LodChainSettings& settings);

// The error too small to matter (0.01 px at the near distance), mesh units:
// the Hausdorff bound's absolute slack.
double invisibleUnits(const LodChainSettings& settings);

// The level as index lists over LOD0's own vertex streams: every level vertex
// is an LOD0 vertex bit for bit, so the file need not store it twice (the
// writer shares equal streams). Primitives passed through keep LOD0's as is.
Mesh indexLod0Streams(const Mesh& lod0, const LodLevel& level);

size_t triangleCount(const Mesh& mesh);
size_t vertexCount(const Mesh& mesh);

}  // namespace toonbake
