#include "bake/pipeline.h"

#include <chrono>

#include "bake/gpu_draw_table.h"
#include "scene/error.h"
#include "scene/loader.h"
#include "scene/version.h"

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

LoadOptions loadOptionsFor(const BakeOptions& options) {
  LoadOptions load;
  load.allowMissingImages = options.toon.enabled && options.toon.allowMissingTextures;
  load.threads = options.threads;
  return load;
}

BakeReport bakeScene(Scene& scene, const BakeOptions& options) {
  BakeReport report;
  // A draw table from an earlier bake describes a scene these passes change
  // (and would count as a verbatim root extension): the draw-table pass
  // writes it again when the target asks for it.
  if (scene.extensions.is_object()) scene.extensions.erase(kGpuDrivenExtension);
  std::erase(scene.extensionsUsed, std::string(kGpuDrivenExtension));
  report.input = inspectScene(scene);
  auto runPass = [&](const std::string& name, auto&& pass) {
    Stopwatch clock;
    Json details = pass();
    report.steps.push_back({name, clock.elapsedMs(), std::move(details)});
  };

  if (options.toon.enabled)
    runPass("materials", [&] {
      ToonOptions toon = options.toon;
      toon.threads = options.threads;
      Json details = convertMaterialsToToon(scene, toon);
      for (const Json& w : details["warnings"]) report.warnings.push_back(w.get<std::string>());
      return details;
    });
  if (options.outlineNormals.enabled)
    runPass("outline-normals", [&] {
      OutlineNormalOptions outline = options.outlineNormals;
      outline.threads = options.threads;
      return bakeOutlineNormals(scene, outline);
    });
  if (options.streams.enabled)
    runPass("streams", [&] {
      DropStreamOptions streams = options.streams;
      streams.tangentOutlineNormals =
          options.outlineNormals.enabled && (options.outlineNormals.mode == OutlineNormalMode::Tangent ||
                                             (options.outlineNormals.mode == OutlineNormalMode::Auto &&
                                              options.outlineNormals.autoTangent));
      return dropUnreadStreams(scene, streams);
    });
  const bool gpuDriven = options.batching.enabled && options.batching.target == BatchingOptions::Target::GpuDriven;
  if (options.batching.enabled && !gpuDriven)
    runPass("batching", [&] {
      // Families and atlases rewrite toon materials: without the toon pass there are none.
      BatchingOptions batching = options.batching;
      batching.threads = options.threads;
      batching.materialFamilies = batching.materialFamilies && options.toon.enabled;
      batching.atlases = batching.atlases && options.toon.enabled;
      return batchDrawCalls(scene, batching);
    });
  if (options.celLod.enabled)
    runPass("cel-lod", [&] {
      CelLodOptions lod = options.celLod;
      lod.threads = options.threads;
      return bakeCelLod(scene, lod);
    });

  if (options.quantize.enabled)
    runPass("quantize", [&] {
      QuantizeOptions quantize = options.quantize;
      quantize.screen = options.celLod.screen;
      quantize.threads = options.threads;
      if (options.celLod.viewNear >= 0) quantize.nearMetres = options.celLod.viewNear;
      Json details = quantizeStreams(scene, quantize);
      // It may add rim scales and texture transforms to toon materials: their
      // identity (key) is of what they now say.
      for (Material& m : scene.materials)
        if (m.extensions.is_object() && m.extensions.contains(kToonExtension))
          m.extensions[kToonExtension]["key"] = canonicalKeyOfJson(m.extensions[kToonExtension]);
      return details;
    });

  if (gpuDriven) runPass("draw-table", [&] { return recordGpuDrawTable(scene); });

  report.output = inspectScene(scene);
  return report;
}

BakeReport bakeFile(const std::filesystem::path& input, const std::filesystem::path& output,
                    const BakeOptions& options) {
  Stopwatch load;
  LoadReport loadReport;
  Scene scene = loadAsset(input, &loadReport, loadOptionsFor(options));
  const double loadMs = load.elapsedMs();

  BakeReport report;
  try {
    report = bakeScene(scene, options);
  } catch (const AssetError& e) {
    throw e.inFile(input.filename().string());
  }
  report.steps.insert(report.steps.begin(), StepReport{"load", loadMs, nullptr});
  report.warnings.insert(report.warnings.begin(), loadReport.warnings.begin(), loadReport.warnings.end());

  Stopwatch write;
  WriteOptions writeOptions = options.write;
  writeOptions.threads = options.threads;
  const WrittenAsset written = writeAsset(scene, output, writeOptions);
  report.steps.push_back({"write", write.elapsedMs(), nullptr});
  report.output.extensionsUsed = written.extensionsUsed;
  report.output.extensionsRequired = written.extensionsRequired;
  report.files = written.files;
  report.fileSha256 = written.sha256;
  return report;
}

Json bakeReportToJson(const BakeReport& report, const std::filesystem::path& input,
                      const std::filesystem::path& output) {
  Json j = Json::object();
  j["toonbake"] = TOONBAKE_VERSION;
  j["input"] = {{"file", input.string()}, {"figures", figuresToJson(report.input)}};
  j["output"] = {{"file", output.string()}, {"figures", figuresToJson(report.output)}};
  Json timings = Json::array();
  Json passes = Json::array();
  for (const StepReport& s : report.steps) {
    timings.push_back({{"step", s.name}, {"milliseconds", s.milliseconds}});
    if (s.isPass()) passes.push_back({{"pass", s.name}, {"milliseconds", s.milliseconds}, {"details", s.details}});
  }
  j["timings"] = timings;
  j["passes"] = passes;
  j["warnings"] = report.warnings;
  return j;
}

}  // namespace toonbake
