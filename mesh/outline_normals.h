// The outline-normals pass: a smoothed normal per vertex for inverted-hull
// outlines, so the hull does not tear at hard edges, UV seams or material
// boundaries.
//
// Per mesh: weld positions across all its triangle primitives (position_weld.h;
// skinned and rigid primitives never weld together), sum angle-weighted face
// normals per welded point (angle_weighted_normals.h), and store the result
// (outline_normal_storage.h). Where the sum cancels (back-to-back sheets,
// fins) a vertex falls back to its own NORMAL, else to the normal of its own
// unwelded faces, else zero (only a vertex with no usable triangle at all);
// each is counted. No NaN or Inf is ever written.
//
// Which meshes (outline_selection.h): `Auto` only those whose material has a
// hull outline; `Object` / `Tangent` every mesh with triangles; `None` none.
// Changes: adds or replaces `_OUTLINE_NORMAL` (Object, Auto) or adds a
// TEXCOORD_n set (Tangent) on the triangle primitives of the chosen meshes;
// nothing else. Refuses (AssetError): Tangent on a chosen primitive without
// NORMAL or TANGENT (no MikkTSpace generator here: export tangents, or use
// object mode). Points and lines are never touched.
#pragma once

#include <string>
#include <vector>

#include "mesh/position_weld.h"
#include "scene/scene.h"

namespace toonbake {

enum class OutlineNormalMode { Auto, Object, Tangent };

struct OutlineNormalOptions {
  OutlineNormalMode mode = OutlineNormalMode::Auto;
  // Weld tolerance relative to the largest bounding-box extent of the mesh.
  double weldTolerance = kDefaultWeldTolerance;
  // Auto: the storage used for meshes it selects.
  bool autoTangent = false;
  int threads = 0;      // 0: all hardware threads; output is identical for any value
  bool enabled = true;  // --outline-normals none turns it off
};

// What smoothing one mesh found (the per-mesh report, minus the storage).
struct OutlineNormalStats {
  size_t vertices = 0, triangles = 0;
  size_t clusters = 0;        // distinct welded points
  size_t weldedVertices = 0;  // vertices - clusters: merged into another vertex's point
  double tolerance = 0;       // absolute weld tolerance used
  size_t degenerateTriangles = 0;
  size_t fallbacks = 0;             // referenced vertices whose welded sum cancelled: own NORMAL or own faces used
  size_t unresolved = 0;            // referenced vertices left at zero (no usable triangle, no NORMAL)
  size_t unreferencedVertices = 0;  // in no triangle: own NORMAL (or zero) copied
  size_t nonFinitePositions = 0;
  size_t comparedNormals = 0;                // vertices with a usable original NORMAL
  double maxAngleDeg = 0, meanAngleDeg = 0;  // smoothed vs original NORMAL
};

struct MeshOutlineNormals {
  std::vector<std::vector<float>> perPrimitive;  // 3 floats per vertex; empty for non-triangle primitives
  OutlineNormalStats stats;
};

// The smoothing alone (no Scene change): welds across the mesh's triangle
// primitives and returns the outline normal of every vertex.
MeshOutlineNormals computeOutlineNormals(const Mesh& mesh, double weldTolerance, int threads = 1);

// "auto" | "object" | "tangent" | "none"; false for anything else.
// "auto" | "object" | "tangent" set the mode; "none" switches the pass off.
bool parseOutlineNormalMode(const std::string& text, OutlineNormalOptions& options);
const char* outlineNormalModeName(const OutlineNormalOptions& options);

// Runs the pass; returns {"mode", "weldTolerance", "meshes": [per-mesh report],
// totals}. Per mesh: vertices, triangles, clusters, weldedVertices, tolerance,
// degenerateTriangles, fallbacks, unresolved, unreferencedVertices,
// maxAngleDeg / meanAngleDeg (smoothed vs original NORMAL), milliseconds.
Json bakeOutlineNormals(Scene& scene, const OutlineNormalOptions& options);

}  // namespace toonbake
