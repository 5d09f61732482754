// GPU-driven frames (runtime/src/gpu_driven.cpp, RenderOptions::gpuDriven)
// and the bake made for them (bake --target gpu-driven, bake/gpu_draw_table.h):
// the same images as the CPU path, one indirect draw per pipeline, culling
// and LOD on the GPU that draw what per-object culling on the CPU draws, the
// fallback when the device or scene cannot, and the draw table the bake
// records. Every renderer runs with the Khronos validation layer.
#include <unistd.h>

#include <gtest/gtest.h>

#include "bake/gpu_draw_table.h"
#include "bake/pipeline.h"
#include "fixtures/asset_yard.h"
#include "fixtures/vr_level.h"
#include "scene/inspect.h"
#include "scene/loader.h"
#include "scene/writer.h"
#include "tests/test_util.h"
#include "toonbake/baked_scene.h"
#include "toonbake/renderer.h"

namespace toonbake {
namespace {

namespace fs = std::filesystem;

// The VR level fixture, its default bake (merged) and its bake for GPU-driven
// frames, once per process.
const fs::path& levelDir() {
  static const fs::path dir = [] {
    const fs::path d = test::freshDir("gpu_driven_level_" + std::to_string(getpid()));
    writeAsset(makeVrLevel({1, 1}), d / "level.glb", WriteOptions{});
    bakeFile(d / "level.glb", d / "merged.glb", BakeOptions{});
    BakeOptions gpuDriven;
    gpuDriven.batching.target = BatchingOptions::Target::GpuDriven;
    bakeFile(d / "level.glb", d / "gpu_driven.glb", gpuDriven);
    return d;
  }();
  return dir;
}

rt::RenderOptions options(bool gpuDriven, bool stereo = false) {
  rt::RenderOptions o;
  o.width = o.height = 192;
  o.validation = true;
  o.gpuDriven = gpuDriven;
  o.stereo = stereo;
  // lavapipe clips multiview triangles wrongly (docs/runtime.md), and how
  // depends on the draws: layered instancing is the stereo that is right there.
  o.stereoMode = rt::RenderOptions::StereoMode::Instanced;
  return o;
}

// Both paths over the same views: per view the two images, the two stats.
struct PathPair {
  std::vector<rt::RenderedImage> cpu, gpu;
  std::vector<rt::FrameStats> cpuStats, gpuStats;
};

PathPair renderBoth(const rt::BakedScene& scene, const std::vector<rt::Camera>& cameras, bool stereo = false,
                    bool culling = true) {
  rt::RenderOptions c = options(false, stereo), g = options(true, stereo);
  c.culling = g.culling = culling;
  rt::Renderer cpu(scene, c), gpu(scene, g);
  PathPair out;
  for (const rt::Camera& camera : cameras) {
    rt::FrameStats a, b;
    out.cpu.push_back(cpu.render(camera, &a));
    out.gpu.push_back(gpu.render(camera, &b));
    out.cpuStats.push_back(a);
    out.gpuStats.push_back(b);
  }
  return out;
}

std::vector<rt::Camera> pathAndFar(const rt::BakedScene& scene, int count) {
  const std::vector<rt::Mat4d> world = rt::worldMatrices(scene);
  std::vector<rt::Camera> cameras = rt::cameraPath(scene, world, count);
  cameras.push_back(rt::defaultCamera(scene, world, 1.0f));
  // Far enough for every LOD chain's last level and its per-vertex cel band.
  rt::Camera far = cameras.back();
  for (int k = 0; k < 3; ++k) far.eye[size_t(k)] = far.target[size_t(k)] + 6.0f * (far.eye[size_t(k)] - far.target[size_t(k)]);
  far.farZ = 5000;
  cameras.push_back(far);
  return cameras;
}

// The two paths draw the same pixels: at most `share` of them beyond 8/255.
// (Where not 0: at most a few pixels of 192², where coplanar surfaces meet in
// another draw order, or where a reversed triangle's edge is rasterized by the
// other side of the tie rule.)
constexpr double kFewPixels = 0.0002;
void expectSameImages(const PathPair& p, double share, const std::string& what) {
  for (size_t v = 0; v < p.cpu.size(); ++v) {
    const rt::ImageDifference d = rt::compareImages(p.cpu[v], p.gpu[v], 8);
    EXPECT_LE(d.pixelsBeyondTolerance, share) << what << " view " << v;
    EXPECT_EQ(p.gpuStats[v].path, "gpu-driven") << what;
    EXPECT_EQ(p.cpuStats[v].validationMessages, 0u) << what;
    EXPECT_EQ(p.gpuStats[v].validationMessages, 0u) << what;
  }
}

TEST(GpuDriven, GpuDrivenBakeDrawsOneIndirectDrawPerPipelineAndWhatPerObjectCullingDraws) {
  const rt::BakedScene scene = rt::loadBakedFile(levelDir() / "gpu_driven.glb");
  ASSERT_TRUE(scene.gpuDrawTable.has_value());
  const std::vector<rt::Camera> cameras = pathAndFar(scene, 6);
  for (bool stereo : {false, true}) {
    const PathPair p = renderBoth(scene, cameras, stereo);
    expectSameImages(p, kFewPixels, stereo ? "stereo" : "mono");
    for (size_t v = 0; v < cameras.size(); ++v) {
      const rt::FrameStats& c = p.cpuStats[v];
      const rt::FrameStats& g = p.gpuStats[v];
      SCOPED_TRACE("view " + std::to_string(v) + (stereo ? " stereo" : " mono"));
      // Not batched in the file: the CPU path draws a primitive at a time.
      EXPECT_GT(c.drawCalls, 100u);
      // One indirect draw per pipeline (a blended run is one too), plus the screen outline.
      EXPECT_EQ(g.drawCalls, g.pipelineBinds);
      EXPECT_LE(g.drawCalls, uint32_t(g.pipelines.size()));
      EXPECT_EQ(g.screenOutlineDraws, 1u);
      // Per-object culling and the LOD choice of the CPU path, on the GPU: the same
      // objects and triangles (a node is one object: this bake has no instancing).
      EXPECT_EQ(g.objectsTested, scene.gpuDrawTable->objects);
      EXPECT_EQ(g.objectsDrawn, c.nodesDrawn);
      EXPECT_EQ(g.trianglesSubmitted, c.trianglesSubmitted);
      EXPECT_EQ(g.statistics.inputAssemblyPrimitives, c.statistics.inputAssemblyPrimitives);
      EXPECT_EQ(g.views, stereo ? 2u : 1u);
    }
    // The far view draws coarser levels, some shaded per vertex: the bands are exercised.
    const rt::FrameStats& far = p.cpuStats.back();
    EXPECT_GT(far.vertexCelDraws, 0u);
    ASSERT_GE(far.lodLevelDraws.size(), 2u);
    EXPECT_GT(far.lodLevelDraws[1], 0u);
  }
}

TEST(GpuDriven, MergedBakeDrawsTheSameFrameFromFewerDraws) {
  const rt::BakedScene scene = rt::loadBakedFile(levelDir() / "merged.glb");
  EXPECT_FALSE(scene.gpuDrawTable.has_value());
  const std::vector<rt::Camera> cameras = pathAndFar(scene, 4);
  const PathPair p = renderBoth(scene, cameras);
  expectSameImages(p, kFewPixels, "merged");
  for (size_t v = 0; v < cameras.size(); ++v) {
    EXPECT_LT(p.gpuStats[v].drawCalls, p.cpuStats[v].drawCalls) << v;
    EXPECT_EQ(p.gpuStats[v].drawCalls, p.gpuStats[v].pipelineBinds) << v;
    // Instanced nodes are culled per instance on the GPU, per node on the CPU.
    EXPECT_LE(p.gpuStats[v].trianglesSubmitted, p.cpuStats[v].trianglesSubmitted) << v;
  }
}

TEST(GpuDriven, CullingOffDrawsEveryObjectAtItsLod) {
  const rt::BakedScene scene = rt::loadBakedFile(levelDir() / "gpu_driven.glb");
  const std::vector<rt::Camera> cameras = pathAndFar(scene, 2);
  const PathPair p = renderBoth(scene, cameras, false, false);
  expectSameImages(p, 0.0, "no culling");
  for (size_t v = 0; v < cameras.size(); ++v) {
    EXPECT_EQ(p.gpuStats[v].objectsDrawn, p.gpuStats[v].objectsTested) << v;
    EXPECT_EQ(p.gpuStats[v].trianglesSubmitted, p.cpuStats[v].trianglesSubmitted) << v;
  }
}

TEST(GpuDriven, MirroredLevelKeepsItsWinding) {
  rt::BakedScene scene = rt::loadBakedFile(levelDir() / "gpu_driven.glb");
  // Every root mirrored in x: the GPU path reverses the triangles it draws
  // instead of flipping the front face per draw.
  for (int r : scene.roots) scene.nodes[size_t(r)].scale[0] *= -1;
  const std::vector<rt::Camera> cameras = pathAndFar(scene, 2);
  const PathPair p = renderBoth(scene, cameras);
  expectSameImages(p, kFewPixels, "mirrored");
}

TEST(GpuDriven, LevelFarFromTheOriginKeepsItsPrecision) {
  const fs::path dir = test::freshDir("gpu_driven_far_" + std::to_string(getpid()));
  writeAsset(makeVrLevel({1, 1, {1e5, 0, -1e5}}), dir / "far.glb", WriteOptions{});
  BakeOptions o;
  o.batching.target = BatchingOptions::Target::GpuDriven;
  bakeFile(dir / "far.glb", dir / "far_gd.glb", o);
  const rt::BakedScene scene = rt::loadBakedFile(dir / "far_gd.glb");
  const PathPair p = renderBoth(scene, pathAndFar(scene, 3));
  expectSameImages(p, kFewPixels, "1e5 m");
}

TEST(GpuDriven, SkinnedMToonCharacterWithHullOutlines) {
  const fs::path src = test::assetsDir() / "godot-vrm/vrm_samples/Godette_vrm_v4.vrm";
  if (!fs::exists(src)) GTEST_SKIP() << "needs " << src;
  const fs::path dir = test::freshDir("gpu_driven_godette_" + std::to_string(getpid()));
  BakeOptions o;
  o.batching.target = BatchingOptions::Target::GpuDriven;
  bakeFile(src, dir / "godette.glb", o);
  const rt::BakedScene scene = rt::loadBakedFile(dir / "godette.glb");
  rt::Camera camera;
  camera.eye = {0, 0.8f, -2.5f};
  camera.target = {0, 0.7f, 0};
  const PathPair p = renderBoth(scene, {camera});
  expectSameImages(p, 0.0, "Godette");
  EXPECT_EQ(p.cpuStats[0].hullOutlineDraws, 2u);
  EXPECT_EQ(p.gpuStats[0].hullOutlineDraws, 1u);  // both hulls in one indirect draw
  EXPECT_EQ(p.gpuStats[0].drawCalls, p.gpuStats[0].pipelineBinds);
}

TEST(GpuDriven, PartlyAnimatedYardPosedMidAnimation) {
  const fs::path a = test::assetsDir();
  AssetYardOptions yard;
  yard.assets = {a / "bevy/assets/models/terrain/Mountains.gltf",
                 a / "google-draco/testdata/CesiumMilkTruck/glTF/CesiumMilkTruck.gltf",
                 a / "google-draco/testdata/Fox/glTF/Fox.gltf", a / "bevy/assets/models/PalmTree/PalmTree.gltf"};
  yard.copies = 3;
  for (const fs::path& p : yard.assets)
    if (!fs::exists(p)) GTEST_SKIP() << "needs " << p;
  const fs::path dir = test::freshDir("gpu_driven_yard_" + std::to_string(getpid()));
  writeAsset(makeAssetYard(yard), dir / "yard.glb", WriteOptions{});
  BakeOptions o;
  o.batching.target = BatchingOptions::Target::GpuDriven;
  bakeFile(dir / "yard.glb", dir / "yard_gd.glb", o);
  const rt::BakedScene scene = rt::loadBakedFile(dir / "yard_gd.glb");
  ASSERT_GE(scene.animations.size(), 2u);
  const std::vector<rt::Camera> cameras = pathAndFar(scene, 3);
  for (float time : {0.0f, 0.7f}) {
    rt::RenderOptions c = options(false), g = options(true);
    c.animation = g.animation = 0;  // the first truck's wheels
    c.time = g.time = time;
    rt::Renderer cpu(scene, c), gpu(scene, g);
    for (size_t v = 0; v < cameras.size(); ++v) {
      rt::FrameStats cs, gs;
      const rt::RenderedImage ci = cpu.render(cameras[v], &cs), gi = gpu.render(cameras[v], &gs);
      EXPECT_LE(rt::compareImages(ci, gi, 8).pixelsBeyondTolerance, kFewPixels) << "view " << v << " t " << time;
      EXPECT_EQ(gs.trianglesSubmitted, cs.trianglesSubmitted) << v;
      EXPECT_EQ(gs.drawCalls, gs.pipelineBinds) << v;
      EXPECT_LT(gs.drawCalls, cs.drawCalls) << v;
      EXPECT_EQ(gs.validationMessages, 0u);
    }
  }
}

TEST(GpuDriven, TooManyTexturesRunTheCpuPathAndSaySo) {
  rt::BakedScene scene = rt::loadBakedFile(levelDir() / "gpu_driven.glb");
  ASSERT_FALSE(scene.textures.empty());
  ASSERT_FALSE(scene.materials.empty());
  // 30 samplers, each giving the first image a distinct (image, sampler) pair,
  // each sampled by a material of its own: more than one array holds.
  for (int k = 0; k < 30; ++k) {
    scene.samplers.push_back(rt::Sampler{});
    rt::Texture t = scene.textures[0];
    t.sampler = int(scene.samplers.size()) - 1;
    scene.textures.push_back(t);
    rt::ToonMaterial m = scene.materials[0];
    m.baseColorTexture.texture = int(scene.textures.size()) - 1;
    scene.materials.push_back(m);
  }
  rt::Renderer renderer(scene, options(true));
  rt::FrameStats stats;
  renderer.render(rt::defaultCamera(scene, rt::worldMatrices(scene), 1.0f), &stats);
  EXPECT_EQ(stats.path, "cpu (34 distinct textures, more than the 24 one array holds)");
  EXPECT_EQ(stats.validationMessages, 0u);
}

TEST(GpuDriven, DeviceWithoutMultiDrawIndirectRunsTheCpuPathAndSaysSo) {
  const rt::BakedScene scene = rt::loadBakedFile(levelDir() / "gpu_driven.glb");
  setenv("TOONBAKE_VULKAN_NO_MULTI_DRAW_INDIRECT", "1", 1);
  rt::Renderer renderer(scene, options(true));
  unsetenv("TOONBAKE_VULKAN_NO_MULTI_DRAW_INDIRECT");
  rt::FrameStats stats;
  const rt::Camera camera = rt::defaultCamera(scene, rt::worldMatrices(scene), 1.0f);
  const rt::RenderedImage image = renderer.render(camera, &stats);
  EXPECT_EQ(stats.path, "cpu (the device lacks multiDrawIndirect or drawIndirectFirstInstance)");
  EXPECT_EQ(stats.drawCalls, 376u);  // a draw per primitive, as the original
  EXPECT_EQ(stats.validationMessages, 0u);
  rt::Renderer cpu(scene, options(false));
  EXPECT_EQ(cpu.render(camera, nullptr).rgba, image.rgba);
}

TEST(GpuDrawTable, GpuDrivenBakeKeepsTheSceneAndRecordsWhatTheRuntimeBinds) {
  const Scene original = loadAsset(levelDir() / "level.glb");
  const Scene baked = loadAsset(levelDir() / "gpu_driven.glb");
  const InspectFigures before = inspectScene(original), after = inspectScene(baked);
  // Nothing merged, instanced or copied: the original's draws and triangles.
  EXPECT_EQ(after.drawCalls, before.drawCalls);
  EXPECT_EQ(after.triangles, before.triangles);
  EXPECT_LE(fs::file_size(levelDir() / "gpu_driven.glb"), fs::file_size(levelDir() / "level.glb"));
  ASSERT_TRUE(baked.extensions.contains(kGpuDrivenExtension));
  const Json& table = baked.extensions[kGpuDrivenExtension];
  EXPECT_EQ(table["objects"], 241);
  EXPECT_EQ(table["textures"], 4);
  ASSERT_EQ(table["materialGroups"].size(), 4u);
  size_t primitives = 0, triangles = 0;
  for (const Json& g : table["materialGroups"]) {
    primitives += g["primitives"].get<size_t>();
    triangles += g["triangles"].get<size_t>();
  }
  EXPECT_EQ(primitives, before.drawCalls);
  EXPECT_EQ(triangles, before.triangles);
  EXPECT_EQ(table["materialGroups"][3]["alphaMode"], "BLEND");
  EXPECT_EQ(table["materialGroups"][2]["doubleSided"], true);
  // Baking the bake again replaces the table; a merged re-bake drops it.
  Scene again = baked;
  bakeScene(again, BakeOptions{});
  EXPECT_FALSE(again.extensions.contains(kGpuDrivenExtension));
  EXPECT_EQ(std::count(again.extensionsUsed.begin(), again.extensionsUsed.end(), kGpuDrivenExtension), 0);
}

}  // namespace
}  // namespace toonbake
