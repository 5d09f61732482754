// `toonbake bake`: load, run the passes in order, write, and report what each
// step did and how long it took. Passes are free functions over the Scene;
// none exist yet beyond the validated round trip.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "draw_batching.h"
#include "cel_lod_pass.h"
#include "inspect.h"
#include "outline_normals.h"
#include "toon_materials.h"
#include "writer.h"

namespace toonbake {

struct BakeOptions {
  WriteOptions write;
  bool toonMaterials = true;  // pass "materials" (material/toon_materials.h)
  ToonOptions toon;
  OutlineNormalOptions outlineNormals;  // mesh/outline_normals.h; pass "outline-normals"
  BatchingOptions batching;             // bake/draw_batching.h; pass "batching"
  CelLodOptions celLod;                 // bake/cel_lod_pass.h; pass "cel-lod" (after batch)
};

struct StepTiming {
  std::string name;  // "load", "write", later one per pass
  double milliseconds = 0;
};

// What one pass did, for the report: its name, time, and its own figures
// (counts, errors measured) as JSON.
struct PassReport {
  std::string name;
  double milliseconds = 0;
  Json details = Json::object();
};

struct BakeResult {
  InspectFigures input;
  InspectFigures output;
  std::vector<StepTiming> timings;  // load, each pass, write
  std::vector<PassReport> passes;
  std::vector<std::filesystem::path> files;  // written, as writeAsset reports them
  std::vector<std::string> warnings;
};

BakeResult bakeFile(const std::filesystem::path& input, const std::filesystem::path& output, const BakeOptions& options);

Json bakeReportToJson(const BakeResult& result, const std::filesystem::path& input, const std::filesystem::path& output);


}  // namespace toonbake
