// toonbake command line: a thin front end over bake/ and fixtures/.
// Exit codes: 0 ok, 1 the input could not be processed, 2 usage error.
#include <cstdio>
#include <exception>
#include <iostream>
#include <new>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "bake/batching/frame_cost.h"
#include "bake/pipeline.h"
#include "cli/bake_flags.h"
#include "cli/batch_command.h"
#include "cli/one_bake_heap.h"
#include "cli/render_command.h"
#include "fixtures/asset_yard.h"
#include "fixtures/vr_level.h"
#include "scene/atomic_file.h"
#include "scene/error.h"
#include "scene/file_access.h"
#include "scene/inspect.h"
#include "scene/loader.h"
#include "scene/referenced_files.h"
#include "scene/scene_ops.h"
#include "scene/version.h"
#include "scene/writer.h"

namespace {

using namespace toonbake;

void printError(const std::string& message) { std::fprintf(stderr, "toonbake: error: %s\n", message.c_str()); }

int runInspect(const std::string& file, bool json, int cameraPathViews) {
  LoadReport report;
  Scene scene = loadAsset(file, &report);
  const InspectFigures f = inspectScene(scene);
  Json j = figuresToJson(f);
  if (cameraPathViews > 0) {
    computeWorldTransforms(scene);
    const DrawnNodes drawn = drawnNodesWithBounds(scene);
    const FrameCost cost = estimateFrameCost(scene, drawn, eyeHeightCameraPath(drawn.all(), cameraPathViews));
    j["cameraPath"] = {
        {"views", cost.views}, {"meanTriangles", cost.meanTriangles}, {"meanDrawCalls", cost.meanDrawCalls}};
  }
  if (json) std::cout << j.dump(2) << "\n";
  else {
    std::cout << formatFigures(f);
    if (cameraPathViews > 0)
      std::cout << fmt::format(
          "{:<20}{:.0f} triangles, {:.1f} draw calls per frame (mean of {} views, frustum-culled by node bounds)\n",
          "cameraPath", j["cameraPath"]["meanTriangles"].get<double>(), j["cameraPath"]["meanDrawCalls"].get<double>(),
          cameraPathViews);
  }
  for (const auto& w : report.warnings) std::fprintf(stderr, "toonbake: warning: %s: %s\n", file.c_str(), w.c_str());
  return 0;
}

// The input's bytes on disk: the file, and for a .gltf the buffers and images
// it names (read again, after the bake read them); 0 when that fails.
size_t inputBytes(const std::filesystem::path& in) {
  try {
    size_t n = std::filesystem::file_size(in);
    if (outputFormatForPath(in) == OutputFormat::Gltf) {
      const ByteVector text = readWholeFile(in, in.filename().string(), "");
      const Json doc = Json::parse(text.begin(), text.end(), nullptr, false);
      if (doc.is_discarded()) return 0;
      forEachReferencedFile(doc, in.parent_path(), in.filename().string(),
                            [&n](const ReferencedFile& f) { n += f.bytes.size(); });
    }
    return n;
  } catch (const std::exception&) {
    return 0;
  }
}

int runBake(const std::string& in, const std::string& out, const std::string& reportPath, const BakeOptions& options,
            bool quiet, const std::string& lodReportPath) {
  keepHeapForOneBake();
  // A bake killed earlier in the output's folder left temporaries (and maybe a .gltf + .bin pair half
  // renamed): clear them first, as batch does for its whole output tree.
  removeStaleTemporaries(std::filesystem::path(out).parent_path(), /*recursive=*/false);
  const BakeReport result = bakeFile(in, out, options);
  if (!lodReportPath.empty()) {
    Json details;
    for (const StepReport& s : result.steps)
      if (s.name == "cel-lod") details = s.details;
    const std::string text =
        lodReportPath.ends_with(".json") ? details["trials"].dump(2) + "\n" : celLodTrialsCsv(details);
    writeFileAtomically(lodReportPath, text.data(), text.size());
  }
  for (const auto& w : result.warnings) std::fprintf(stderr, "toonbake: warning: %s: %s\n", in.c_str(), w.c_str());
  if (!reportPath.empty()) {
    const std::string text = bakeReportToJson(result, in, out).dump(2) + "\n";
    writeFileAtomically(reportPath, text.data(), text.size());
  }
  if (!quiet) {
    std::cout << formatComparison(result.input, result.output);
    size_t written = 0;
    for (const std::filesystem::path& f : result.files) written += std::filesystem::file_size(f);
    if (const size_t read = inputBytes(in))
      std::cout << fmt::format("{:<20}{:>12}{:>12}{:>14.3f}\n", "file bytes", read, written,
                               double(written) / double(read));
  }
  return 0;
}

int runFixture(const std::string& kind, const std::string& out, uint32_t seed, int scale,
               const std::vector<double>& offset, const std::vector<std::string>& assets) {
  if (kind == "asset-yard") {
    if (assets.empty()) throw CLI::ValidationError("--assets", "asset-yard needs --assets GROUND,PROP,...");
    AssetYardOptions yard;
    for (const std::string& a : assets) yard.assets.emplace_back(a);
    yard.copies = scale;
    yard.seed = seed;
    writeAsset(makeAssetYard(yard), out, WriteOptions{});
    return 0;
  }
  if (kind != "vr-level")
    throw CLI::ValidationError("fixture", "unknown fixture '" + kind + "' (known: vr-level, asset-yard)");
  VrLevelOptions options{seed, scale};
  if (!offset.empty()) options.offset = {offset[0], offset[1], offset[2]};
  const Scene scene = makeVrLevel(options);
  writeAsset(scene, out, WriteOptions{});
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"toonbake: glTF 2.0 baking for stylized toon rendering in VR"};
  app.set_version_flag("--version", std::string("toonbake ") + TOONBAKE_VERSION);
  app.require_subcommand(1);

