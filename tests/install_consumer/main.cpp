// Loads a baked file through the installed library and renders one frame.
#include <cstdio>

#include <toonbake/baked_scene.h>
#include <toonbake/renderer.h>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  try {
    const toonbake::rt::BakedScene scene = toonbake::rt::loadBakedFile(argv[1]);
    toonbake::rt::RenderOptions options;
    options.width = options.height = 32;
    toonbake::rt::Renderer renderer(scene, options);
    toonbake::rt::FrameStats stats;
    renderer.render(toonbake::rt::defaultCamera(scene, toonbake::rt::worldMatrices(scene), 1.0f), &stats);
    std::printf("meshes %zu drawCalls %u\n", scene.meshes.size(), stats.drawCalls);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
  return 0;
}
