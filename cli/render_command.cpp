// See render_command.h.
#include "cli/render_command.h"

#include <unistd.h>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <iostream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "bake/pipeline.h"
#include "scene/atomic_file.h"
#include "scene/error.h"
#include "scene/loader.h"
#include "scene/writer.h"
#include "toonbake/renderer.h"

namespace toonbake {
namespace {

using OJson = nlohmann::ordered_json;

void addCommonFlags(CLI::App* c, RenderFlags& f) {
  c->add_option("--width", f.width, "image width in pixels")->check(CLI::Range(1u, 8192u))->capture_default_str();
  c->add_option("--height", f.height, "image height in pixels")->check(CLI::Range(1u, 8192u))->capture_default_str();
  auto* cam = c->add_option("--camera", f.camera, "EYE,TARGET as ex,ey,ez,tx,ty,tz (default: frame the scene bounds)");
  c->add_option("--camera-path", f.cameraPath, "N deterministic viewpoints at eye height 1.6 m")
      ->check(CLI::Range(1, 1000))
      ->excludes(cam);
  c->add_flag("--stereo", f.stereo, "both eyes in one VK_KHR_multiview pass, written side by side");
  c->add_option("--stereo-mode", f.stereoMode,
                "multiview (VK_KHR_multiview) or instanced (two instances a draw, layered)")
      ->check(CLI::IsMember({"multiview", "instanced"}))
      ->capture_default_str();
  c->add_option("--ipd", f.ipd, "interpupillary distance in metres")
      ->check(CLI::Range(0.0f, 1.0f))
      ->capture_default_str();
  c->add_flag("--validation", f.validation, "enable the Khronos validation layer (messages counted in the stats)");
  c->add_option("--path", f.path,
                "frame path: cpu (culling, LOD and a draw per primitive on the CPU), gpu-driven (compute culling and "
                "LOD, one indirect draw per pipeline), auto (gpu-driven for files baked with --target gpu-driven); "
                "compare: the baked side")
      ->check(CLI::IsMember({"auto", "cpu", "gpu-driven"}))
      ->capture_default_str();
  c->add_option("--animation", f.animation, "pose animation N at --time")->check(CLI::Range(0, 100000));
  c->add_option("--time", f.time, "animation time in seconds")->check(CLI::Range(0.0f, 1e6f));
  c->add_option("--frames", f.frames, "render each view N times; stats give the median cpuMs/gpuMs")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  c->add_option("--warmup", f.warmup, "frames rendered first and not counted")
      ->check(CLI::Range(0, 10000))
      ->capture_default_str();
}

std::vector<rt::Camera> camerasFor(const rt::BakedScene& scene, const RenderFlags& f) {
  const std::vector<rt::Mat4d> world = rt::worldMatrices(scene);
  if (f.cameraPath > 0) return rt::cameraPath(scene, world, f.cameraPath);
  rt::Camera c = rt::defaultCamera(scene, world, float(f.width) / float(f.height));
  if (!f.camera.empty()) {
    float v[6];
    char tail = 0;
    if (std::sscanf(f.camera.c_str(), "%f,%f,%f,%f,%f,%f%c", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &tail) != 6)
      throw CLI::ValidationError("--camera", "expected six numbers ex,ey,ez,tx,ty,tz, got '" + f.camera + "'");
    c.eye = {v[0], v[1], v[2]};
    c.target = {v[3], v[4], v[5]};
    const float dx = v[3] - v[0], dy = v[4] - v[1], dz = v[5] - v[2];
    if (dx * dx + dy * dy + dz * dz <= 0) throw CLI::ValidationError("--camera", "eye and target coincide");
    c.nearZ = 0.05f;
    c.farZ = std::max(c.farZ, 1000.0f);
  }
  return {c};
}

rt::RenderOptions renderOptions(const RenderFlags& f, const rt::BakedScene& scene) {
  rt::RenderOptions o;
  o.width = f.width;
  o.height = f.height;
  o.stereo = f.stereo;
  o.ipd = f.ipd;
  o.stereoMode =
      f.stereoMode == "instanced" ? rt::RenderOptions::StereoMode::Instanced : rt::RenderOptions::StereoMode::Multiview;
  o.validation = f.validation || std::getenv("TOONBAKE_VULKAN_VALIDATION") != nullptr;
  o.animation = f.animation;
  o.time = f.time;
  o.gpuDriven = f.path == "gpu-driven" || (f.path == "auto" && scene.gpuDrawTable.has_value());
  return o;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v.size() % 2 ? v[v.size() / 2] : (v[v.size() / 2 - 1] + v[v.size() / 2]) / 2;
}

OJson statsJson(const rt::FrameStats& s, const std::vector<double>& cpu, const std::vector<double>& gpu) {
  OJson j;
  j["drawCalls"] = s.drawCalls;
  j["geometryDraws"] = s.geometryDraws;
  j["hullOutlineDraws"] = s.hullOutlineDraws;
  j["screenOutlineDraws"] = s.screenOutlineDraws;
  j["pipelineBinds"] = s.pipelineBinds;
  j["descriptorBinds"] = s.descriptorBinds;
  j["pipelines"] = s.pipelines;
  j["trianglesSubmitted"] = s.trianglesSubmitted;
  j["views"] = s.views;
  j["gpuMemory"] = {{"vertexAndIndexBytes", s.gpuVertexIndexBytes},
                    {"textureBytes", s.gpuTextureBytes},
                    {"totalBytes", s.gpuVertexIndexBytes + s.gpuTextureBytes}};
  j["path"] = s.path;
  j["nodesDrawn"] = s.nodesDrawn;
  j["nodesCulled"] = s.nodesCulled;
  if (s.path == "gpu-driven")
    j["gpuCulling"] = {{"objectsTested", s.objectsTested},
                       {"objectsDrawn", s.objectsDrawn},
                       {"indirectDrawsOn", s.indirectDrawsOn}};
  j["vertexCelDraws"] = s.vertexCelDraws;
  j["lodLevelDraws"] = s.lodLevelDraws;
  j["cpuMs"] = cpu.size() > 1 ? median(cpu) : s.cpuMs;
  j["gpuMs"] = gpu.size() > 1 ? median(gpu) : s.gpuMs;
  if (cpu.size() > 1) {
    j["frames"] = cpu.size();
    j["cpuMsAll"] = cpu;
    j["gpuMsAll"] = gpu;
  }
  j["pipelineStatistics"] = {{"inputAssemblyPrimitives", s.statistics.inputAssemblyPrimitives},
                             {"vertexShaderInvocations", s.statistics.vertexShaderInvocations},
                             {"clippingInvocations", s.statistics.clippingInvocations},
                             {"fragmentShaderInvocations", s.statistics.fragmentShaderInvocations}};
  j["validationMessages"] = s.validationMessages;
  j["device"] = s.device;
  j["vulkanApi"] = s.vulkanApi;
  return j;
}

struct Frame {
  rt::RenderedImage image;
  OJson stats;
};

// Renders every camera; warm-up and repeated frames for timing.
std::vector<Frame> renderAll(const rt::BakedScene& scene, const RenderFlags& f,
                             const std::vector<rt::Camera>& cameras) {
  rt::Renderer renderer(scene, renderOptions(f, scene));
  std::vector<Frame> frames;
  for (const rt::Camera& c : cameras) {
    for (int i = 0; i < f.warmup; ++i) renderer.render(c, nullptr);
    std::vector<double> cpu, gpu;
    rt::FrameStats stats;
    Frame frame;
    for (int i = 0; i < f.frames; ++i) {
      frame.image = renderer.render(c, &stats);
      cpu.push_back(stats.cpuMs);
      gpu.push_back(stats.gpuMs);
    }
    frame.stats = statsJson(stats, cpu, gpu);
    frame.stats["camera"] = {{"eye", c.eye}, {"target", c.target}, {"fovYDegrees", c.fovYDegrees}};
    frames.push_back(std::move(frame));
  }
  return frames;
}

std::string numbered(const std::string& path, size_t i, size_t n) {
  if (n == 1) return path;
  const std::filesystem::path p(path);
  return (p.parent_path() / fmt::format("{}_{:03}{}", p.stem().string(), i, p.extension().string())).string();
}

void writePng(const std::string& path, const rt::RenderedImage& image) {
  const std::vector<uint8_t> png = rt::encodePng(image.layers > 1 ? rt::sideBySide(image) : image);
  writeFileAtomically(path, png.data(), png.size());
}

void writeText(const std::string& path, const std::string& text) {
  writeFileAtomically(path, text.data(), text.size());
}

// Runtime errors carry their own "file: /pointer: what" text: one line, exit 1.
template <typename F>
int reportingRuntimeErrors(F&& body) {
  try {
    return body();
  } catch (const rt::LoadError& e) {
    std::fprintf(stderr, "toonbake: error: %s\n", e.what());
  } catch (const rt::RenderError& e) {
    std::fprintf(stderr, "toonbake: error: rendering failed: %s\n", e.what());
  }
  return 1;
}

}  // namespace

CLI::App* addRenderCommand(CLI::App& app, RenderCommand& command) {
  auto* c = app.add_subcommand("render", "Render a baked file headless with the Vulkan toon renderer (PNG + stats)");
  c->add_option("FILE", command.file, "baked .glb or .gltf")->required();
  c->add_option("-o,--output", command.output, "PNG to write (a camera path writes NAME_000.png, ...)")->required();
  c->add_option("--stats", command.statsPath, "write the frame stats as JSON");
  addCommonFlags(c, command.flags);
  return c;
}

CLI::App* addCompareCommand(CLI::App& app, CompareCommand& command) {
  auto* c = app.add_subcommand(
      "compare", "Render an original (toon-converted in memory) and a baked file from the same cameras and compare");
  c->add_option("ORIGINAL", command.original, "the source .gltf/.glb")->required();
  c->add_option("BAKED", command.baked, "the baked .glb/.gltf")->required();
  c->add_option("-o,--output", command.output, "PNG: original | baked | difference × 4");
  c->add_flag("--json", command.json, "print the comparison as JSON");
  c->add_option("--tolerance", command.tolerance, "per-channel difference (0..255) a pixel may have")
      ->check(CLI::Range(0u, 255u))
      ->capture_default_str();
  addCommonFlags(c, command.flags);
  return c;
}

int runRenderCommand(const RenderCommand& command) {
  return reportingRuntimeErrors([&] {
    const rt::BakedScene scene = rt::loadBakedFile(command.file);
    const std::vector<rt::Camera> cameras = camerasFor(scene, command.flags);
    const std::vector<Frame> frames = renderAll(scene, command.flags, cameras);
    for (size_t i = 0; i < frames.size(); ++i) writePng(numbered(command.output, i, frames.size()), frames[i].image);
    if (!command.statsPath.empty()) {
      OJson j = frames.size() == 1 ? frames[0].stats : OJson{{"frames", OJson::array()}};
      if (frames.size() > 1)
        for (const Frame& f : frames) j["frames"].push_back(f.stats);
      writeText(command.statsPath, j.dump(2) + "\n");
    }
    return 0;
  });
}

int runCompareCommand(const CompareCommand& command) {
  // The original, converted the way `bake` would, written to a private temporary directory.
  // Batching and LOD are what the comparison measures, so they stay off.
  BakeOptions toonOnly;
  toonOnly.batching.enabled = false;
  toonOnly.celLod.enabled = false;
  toonOnly.quantize.enabled = false;  // the float original is the reference
  Scene original = loadAsset(command.original, nullptr, loadOptionsFor(toonOnly));
  try {
    bakeScene(original, toonOnly);
  } catch (const AssetError& e) {
    throw e.inFile(std::filesystem::path(command.original).filename().string());
  }
  std::string dirTemplate = (std::filesystem::temp_directory_path() / "toonbake-compare-XXXXXX").string();
  if (!mkdtemp(dirTemplate.data())) throw AssetError(command.original, "", "cannot create a temporary directory");
  const std::filesystem::path tempDir(dirTemplate);
  struct Cleanup {
    std::filesystem::path dir;
    ~Cleanup() {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
  } cleanup{tempDir};
  const std::filesystem::path convertedPath = tempDir / "original-toon.glb";
  writeAsset(original, convertedPath, WriteOptions{});

  return reportingRuntimeErrors([&] {
    const rt::BakedScene a = rt::loadBakedFile(convertedPath);
    const rt::BakedScene b = rt::loadBakedFile(command.baked);
    const std::vector<rt::Camera> cameras = camerasFor(a, command.flags);
    RenderFlags originalFlags = command.flags;
    originalFlags.path = "cpu";  // the reference is the CPU path
    const std::vector<Frame> fa = renderAll(a, originalFlags, cameras);
    const std::vector<Frame> fb = renderAll(b, command.flags, cameras);
    // One difference over all cameras: the images are concatenated.
    rt::RenderedImage all[2];
    for (int side = 0; side < 2; ++side) {
      const auto& frames = side == 0 ? fa : fb;
      all[side].width = frames[0].image.width;
      all[side].height = frames[0].image.height;
      all[side].layers = 0;
      for (const Frame& f : frames) {
        all[side].layers += f.image.layers;
        all[side].rgba.insert(all[side].rgba.end(), f.image.rgba.begin(), f.image.rgba.end());
      }
    }
    const rt::ImageDifference d = rt::compareImages(all[0], all[1], command.tolerance);
    OJson j;
    j["original"] = {{"file", command.original}, {"stats", OJson::array()}};
    j["baked"] = {{"file", command.baked}, {"stats", OJson::array()}};
    for (const Frame& f : fa) j["original"]["stats"].push_back(f.stats);
    for (const Frame& f : fb) j["baked"]["stats"].push_back(f.stats);
    j["difference"] = {{"meanAbsoluteDifference", d.meanAbsoluteDifference},
                       {"pixelsBeyondTolerance", d.pixelsBeyondTolerance},
                       {"pixelsBeyondTolerancePercent", d.pixelsBeyondTolerance * 100.0},
                       {"tolerance", d.tolerance},
                       {"psnr", d.psnr},
                       {"pixels", d.pixels}};
    // "No visible change": at most 0.5 % of pixels beyond the tolerance.
    j["noVisibleChange"] = d.pixelsBeyondTolerance <= 0.005;
    if (!command.output.empty()) {
      // Stack all cameras vertically, each stereo pair side by side.
      auto stack = [](const std::vector<Frame>& frames) {
        rt::RenderedImage out;
        for (const Frame& f : frames) {
          const rt::RenderedImage s = f.image.layers > 1 ? rt::sideBySide(f.image) : f.image;
          out.width = s.width;
          out.height += s.height;
          out.rgba.insert(out.rgba.end(), s.rgba.begin(), s.rgba.end());
        }
        return out;
      };
      writePng(command.output, rt::differencePicture(stack(fa), stack(fb)));
    }
    if (command.json) {
      std::cout << j.dump(2) << "\n";
    } else {
      const OJson& sa = j["original"]["stats"][0];
      const OJson& sb = j["baked"]["stats"][0];
      std::cout << fmt::format("{:<22} {:>10} {:>10}\n", "", "original", "baked");
      for (const char* k : {"drawCalls", "pipelineBinds", "descriptorBinds", "trianglesSubmitted"})
        std::cout << fmt::format("{:<22} {:>10} {:>10}\n", k, sa[k].dump(), sb[k].dump());
      std::cout << fmt::format("{:<22} {:>10} {:>10}\n", "pipelines", sa["pipelines"].size(), sb["pipelines"].size());
      std::cout << fmt::format("mean abs difference {:.3f}, {:.3f} % of pixels beyond {}, PSNR {:.2f} dB: {}\n",
                               d.meanAbsoluteDifference, d.pixelsBeyondTolerance * 100.0, d.tolerance, d.psnr,
                               j["noVisibleChange"].get<bool>() ? "no visible change" : "VISIBLE CHANGE");
    }
    return 0;
  });
}

}  // namespace toonbake
