#include "bake_pipeline.h"

#include <chrono>

#include "error.h"
#include "loader.h"
#include "outline_normal_storage.h"
#include "toonbake_version.h"

namespace toonbake {

namespace {
class Stopwatch {
 public:
  double elapsedMs() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};
}  // namespace

BakeResult bakeFile(const std::filesystem::path& input, const std::filesystem::path& output, const BakeOptions& options) {
  BakeResult result;
  Stopwatch load;
  LoadReport loadReport;
  LoadOptions loadOptions;
  loadOptions.allowMissingImages = options.toonMaterials && options.toon.allowMissingTextures;
  Scene scene = loadAsset(input, &loadReport, loadOptions);
  result.timings.push_back({"load", load.elapsedMs()});
  result.warnings = loadReport.warnings;
  result.input = inspectScene(scene);

  // Passes, in order, each a free function over the Scene that returns what it
  // did: toon materials, outline normals, cel LOD, batching. Each is timed
  // and reported through runPass().
  auto runPass = [&](const std::string& name, auto&& pass) {
    Stopwatch clock;
    Json details = pass(scene);
    const double ms = clock.elapsedMs();
    result.timings.push_back({name, ms});
    result.passes.push_back({name, ms, std::move(details)});
  };
  if (options.toonMaterials)
    runPass("materials", [&](Scene& s) {
      try {
        Json details = convertMaterialsToToon(s, options.toon);
        for (const Json& w : details["warnings"]) result.warnings.push_back(w.get<std::string>());
        return details;
      } catch (const MaterialError& e) {
        throw AssetError(input.filename().string(), e.pointer(), e.message());
      }
    });
  runPass("outline-normals", [&](Scene& s) {
    try {
      return bakeOutlineNormals(s, options.outlineNormals);
    } catch (const OutlineNormalRefusal& e) {
      throw AssetError(input.filename().string(), e.pointer(), e.what());
    }
  });
  if (options.batching.enabled) runPass("batching", [&](Scene& s) {
    BatchingOptions b = options.batching;
    b.materialFamilies = b.materialFamilies && options.toonMaterials;
    b.atlases = b.atlases && options.toonMaterials;
    try {
      return batchDrawCalls(s, b);
    } catch (const MaterialError& e) {
      throw AssetError(input.filename().string(), e.pointer(), e.message());
    }
  });
  if (options.celLod.enabled) runPass("cel-lod", [&](Scene& s) { return bakeCelLod(s, options.celLod); });

  Stopwatch write;
  const WrittenAsset written = writeAsset(scene, output, options.write);
  result.timings.push_back({"write", write.elapsedMs()});
  result.output = inspectScene(scene);
  result.output.extensionsUsed = written.extensionsUsed;
  result.output.extensionsRequired = written.extensionsRequired;
  result.files = written.files;
  return result;
}

Json bakeReportToJson(const BakeResult& result, const std::filesystem::path& input, const std::filesystem::path& output) {
  Json j = Json::object();
  j["toonbake"] = TOONBAKE_VERSION;
  j["input"] = {{"file", input.string()}, {"figures", figuresToJson(result.input)}};
  j["output"] = {{"file", output.string()}, {"figures", figuresToJson(result.output)}};
  Json timings = Json::array();
  for (const StepTiming& t : result.timings) timings.push_back({{"step", t.name}, {"milliseconds", t.milliseconds}});
  j["timings"] = timings;
  Json passes = Json::array();
  for (const PassReport& p : result.passes)
    passes.push_back({{"pass", p.name}, {"milliseconds", p.milliseconds}, {"details", p.details}});
  j["passes"] = passes;
  j["warnings"] = result.warnings;
  return j;
}

}  // namespace toonbake