  std::string inspectFile;
  bool inspectJson = false;
  auto* inspect = app.add_subcommand("inspect", "Print the figures of a glTF/GLB file (draw calls, triangles, ...)");
  inspect->add_option("FILE", inspectFile, "input .gltf/.glb/.vrm")->required();
  inspect->add_flag("--json", inspectJson, "print JSON with the keys nodes, meshes, primitives, drawCalls, ...");
  int inspectCameraPath = 0;
  inspect
      ->add_option(
          "--camera-path", inspectCameraPath,
          "also estimate triangles and draws per frame over N eye-height viewpoints (bake/batching/frame_cost.h)")
      ->check(CLI::Range(1, 100000));

  std::string bakeIn, bakeOut, bakeReport, bakeLodReport;
  bool bakeQuiet = false;
  auto* bake = app.add_subcommand("bake", "Load, run the baking passes, write the result");
  bake->add_option("IN", bakeIn, "input .gltf/.glb/.vrm")->required();
  bake->add_option("-o,--output", bakeOut, "output file: .glb (default) or .gltf (+ .bin)")->required();
  bake->add_option("--report", bakeReport, "write a JSON report: input/output figures, per-step timings");
  bake->add_flag("-q,--quiet", bakeQuiet, "do not print the before/after table");
  bake->add_option("--lod-report", bakeLodReport,
                   "write the cel-lod simplifications tried (speed against error): CSV, or JSON if FILE ends in .json");
  BakeFlags bakeFlags;
  addBakeFlags(bake, bakeFlags);

  std::string fixtureKind, fixtureOut;
  uint32_t fixtureSeed = 1;
  int fixtureScale = 1;
  auto* fixture = app.add_subcommand("fixture", "Generate a procedural test asset");
  fixture->add_option("KIND", fixtureKind, "vr-level, or asset-yard (a level assembled from --assets)")->required();
  fixture->add_option("-o,--output", fixtureOut, "output file")->required();
  fixture->add_option("--seed", fixtureSeed, "random seed")->capture_default_str();
  fixture->add_option("--scale", fixtureScale, "multiply the level K times (asset-yard: copies of every prop)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  std::vector<double> fixtureOffset;
  fixture->add_option("--offset", fixtureOffset, "move the whole level by X,Y,Z metres (precision tests)")
      ->delimiter(',')
      ->expected(3)
      ->check(CLI::Range(-1e7, 1e7));

  std::vector<std::string> fixtureAssets;
  fixture->add_option("--assets", fixtureAssets, "asset-yard: GROUND,PROP,... glTF files (the ground placed once)")
      ->delimiter(',');

  BatchCommand batchCommand;
  auto* batch = addBatchCommand(app, batchCommand);

  RenderCommand renderCommand;
  auto* render = addRenderCommand(app, renderCommand);
  CompareCommand compareCommand;
  auto* compare = addCompareCommand(app, compareCommand);

  try {
    app.parse(argc, argv);
    if (*bake) restartWithHugePageHeap(argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }

  try {
    if (*inspect) return runInspect(inspectFile, inspectJson, inspectCameraPath);
    if (*bake) return runBake(bakeIn, bakeOut, bakeReport, resolveBakeFlags(bakeFlags), bakeQuiet, bakeLodReport);
    if (*fixture) return runFixture(fixtureKind, fixtureOut, fixtureSeed, fixtureScale, fixtureOffset, fixtureAssets);
    if (*batch) return runBatchCommand(batchCommand);
    if (*render) return runRenderCommand(renderCommand);
    if (*compare) return runCompareCommand(compareCommand);
  } catch (const CLI::ValidationError& e) {
    printError(e.what());
    return 2;
  } catch (const BatchUsageError& e) {
    printError(e.what());
    return 2;
  } catch (const ConfigError& e) {
    printError(e.what());
    return 2;
  } catch (const AssetError& e) {
    printError(e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    printError("out of memory");
    return 1;
  } catch (const std::exception& e) {
    printError(std::string("internal error: ") + e.what());
    return 1;
  }
  return 2;
}
