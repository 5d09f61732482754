// `toonbake render` and `toonbake compare`: the command-line side of the
// Vulkan runtime (runtime/). render draws a baked file headless and writes a
// PNG (and stats JSON); compare converts an original in memory the way `bake`
// would (default toon materials, outline normals where a hull outline asks
// for them), renders it beside a baked file from the same cameras and reports
// both stats and the image difference.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

namespace toonbake {

struct RenderFlags {
  unsigned width = 256, height = 256;
  std::string camera;  // "ex,ey,ez,tx,ty,tz"
  int cameraPath = 0;  // N viewpoints
  bool stereo = false;
  float ipd = 0.064f;
  std::string stereoMode = "multiview";  // or "instanced"
  bool validation = false;
  int animation = -1;
  float time = 0;
  int frames = 1, warmup = 0;  // repeat the frame; stats report medians
  std::string path = "auto";   // cpu, gpu-driven, auto (RenderOptions::gpuDriven; compare: the baked side only)
};

struct RenderCommand {
  std::string file, output, statsPath;
  RenderFlags flags;
};

struct CompareCommand {
  std::string original, baked, output;
  bool json = false;
  unsigned tolerance = 8;
  RenderFlags flags;
};

CLI::App* addRenderCommand(CLI::App& app, RenderCommand& command);
CLI::App* addCompareCommand(CLI::App& app, CompareCommand& command);
int runRenderCommand(const RenderCommand& command);
int runCompareCommand(const CompareCommand& command);

}  // namespace toonbake
