// The bake: the passes, in order, as free functions over one Scene.
//
//   materials        material/toon_materials.h   PBR / MToon → toon materials, textures
//   outline-normals  mesh/outline_normals.h      smoothed normals for hull outlines
//   streams          bake/drop_unread_streams.h  vertex streams nothing reads are dropped
//   batching         bake/batching/draw_batching.h  families, atlases, instancing, cluster merge
//   cel-lod          mesh/cel_lod_pass.h         LOD chains, per-vertex cel levels
//   quantize         mesh/quantize_streams.h     integer vertex streams (last: it moves node frames)
//
// Each pass has an options struct with `enabled` (the one way to switch it
// off) and `threads`; bakeScene sets every pass's threads from
// BakeOptions::threads (0: all hardware threads; the output is the same for
// any value). A pass returns its own report as JSON; bakeScene times it.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "bake/batching/draw_batching.h"
#include "bake/drop_unread_streams.h"
#include "material/toon_materials.h"
#include "mesh/cel_lod_pass.h"
#include "mesh/outline_normals.h"
#include "mesh/quantize_streams.h"
#include "scene/inspect.h"
#include "scene/loader.h"
#include "scene/writer.h"

namespace toonbake {

struct BakeOptions {
  int threads = 0;                      // every pass; 0: all hardware threads
  ToonOptions toon;                     // pass "materials"
  OutlineNormalOptions outlineNormals;  // pass "outline-normals"
  DropStreamOptions streams;            // pass "streams"
  BatchingOptions batching;             // pass "batching"
  CelLodOptions celLod;                 // pass "cel-lod" (after batching: it simplifies what is drawn)
  QuantizeOptions quantize;             // pass "quantize"
  WriteOptions write;                   // bakeFile only
};

// One step of a bake: load, a pass, or write. Passes carry their own figures
// (counts, errors measured) in `details`; load and write have none.
struct StepReport {
  std::string name;
  double milliseconds = 0;
  Json details;  // null for load and write
  bool isPass() const { return !details.is_null(); }
};

struct BakeReport {
  InspectFigures input;
  InspectFigures output;
  std::vector<StepReport> steps;             // load (bakeFile), each pass run, write (bakeFile)
  std::vector<std::filesystem::path> files;  // written, as writeAsset reports them (bakeFile)
  std::vector<std::string> fileSha256;       // of each file's bytes as written (bakeFile)
  std::vector<std::string> warnings;
};

// Runs the enabled passes over `scene` in order. Throws AssetError (with an
// empty file: the caller knows it) when a pass refuses the scene.
BakeReport bakeScene(Scene& scene, const BakeOptions& options);

// Load, bakeScene, write; errors name the input file.
BakeReport bakeFile(const std::filesystem::path& input, const std::filesystem::path& output,
                    const BakeOptions& options);

// The load options a bake of these options needs (missing images allowed
// only where the materials pass will replace them).
LoadOptions loadOptionsFor(const BakeOptions& options);

Json bakeReportToJson(const BakeReport& report, const std::filesystem::path& input,
                      const std::filesystem::path& output);

}  // namespace toonbake
