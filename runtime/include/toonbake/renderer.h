// toonbake runtime: the headless Vulkan toon renderer.
//
// One Renderer holds a device, the uploaded scene (vertex/index streams,
// textures, materials) and the pipelines the scene needs — created only for
// the feature combinations its materials and primitives use. render() draws
// one frame offscreen (colour, depth and normal targets) and reads the colour
// back:
//   pass 1  opaque + alpha-mask geometry and inverted-hull outlines (front faces culled)
//   pass 2  screen-space outline (Sobel on linearised depth and normals), one draw
//   pass 3  alpha-blended geometry, back to front, depth test without writes
// Frustum culling by node/cluster bounds, MSFT_lod/TOONBAKE_lod level selection
// by distance, per-vertex cel from the level's vertexCelDistance on,
// EXT_mesh_gpu_instancing as one instanced draw, skinning on the GPU and morph
// targets at upload, both at the chosen animation time. Stereo is one
// VK_KHR_multiview pass over a 2-layer target: one draw covers both eyes.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "toonbake/baked_scene.h"

namespace toonbake::rt {

// A Vulkan failure or missing device/layer, with the reason.
class RenderError : public std::runtime_error {
 public:
  explicit RenderError(const std::string& message) : std::runtime_error(message) {}
};

struct Camera {
  Vec3 eye{0, 1.6f, 3};
  Vec3 target{0, 1.6f, 0};
  Vec3 up{0, 1, 0};
  float fovYDegrees = 60;
  float nearZ = 0.05f, farZ = 500;
};

// Frames the drawn scene's world bounds from a fixed direction (front, above, right).
Camera defaultCamera(const BakedScene& scene, const std::vector<Mat4d>& world, float aspect);
// N deterministic viewpoints at eye height (bounds' floor + 1.6 m), on an ellipse
// inside the scene bounds, each looking towards the centre at eye height.
std::vector<Camera> cameraPath(const BakedScene& scene, const std::vector<Mat4d>& world, int count);

struct RenderOptions {
  uint32_t width = 256, height = 256;
  bool stereo = false;
  float ipd = 0.064f;  // metres between the eyes
  // Multiview (VK_KHR_multiview) or Instanced: each draw with twice the
  // instances, written to the two layers (one draw for both eyes either way).
  // lavapipe clips multiview triangles wrongly (README "Runtime"); instanced is right there.
  enum class StereoMode { Multiview, Instanced } stereoMode = StereoMode::Multiview;
  bool validation = false;  // Khronos validation layer, messages counted in the stats
  int animation = -1;       // animation index posed at `time` (-1: rest pose)
  float time = 0;
  bool culling = true;
  // Screen outline thresholds on the Sobel magnitudes: depth gradient relative
  // to distance × kernel radius (0.25: a depth jump of ~6 % of the distance;
  // planes down to ~8° grazing stay clean at 256 px), normal gradient (1.2: ~17° creases).
  float depthEdge = 0.25f;
  float normalEdge = 1.2f;
  // GPU-driven frames (docs/runtime.md "GPU-driven path"): the scene's geometry
  // in shared buffers, a compute pass culling every object instance and
  // choosing its LOD per frame, one vkCmdDrawIndexedIndirect per pipeline
  // state. Needs multiDrawIndirect and drawIndirectFirstInstance, and at most
  // GPU_MAX_TEXTURES distinct textures; otherwise the CPU path runs and
  // FrameStats::path says why. Blended draws stay sorted on the CPU.
  bool gpuDriven = false;
};

struct PipelineStatistics {
  uint64_t inputAssemblyPrimitives = 0, vertexShaderInvocations = 0, clippingInvocations = 0,
           fragmentShaderInvocations = 0;
};

struct FrameStats {
  uint32_t drawCalls = 0;  // every vkCmdDraw* of the frame
  uint32_t geometryDraws = 0, hullOutlineDraws = 0, screenOutlineDraws = 0;
  uint32_t pipelineBinds = 0, descriptorBinds = 0;
  uint64_t trianglesSubmitted = 0;  // per draw × instances; one multiview draw counts once
  uint32_t views = 1;
  uint32_t nodesDrawn = 0, nodesCulled = 0;  // CPU path
  // "cpu", "gpu-driven", or "cpu (why the GPU-driven path was refused)".
  std::string path = "cpu";
  // GPU-driven path, counted by the culling pass: object instances tested and
  // drawn, and the indirect draws it turned on (a draw per object × primitive).
  uint32_t objectsTested = 0, objectsDrawn = 0, indirectDrawsOn = 0;
  uint32_t vertexCelDraws = 0;          // geometry draws shaded per vertex
  std::vector<uint32_t> lodLevelDraws;  // draws per LOD level index
  std::vector<std::string> pipelines;   // variants created for this scene
  double cpuMs = 0;                     // culling, sorting and recording the frame
  double gpuMs = 0;                     // timestamp queries around the frame's commands
  PipelineStatistics statistics;        // queried over the frame (multiview on lavapipe: view sum in query 0)
  uint32_t validationMessages = 0;
  std::string device;
  std::string vulkanApi;  // "1.3 core" or "1.1 + extensions" (device version in brackets)
  // Resident GPU memory of the scene (render targets not counted): the one
  // vertex + index buffer (a stream shared by several primitives, e.g. LOD
  // levels, is uploaded once) and every texture with its mip chain.
  uint64_t gpuVertexIndexBytes = 0, gpuTextureBytes = 0;
};

// RGBA8, sRGB-encoded; a stereo frame is `layers` = 2 images stacked (left eye first).
struct RenderedImage {
  uint32_t width = 0, height = 0, layers = 1;
  std::vector<uint8_t> rgba;
};

class Renderer {
 public:
  Renderer(const BakedScene& scene, const RenderOptions& options);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Throws RenderError (std::exception) on a Vulkan failure.
  RenderedImage render(const Camera& camera, FrameStats* stats = nullptr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Layers side by side: a W×H×2 stereo frame becomes one 2W×H image.
RenderedImage sideBySide(const RenderedImage& image);
// PNG bytes (stb_image_write), ready to be written by the caller.
std::vector<uint8_t> encodePng(const RenderedImage& image);
// Decodes a PNG written by encodePng (for golden-image tests). Throws LoadError.
RenderedImage decodePng(const std::vector<uint8_t>& bytes, const std::string& name);

// Image difference: per-channel absolute difference of RGB, over all pixels.
struct ImageDifference {
  double meanAbsoluteDifference = 0;  // 0..255 per channel
  double pixelsBeyondTolerance = 0;   // share (0..1) of pixels whose largest channel difference > tolerance
  uint32_t tolerance = 0;
  double psnr = 0;  // dB; +infinity reported as 999 when identical
  uint64_t pixels = 0;
};
ImageDifference compareImages(const RenderedImage& a, const RenderedImage& b, uint32_t tolerance);
// [a | b | |a − b| × 4] as one picture.
RenderedImage differencePicture(const RenderedImage& a, const RenderedImage& b);

}  // namespace toonbake::rt
