// The Vulkan runtime (runtime/): the loader's validation of hostile files, the
// renderer's counters against inspect's static figures, culling, LOD and
// vertex cel selection, stereo, hull and screen outlines, and golden images.
// Every renderer here runs with the Khronos validation layer and must report
// zero messages. Golden images: tests/golden/README.md says how to regenerate.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <set>

#include <gtest/gtest.h>
#include <unistd.h>

#include "bake/pipeline.h"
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

// --- hand-made hostile documents --------------------------------------------

// One triangle: POSITION (3 × VEC3 float, 36 bytes) and 16-bit indices (6 bytes + 2 padding).
std::vector<uint8_t> triangleBin(uint16_t lastIndex = 2) {
  std::vector<uint8_t> bin(44, 0);
  const float p[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  std::memcpy(bin.data(), p, 36);
  const uint16_t idx[3] = {0, 1, lastIndex};
  std::memcpy(bin.data() + 36, idx, 6);
  return bin;
}

std::string triangleJson(const std::string& bufferLength = "44", const std::string& view0Length = "36",
                         const std::string& positionCount = "3", const std::string& nodeExtra = "") {
  return R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":)" + bufferLength +
         R"(}],"bufferViews":[{"buffer":0,"byteLength":)" + view0Length +
         R"(},{"buffer":0,"byteOffset":36,"byteLength":6}],"accessors":[{"bufferView":0,"componentType":5126,"count":)" +
         positionCount + R"(,"type":"VEC3"},{"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}],)" +
         R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],"nodes":[{"mesh":0)" + nodeExtra +
         R"(}],"scenes":[{"nodes":[0]}],"scene":0})";
}

std::string loadError(const fs::path& path) {
  try {
    rt::loadBakedFile(path);
  } catch (const rt::LoadError& e) {
    return e.what();
  }
  return "(loaded)";
}

fs::path writeGlb(const std::string& name, const std::string& json, const std::vector<uint8_t>& bin) {
  const fs::path dir = test::freshDir("runtime_hostile_" + name);
  const fs::path path = dir / (name + ".glb");
  test::writeBytes(path, test::makeGlb(json, bin));
  return path;
}

TEST(RuntimeLoader, ReadsTheHandMadeTriangle) {
  const rt::BakedScene s = rt::loadBakedFile(writeGlb("tri", triangleJson(), triangleBin()));
  ASSERT_EQ(s.meshes.size(), 1u);
  const rt::Primitive& p = s.meshes[0].primitives[0];
  EXPECT_EQ(p.vertexCount, 3u);
  EXPECT_EQ(p.indices.count, 3u);
  EXPECT_EQ(p.indices.bytesPerIndex, 2u);
  EXPECT_EQ(p.indices.at(2), 2u);
  EXPECT_EQ(p.position.at(1, 0), 1.0f);
  // Tight float data is handed out in place: the stream points into the GLB's BIN chunk.
  EXPECT_EQ(p.position.bytes, s.buffers[0].data());
  EXPECT_EQ(p.indices.bytes, s.buffers[0].data() + 36);
  EXPECT_TRUE(s.converted.empty());
  EXPECT_EQ(p.boundsMax, (rt::Vec3{1, 1, 0}));
}

TEST(RuntimeLoader, RefusesABufferViewOutsideItsBuffer) {
  EXPECT_EQ(loadError(writeGlb("view", triangleJson("44", "4000"), triangleBin())),
            "view.glb: /bufferViews/0: range [0, 4000) lies outside buffer 0 (44 bytes)");
}

TEST(RuntimeLoader, RefusesABufferLongerThanTheBinChunk) {
  EXPECT_EQ(loadError(writeGlb("buffer", triangleJson("4400"), triangleBin())),
            "buffer.glb: /buffers/0/byteLength: claims 4400 bytes, only 44 are there");
}

TEST(RuntimeLoader, RefusesAnAccessorReadingPastItsView) {
  EXPECT_EQ(
      loadError(writeGlb("accessor", triangleJson("44", "36", "30"), triangleBin())),
      "accessor.glb: /accessors/0: 30 elements of 12 bytes from offset 0 read past the end of bufferView 0 (36 bytes)");
}

TEST(RuntimeLoader, RefusesAnIndexBeyondTheVertices) {
  EXPECT_EQ(loadError(writeGlb("index", triangleJson(), triangleBin(7))),
            "index.glb: /accessors/1: index 7 at element 2 >= vertex count 3");
}

// EXT_meshopt_compression fallback buffers are zero-filled before decoding:
// together they may claim at most 64 bytes per stored byte (+1 MiB), so a
// small file listing many of them is refused before the memory is taken.
TEST(RuntimeLoader, RefusesFallbackBuffersClaimingMoreThanTheFileCanDecodeTo) {
  std::string buffers;
  for (int i = 0; i < 64; ++i) buffers += R"(,{"byteLength":1000000,"extensions":{"EXT_meshopt_compression":{"fallback":true}}})";
  std::string json = triangleJson();
  json.replace(json.find(R"(}],"bufferViews")"), 2, "}" + buffers + "]");
  const std::string error = loadError(writeGlb("fallback_total", json, triangleBin()));
  EXPECT_NE(error.find("fallback buffers of "), std::string::npos) << error;
  EXPECT_NE(error.find("/buffers/"), std::string::npos) << error;
}

TEST(RuntimeLoader, RefusesNonFiniteTransformsAndCycles) {
  EXPECT_EQ(loadError(writeGlb("inf", triangleJson("44", "36", "3", R"(,"translation":[1e39,0,0])"), triangleBin())),
            "inf.glb: /nodes/0/translation/0: number is not finite as a 32-bit float");
  EXPECT_EQ(loadError(writeGlb("cycle", triangleJson("44", "36", "3", R"(,"children":[0])"), triangleBin())),
            "cycle.glb: /nodes/0/children: node 0 has more than one parent or is its own child");
  std::string deep(100000, '[');
  EXPECT_EQ(loadError(writeGlb("deep", deep, {})), "deep.glb: JSON nested deeper than 64 levels");
}

TEST(RuntimeLoader, EveryTruncationOfABakedFileIsOneErrorNeverACrash) {
  const fs::path dir = test::freshDir("runtime_truncated");
  writeAsset(makeVrLevel({1, 1}), dir / "level.glb", WriteOptions{});
  const std::vector<uint8_t> full = test::readBytes(dir / "level.glb");
  int refused = 0;
  for (size_t cut :
       {size_t(0), size_t(3), size_t(11), size_t(19), size_t(100), full.size() / 3, full.size() / 2, full.size() - 1}) {
    std::vector<uint8_t> part(full.begin(), full.begin() + std::ptrdiff_t(cut));
    test::writeBytes(dir / "cut.glb", part);
    const std::string e = loadError(dir / "cut.glb");
    EXPECT_EQ(e.rfind("cut.glb: ", 0), 0u) << cut << ": " << e;
    refused += e != "(loaded)";
  }
  EXPECT_EQ(refused, 8);
}

// An original's images may be files beside it (so `toonbake render` and
// `compare` take an unbaked .gltf): read with the buffers' path rules, and
// nothing outside the asset's directory.
TEST(RuntimeLoader, ImagesMayBeFilesInsideTheAssetsDirectoryOnly) {
  const fs::path assets = test::assetsDir();
  if (assets.empty()) GTEST_SKIP() << "../shared/assets is absent";
  const rt::BakedScene helmet = rt::loadBakedFile(assets / "bevy/assets/models/FlightHelmet/FlightHelmet.gltf");
  ASSERT_EQ(helmet.images.size(), 15u);
  size_t full = 0;  // 14 images of 512 x 512; the leather normal map is 32 x 32
  for (const rt::Image& image : helmet.images) {
    EXPECT_EQ(image.rgba.size(), size_t(image.width) * image.height * 4);
    full += image.width == 512 && image.height == 512;
  }
  EXPECT_EQ(full, 14u);
  const fs::path dir = test::freshDir("runtime_image_uri");
  const std::vector<uint8_t> png = test::readBytes(assets / "bevy/assets/models/FlightHelmet/FlightHelmet_Materials_RubberWoodMat_BaseColor.png");
  test::writeBytes(dir / "inside.png", png);
  test::writeBytes(dir.parent_path() / "outside.png", png);
  auto withImage = [&](const std::string& name, const std::string& uri) {
    std::string json = triangleJson();
    json.replace(json.find(R"({"byteLength":44})"), 17, R"({"byteLength":44,"uri":"0.bin"})");
    json.insert(json.size() - 1, R"(,"images":[{"uri":")" + uri + R"("}])");
    const fs::path path = dir / (name + ".gltf");
    test::writeBytes(path, std::vector<uint8_t>(json.begin(), json.end()));
    test::writeBytes(dir / "0.bin", triangleBin());
    return path;
  };
  const rt::BakedScene inside = rt::loadBakedFile(withImage("inside", "inside.png"));
  ASSERT_EQ(inside.images.size(), 1u);
  EXPECT_EQ(inside.images[0].width, 512u);
  EXPECT_EQ(loadError(withImage("up", "../outside.png")),
            "up.gltf: /images/0/uri: URI must be a plain relative file name inside the asset's directory");
  EXPECT_EQ(loadError(withImage("data", "data:image/png;base64,AAAA")),
            "data.gltf: /images/0/uri: data: URIs are not read by the runtime (bake the file first)");
  EXPECT_EQ(loadError(withImage("missing", "absent.png")).rfind("missing.gltf: /images/0/uri: cannot open ", 0), 0u);
}

// Every document under ../shared/assets (the Khronos validator suite's broken
// files included) either loads or is refused with one LoadError naming it; and
// the runtime accepts a document the full bake loader refuses only where the
// fault is in something the runtime never reads (listed, with what it is).
const std::set<std::string> kRuntimeIgnores = {
    "invalid_elements_float.gltf",  // a NaN in an accessor nothing drawn reads
    "empty_objects.gltf",           // a camera without type: cameras are not read
    "empty_object.gltf",            // a node's KHR_lights_punctual without light: ignored
    "unresolved_emissive.gltf",   // PBR emissiveTexture: a material without the toon extension uses emissiveFactor only
    "unresolved_mr.gltf",         // metallicRoughnessTexture: not used by toon shading
    "unresolved_normal.gltf",     // normalTexture: not used by toon shading
    "unresolved_occlusion.gltf",  // PBR occlusionTexture: the toon material has its own slot
    "unresolved_camera.gltf",     // node.camera: not read
    "extensions_non_objects.gltf",          // unknown root extensions: not read
    "unresolved_skeleton.gltf",             // skin.skeleton: the joints' world matrices are used directly
    "unresolved_source.gltf",               // EXT_texture_webp: WebP is not decoded by the runtime
    "empty_light_object.gltf",              // only directional lights are read; this one has no type
    "spot_invalid_angles.gltf",             // spot lights are not read
    "spot_light_without_spot_object.gltf",  // spot lights are not read
    "badNumber.gltf",  // normalTexture without index: not used by toon shading (its images are files, read since 2026-12-18)
    "badString.gltf",  // a scene's name that is no string: names are not read
};
TEST(RuntimeLoader, EveryThirdPartyDocumentLoadsOrIsOneErrorAndNeverLaxerThanTheBakeLoader) {
  const fs::path assets = test::assetsDir();
  if (assets.empty()) GTEST_SKIP() << "../shared/assets is absent";
  int loaded = 0, refused = 0;
  std::vector<std::string> laxer, badMessages;
  for (const fs::path& doc : test::findAssets(assets)) {
    bool runtimeLoads = false;
    try {
      rt::loadBakedFile(doc);
      runtimeLoads = true;
      ++loaded;
    } catch (const rt::LoadError& e) {
      ++refused;
      if (std::string(e.what()).rfind(doc.filename().string() + ": ", 0) != 0) badMessages.push_back(e.what());
    }
    if (!runtimeLoads) continue;
    try {
      loadAsset(doc);
    } catch (const std::exception& e) {
      laxer.push_back(doc.filename().string());
    }
  }
  EXPECT_GT(loaded, 100);
  EXPECT_GT(refused, 100);
  EXPECT_EQ(std::set<std::string>(laxer.begin(), laxer.end()), kRuntimeIgnores);
  EXPECT_EQ(laxer.size(), 16u);
  EXPECT_EQ(badMessages, std::vector<std::string>{});
  std::printf("runtime loader: %d documents load, %d are refused\n", loaded, refused);
}

// --- the renderer -------------------------------------------------------------

// The VR level fixture baked with the default passes (batching and cel LOD
// included), batched without LOD chains, and with neither (toon materials and
// outline normals only), once per run.
const fs::path& levelDir() {
  static const fs::path dir = [] {
    // One directory per process: ctest runs each test in its own process, in parallel.
    const fs::path d = test::freshDir("runtime_level_" + std::to_string(getpid()));
    writeAsset(makeVrLevel({1, 1}), d / "level.glb", WriteOptions{});
    bakeFile(d / "level.glb", d / "level_baked.glb", BakeOptions{});
    BakeOptions noLod;
    noLod.celLod.enabled = false;
    bakeFile(d / "level.glb", d / "level_batched_nolod.glb", noLod);
    BakeOptions unbatched = noLod;
    unbatched.batching.enabled = false;
    bakeFile(d / "level.glb", d / "level_unbatched.glb", unbatched);
    return d;
  }();
  return dir;
}
fs::path bakedLevel() { return levelDir() / "level_baked.glb"; }
fs::path batchedNoLodLevel() { return levelDir() / "level_batched_nolod.glb"; }
fs::path unbatchedLevel() { return levelDir() / "level_unbatched.glb"; }

rt::RenderOptions validated(uint32_t w = 256, uint32_t h = 256) {
  rt::RenderOptions o;
  o.width = w;
  o.height = h;
  o.validation = true;
  return o;
}

fs::path goldenDir() { return fs::path(TOONBAKE_SOURCE_DIR) / "tests" / "golden"; }

// Within tolerance of tests/golden/NAME.png: mean absolute difference <= 1.0 and
// at most 0.5 % of pixels with a channel off by more than 16. With
// TOONBAKE_UPDATE_GOLDEN=1 the golden is (re)written instead.
void expectGolden(const rt::RenderedImage& image, const std::string& name) {
  const rt::RenderedImage flat = image.layers > 1 ? rt::sideBySide(image) : image;
  const fs::path path = goldenDir() / (name + ".png");
  if (std::getenv("TOONBAKE_UPDATE_GOLDEN")) {
    test::writeBytes(path, rt::encodePng(flat));
    GTEST_SKIP() << "wrote " << path;
  }
  ASSERT_TRUE(fs::exists(path)) << path << " missing (TOONBAKE_UPDATE_GOLDEN=1 writes it)";
  const rt::RenderedImage golden = rt::decodePng(test::readBytes(path), path.string());
  ASSERT_EQ(golden.width, flat.width);
  ASSERT_EQ(golden.height, flat.height);
  const rt::ImageDifference d = rt::compareImages(flat, golden, 16);
  EXPECT_LE(d.meanAbsoluteDifference, 1.0) << name;
  EXPECT_LE(d.pixelsBeyondTolerance, 0.005) << name;
  if (d.pixelsBeyondTolerance > 0.005)
    test::writeBytes(fs::path(TOONBAKE_TEST_OUT) / (name + ".actual.png"), rt::encodePng(flat));
}

TEST(RuntimeRender, WholeLevelDrawsInspectsStaticFigure) {
  const rt::BakedScene scene = rt::loadBakedFile(unbatchedLevel());
  const InspectFigures figures = inspectScene(loadAsset(unbatchedLevel()));
  ASSERT_EQ(figures.drawCalls, 375u);
  rt::Renderer renderer(scene, validated());
  const rt::Camera camera = rt::defaultCamera(scene, rt::worldMatrices(scene), 1.0f);
  rt::FrameStats stats;
  const rt::RenderedImage image = renderer.render(camera, &stats);
  EXPECT_EQ(stats.nodesCulled, 0u);  // the default camera frames everything
  EXPECT_EQ(stats.geometryDraws, figures.drawCalls);
  EXPECT_EQ(stats.screenOutlineDraws, 1u);  // the fixture's PBR materials get screen outlines
  EXPECT_EQ(stats.hullOutlineDraws, 0u);
  EXPECT_EQ(stats.drawCalls, 376u);
  EXPECT_EQ(stats.trianglesSubmitted, figures.triangles + 1);  // + the full-screen triangle
  // Our counter against the GPU's own: every submitted triangle was assembled once.
  EXPECT_EQ(stats.statistics.inputAssemblyPrimitives, stats.trianglesSubmitted);
  EXPECT_EQ(stats.pipelines, (std::vector<std::string>{"toon:opaque", "toon:opaque+skinned", "toon:opaque+textured",
                                                       "toon:blend", "screenOutline"}));
  EXPECT_EQ(stats.pipelineBinds, 5u);
  EXPECT_EQ(stats.views, 1u);
  EXPECT_GT(stats.gpuMs, 0.0);
  EXPECT_EQ(stats.validationMessages, 0u);
  // The same frame again: the same bytes.
  EXPECT_EQ(renderer.render(camera, nullptr).rgba, image.rgba);
  expectGolden(image, "runtime_level_screen_outline");
}

// The two layers of a stereo frame as two images.
std::pair<rt::RenderedImage, rt::RenderedImage> eyes(const rt::RenderedImage& image) {
  rt::RenderedImage left = image, right = image;
  left.layers = right.layers = 1;
  const size_t half = image.rgba.size() / 2;
  left.rgba.resize(half);
  right.rgba.assign(image.rgba.begin() + std::ptrdiff_t(half), image.rgba.end());
  return {left, right};
}

// From the default camera nothing is clipped: lavapipe (Mesa 22.3) puts the
// clipped pieces of the second view's triangles into layer 0 (README
// "Runtime"), so views from inside the level are not golden material there.
TEST(RuntimeRender, StereoIsOneMultiviewDrawPerPrimitiveForBothEyes) {
  const rt::BakedScene scene = rt::loadBakedFile(unbatchedLevel());
  const rt::Camera camera = rt::defaultCamera(scene, rt::worldMatrices(scene), 1.0f);
  rt::RenderOptions o = validated(192, 192);
  o.stereo = true;
  rt::FrameStats mono;
  rt::Renderer(scene, validated(192, 192)).render(camera, &mono);
  rt::Renderer renderer(scene, o);
  rt::FrameStats stats;
  const rt::RenderedImage image = renderer.render(camera, &stats);
  ASSERT_EQ(image.layers, 2u);
  EXPECT_EQ(stats.views, 2u);
  EXPECT_EQ(stats.drawCalls, mono.drawCalls);  // one draw covers both eyes
  EXPECT_EQ(stats.drawCalls, 376u);
  EXPECT_EQ(stats.trianglesSubmitted, mono.trianglesSubmitted);
  // lavapipe's pipeline statistics count both views.
  EXPECT_EQ(stats.statistics.inputAssemblyPrimitives, 2 * stats.trianglesSubmitted);
  // The eyes see different pictures (64 mm apart), but not very different ones.
  const auto [left, right] = eyes(image);
  const rt::ImageDifference d = rt::compareImages(left, right, 16);
  EXPECT_GT(d.pixelsBeyondTolerance, 0.01);
  EXPECT_LT(d.pixelsBeyondTolerance, 0.2);
  EXPECT_EQ(stats.validationMessages, 0u);
  expectGolden(image, "runtime_level_stereo");

  // With no distance between the eyes both layers are the same picture, the mono one.
  o.ipd = 0;
  const rt::RenderedImage same = rt::Renderer(scene, o).render(camera, nullptr);
  const auto [l0, r0] = eyes(same);
  EXPECT_EQ(l0.rgba, r0.rgba);
  EXPECT_EQ(l0.rgba, rt::Renderer(scene, validated(192, 192)).render(camera, nullptr).rgba);
}

// The batched level: merged clusters and instanced nodes, each cluster one
// draw; with the whole level in view the renderer draws inspect's figure.
// With LOD chains (the default bake) the same draws submit fewer triangles:
// from the default camera's distance coarser levels are chosen.
TEST(RuntimeRender, BatchedLevelDrawsInspectsStaticFigure) {
  const rt::BakedScene scene = rt::loadBakedFile(batchedNoLodLevel());
  const InspectFigures figures = inspectScene(loadAsset(batchedNoLodLevel()));
  EXPECT_LT(figures.drawCalls, 375u);
  rt::Renderer renderer(scene, validated());
  rt::FrameStats stats;
  renderer.render(rt::defaultCamera(scene, rt::worldMatrices(scene), 1.0f), &stats);
  EXPECT_EQ(stats.nodesCulled, 0u);
  EXPECT_EQ(stats.geometryDraws, figures.drawCalls);
  EXPECT_EQ(stats.trianglesSubmitted, figures.triangles + 1);
  EXPECT_EQ(stats.statistics.inputAssemblyPrimitives, stats.trianglesSubmitted);
  EXPECT_EQ(stats.validationMessages, 0u);

  const rt::BakedScene withLod = rt::loadBakedFile(bakedLevel());
  const InspectFigures lodFigures = inspectScene(loadAsset(bakedLevel()));
  EXPECT_EQ(lodFigures.drawCalls, figures.drawCalls);
  rt::FrameStats lodStats;
  rt::Renderer(withLod, validated()).render(rt::defaultCamera(withLod, rt::worldMatrices(withLod), 1.0f), &lodStats);
  EXPECT_EQ(lodStats.geometryDraws, figures.drawCalls);
  EXPECT_LT(lodStats.trianglesSubmitted, stats.trianglesSubmitted);
  EXPECT_EQ(lodStats.statistics.inputAssemblyPrimitives, lodStats.trianglesSubmitted);
  EXPECT_EQ(lodStats.validationMessages, 0u);
}

// Quantized streams stay quantized on the GPU: where every stream of a
// binding stores the same normalized type, the vertex fetch reads the file's
// integers (R16G16B16A16_SNORM positions, R8G8B8A8_SNORM normals, ...), not a
// float copy. Same frame as the float bake of the same level, far less memory.
TEST(RuntimeRender, QuantizedStreamsAreReadNativelyFromLessGpuMemory) {
  BakeOptions floats;
  floats.quantize.enabled = false;
  const fs::path floatPath = levelDir() / ("level_float_" + std::to_string(getpid()) + ".glb");
  bakeFile(levelDir() / "level.glb", floatPath, floats);
  const rt::BakedScene quantized = rt::loadBakedFile(bakedLevel());
  const rt::BakedScene asFloat = rt::loadBakedFile(floatPath);
  rt::FrameStats q, f;
  const rt::RenderedImage iq =
      rt::Renderer(quantized, validated()).render(rt::defaultCamera(quantized, rt::worldMatrices(quantized), 1.0f), &q);
  const rt::RenderedImage fl =
      rt::Renderer(asFloat, validated()).render(rt::defaultCamera(asFloat, rt::worldMatrices(asFloat), 1.0f), &f);
  EXPECT_EQ(q.validationMessages, 0u);
  EXPECT_EQ(q.geometryDraws, f.geometryDraws);
  // 3.28 MB against 4.17 MB for the fixture (`render --stats`, 2026-12-22;
  // 3.50 against 5.07 while families' rims were a per-vertex VEC4 _TOON_RIM,
  // 16 bytes as float and 4 quantized; 3.75 against 7.16 while their colours
  // were float COLOR_0); positions of the skinned and animated meshes stay
  // float, so the position binding does too.
  EXPECT_LT(double(q.gpuVertexIndexBytes), 0.80 * double(f.gpuVertexIndexBytes));
  const rt::ImageDifference d = rt::compareImages(iq, fl, 8);
  EXPECT_LE(d.pixelsBeyondTolerance, 0.005);
}

// Material families keep their members' rims in the lower half of the
// palette (rim.paletteTexture, read through the base colour slot at
// TEXCOORD_0 + rim.paletteOffset); a rim texture that is not the base colour
// texture is one clear error, not a silently wrong rim.
TEST(RuntimeLoader, FamilyRimsComeFromThePaletteAndNoOtherRimTexture) {
  const rt::BakedScene baked = rt::loadBakedFile(bakedLevel());
  size_t fromPalette = 0, family = 0;
  for (size_t i = 0; i < baked.materials.size(); ++i) {
    const rt::ToonMaterial& m = baked.materials[i];
    if (!m.rimFromTexture) continue;
    ++fromPalette;
    family = i;
    EXPECT_FALSE(m.rimFromVertex);
    EXPECT_EQ(m.rimTextureOffset, (std::array<float, 2>{0, 0.5f}));
    EXPECT_GE(m.baseColorTexture.texture, 0);
    // The fixture's family: its largest rim colour x strength and power, at
    // most the PBR rule's 0.5 (strength 0.25 (1 - roughness) + 0.25 metallic)
    // and 8 (power 8 - 6 roughness).
    EXPECT_GT(m.rimTextureScale[0], 0.0f);
    EXPECT_LE(m.rimTextureScale[0], 0.5f);
    EXPECT_GT(m.rimTextureScale[3], 2.0f);
    EXPECT_LE(m.rimTextureScale[3], 8.0f);
  }
  EXPECT_EQ(fromPalette, 1u);  // the one family of the level

  const std::vector<uint8_t> glb = test::readBytes(bakedLevel());
  uint32_t jsonLength = 0;
  std::memcpy(&jsonLength, glb.data() + 12, 4);
  Json doc = Json::parse(glb.begin() + 20, glb.begin() + 20 + jsonLength);
  const std::vector<uint8_t> bin(glb.begin() + 20 + jsonLength + 8, glb.end());
  Json& rim = doc["materials"][family]["extensions"]["TOONBAKE_materials_toon"]["rim"];
  const int palette = rim["paletteTexture"]["index"].get<int>();
  rim["paletteTexture"]["index"] = palette == 0 ? 1 : 0;
  EXPECT_EQ(loadError(writeGlb("rim_texture", doc.dump(), bin)),
            "rim_texture.glb: /materials/" + std::to_string(family) +
                "/extensions/TOONBAKE_materials_toon/rim/paletteTexture: the runtime reads a rim texture only when it "
                "is the untransformed baseColorTexture");
  // Without its offset the palette's colours would be read as rims.
  rim["paletteTexture"]["index"] = palette;
  rim.erase("paletteOffset");
  EXPECT_EQ(loadError(writeGlb("rim_offset", doc.dump(), bin)),
            "rim_offset.glb: /materials/" + std::to_string(family) +
                "/extensions/TOONBAKE_materials_toon/rim: paletteTexture needs paletteOffset");
}

// KHR_texture_transform: the default bake puts every tiling material on a
// 16-bit grid; the runtime samples through the transforms (applied per
// vertex) and draws what the float bake draws.
TEST(RuntimeRender, TextureTransformsOfQuantizedUvsDrawTheFloatFrame) {
  BakeOptions transformed;
  const fs::path path = levelDir() / ("level_uvgrid_" + std::to_string(getpid()) + ".glb");
  bakeFile(levelDir() / "level.glb", path, transformed);
  BakeOptions floats;
  floats.quantize.enabled = false;
  const fs::path floatPath = levelDir() / ("level_uvfloat_" + std::to_string(getpid()) + ".glb");
  bakeFile(levelDir() / "level.glb", floatPath, floats);
  const rt::BakedScene a = rt::loadBakedFile(path);
  const rt::BakedScene b = rt::loadBakedFile(floatPath);
  size_t transforms = 0;
  for (const rt::ToonMaterial& m : a.materials)
    transforms += m.baseColorTexture.uvTransform != std::array<float, 6>{1, 0, 0, 0, 1, 0};
  // Every textured material: the brick, wood, stone and fabric colour
  // variants stay apart (a texture's tint has no place MToon reads).
  EXPECT_EQ(transforms, 17u);
  rt::FrameStats sa;
  const rt::RenderedImage ia = rt::Renderer(a, validated()).render(rt::defaultCamera(a, rt::worldMatrices(a), 1.0f), &sa);
  const rt::RenderedImage ib = rt::Renderer(b, validated()).render(rt::defaultCamera(b, rt::worldMatrices(b), 1.0f));
  EXPECT_EQ(sa.validationMessages, 0u);
  // 30 of 65,536 pixels differ at all (outline edges, 2026-12-22); 0.5 % was
  // allowed while the transforms ran per fragment and moved lavapipe's mip choice.
  EXPECT_LE(rt::compareImages(ia, ib, 8).pixelsBeyondTolerance, 0.001);
}

// --compress: the runtime decodes EXT_meshopt_compression to the same streams,
// so the frame is the same (triangles may start at another corner: 1/255 at
// most), and both occupy the same GPU memory (compression is for the file and
// the download; resident streams are the decoded ones).
TEST(RuntimeRender, MeshoptCompressedBakeDrawsTheSameFrameFromTheSameGpuMemory) {
  BakeOptions compress;
  compress.write.meshoptCompression = true;
  const fs::path compressedPath = levelDir() / ("level_compressed_" + std::to_string(getpid()) + ".glb");
  bakeFile(levelDir() / "level.glb", compressedPath, compress);
  const rt::BakedScene plain = rt::loadBakedFile(bakedLevel());
  const rt::BakedScene compressed = rt::loadBakedFile(compressedPath);
  rt::FrameStats a, b;
  const rt::RenderedImage ia =
      rt::Renderer(plain, validated()).render(rt::defaultCamera(plain, rt::worldMatrices(plain), 1.0f), &a);
  const rt::RenderedImage ib = rt::Renderer(compressed, validated())
                                   .render(rt::defaultCamera(compressed, rt::worldMatrices(compressed), 1.0f), &b);
  EXPECT_EQ(a.geometryDraws, b.geometryDraws);
  EXPECT_EQ(a.trianglesSubmitted, b.trianglesSubmitted);
  EXPECT_EQ(b.validationMessages, 0u);
  const rt::ImageDifference d = rt::compareImages(ia, ib, 1);
  EXPECT_EQ(d.pixelsBeyondTolerance, 0.0);
  EXPECT_EQ(a.gpuVertexIndexBytes, b.gpuVertexIndexBytes);
  EXPECT_GT(a.gpuTextureBytes, 0u);
  EXPECT_EQ(a.gpuTextureBytes, b.gpuTextureBytes);
  EXPECT_LT(test::readBytes(compressedPath).size() * 2, test::readBytes(bakedLevel()).size());
}

// Inside the level lavapipe clips multiview triangles wrongly; the instanced
// stereo path (two instances a draw, layered) gives both eyes right there:
// at ipd 0 the layers are the mono frame, and from the default camera it
// matches multiview.
TEST(RuntimeRender, InstancedStereoFromInsideTheLevel) {
  const rt::BakedScene scene = rt::loadBakedFile(unbatchedLevel());
  rt::Camera inside;
  inside.eye = {3, 1.6f, 9};
  inside.target = {3, 1.6f, 0};
  rt::RenderOptions o = validated(192, 192);
  o.stereo = true;
  o.ipd = 0;
  o.stereoMode = rt::RenderOptions::StereoMode::Instanced;
  rt::FrameStats stats;
  const rt::RenderedImage image = rt::Renderer(scene, o).render(inside, &stats);
  const auto [left, right] = eyes(image);
  EXPECT_EQ(left.rgba, right.rgba);
  EXPECT_EQ(left.rgba, rt::Renderer(scene, validated(192, 192)).render(inside, nullptr).rgba);
  EXPECT_EQ(stats.views, 2u);
  EXPECT_EQ(stats.statistics.inputAssemblyPrimitives, 2 * stats.trianglesSubmitted);
  EXPECT_EQ(stats.validationMessages, 0u);

  const rt::Camera outside = rt::defaultCamera(scene, rt::worldMatrices(scene), 1.0f);
  o.ipd = 0.064f;
  rt::FrameStats instancedStats, multiviewStats;
  const rt::RenderedImage instanced = rt::Renderer(scene, o).render(outside, &instancedStats);
  o.stereoMode = rt::RenderOptions::StereoMode::Multiview;
  const rt::RenderedImage multiview = rt::Renderer(scene, o).render(outside, &multiviewStats);
  EXPECT_EQ(instanced.rgba, multiview.rgba);
  EXPECT_EQ(instancedStats.drawCalls, multiviewStats.drawCalls);  // one draw for both eyes either way
  EXPECT_EQ(instancedStats.trianglesSubmitted, multiviewStats.trianglesSubmitted);
}

TEST(RuntimeRender, CullsEverythingBehindTheCamera) {
  const rt::BakedScene scene = rt::loadBakedFile(bakedLevel());
  rt::Renderer renderer(scene, validated(64, 64));
  rt::Camera camera = rt::defaultCamera(scene, rt::worldMatrices(scene), 1.0f);
  // Turn around: look from the eye directly away from the scene.
  for (int c = 0; c < 3; ++c) camera.target[size_t(c)] = 2 * camera.eye[size_t(c)] - camera.target[size_t(c)];
  rt::FrameStats stats;
  renderer.render(camera, &stats);
  EXPECT_EQ(stats.nodesDrawn, 1u);  // the skinned tentacle is never culled (bounds move with the skin)
  EXPECT_EQ(stats.nodesCulled, uint32_t(rt::drawnNodes(scene).size()) - 1);
  EXPECT_EQ(stats.validationMessages, 0u);
}

TEST(RuntimeRender, HullOutlineOnTheMToonCube) {
  const fs::path src = test::assetsDir() / "three-vrm/packages/three-vrm-materials-mtoon/examples/models/cube.gltf";
  if (!fs::exists(src)) GTEST_SKIP() << "needs " << src;
  const fs::path dir = test::freshDir("runtime_mtoon");
  bakeFile(src, dir / "cube.glb", BakeOptions{});
  const rt::BakedScene scene = rt::loadBakedFile(dir / "cube.glb");
  ASSERT_EQ(scene.materials[0].outlineMode, rt::OutlineMode::Hull);
  rt::Renderer renderer(scene, validated());
  rt::FrameStats stats;
  const rt::RenderedImage image = renderer.render(rt::defaultCamera(scene, rt::worldMatrices(scene), 1.0f), &stats);
  EXPECT_EQ(stats.geometryDraws, 1u);
  EXPECT_EQ(stats.hullOutlineDraws, 1u);
  EXPECT_EQ(stats.screenOutlineDraws, 0u);
  EXPECT_EQ(stats.pipelines, (std::vector<std::string>{"toon:opaque+textured", "hullOutline"}));
  EXPECT_EQ(stats.validationMessages, 0u);
  expectGolden(image, "runtime_mtoon_cube_hull_outline");
}

// A box of side 2·half, each face a grid of subdivisions² quads (12·subdivisions² triangles).
Mesh boxMesh(float half, int subdivisions) {
  Mesh m;
  Primitive p;
  Attribute pos{"POSITION", 3, {}}, nor{"NORMAL", 3, {}};
  // Six faces, each a grid of subdivisions² quads.
  for (int face = 0; face < 6; ++face) {
    const int axis = face / 2;
    const float sign = face % 2 ? -1.0f : 1.0f;
    const uint32_t base = uint32_t(pos.data.size() / 3);
    for (int y = 0; y <= subdivisions; ++y)
      for (int x = 0; x <= subdivisions; ++x) {
        float v[3];
        v[axis] = sign * half;
        v[(axis + 1) % 3] = half * (2.0f * float(x) / float(subdivisions) - 1.0f) * sign;
        v[(axis + 2) % 3] = half * (2.0f * float(y) / float(subdivisions) - 1.0f);
        float n[3] = {0, 0, 0};
        n[axis] = sign;
        pos.data.insert(pos.data.end(), v, v + 3);
        nor.data.insert(nor.data.end(), n, n + 3);
      }
    for (int y = 0; y < subdivisions; ++y)
      for (int x = 0; x < subdivisions; ++x) {
        const uint32_t a = base + uint32_t(y * (subdivisions + 1) + x), b = a + 1, c = a + uint32_t(subdivisions + 1),
                       d = c + 1;
        p.indices.insert(p.indices.end(), {a, b, d, a, d, c});
      }
  }
  p.hasIndices = true;
  p.attributes = {pos, nor};
  p.material = 0;
  m.primitives.push_back(p);
  return m;
}

// One material, one node drawing `mesh`, one scene (the default).
Scene oneNodeScene(Mesh mesh) {
  Scene s;
  s.meshes = {std::move(mesh)};
  s.materials.resize(1);
  s.nodes.resize(1);
  s.nodes[0].mesh = 0;
  s.scenes.push_back(SceneRoot{});
  s.scenes[0].nodes = {0};
  s.defaultScene = 0;
  return s;
}

// A hand-built LOD chain in the cel-lod branch's format: a 2-level box whose
// LOD0 may go vertex-cel from 6 m on and switches to LOD1 at 12 m.
fs::path lodFile() {
  Scene s;
  s.meshes = {boxMesh(0.5f, 4), boxMesh(0.5f, 1)};
  // LOD1 is a vertex-cel level: it carries the baked key-light N·L, here 0 everywhere,
  // so it must come out in the darkest band whatever the light.
  Primitive& coarse = s.meshes[1].primitives[0];
  coarse.attributes.push_back(Attribute{"_CEL_NDOTL", 1, std::vector<float>(coarse.vertexCount(), 0.0f)});
  s.materials.resize(1);
  s.materials[0].baseColorFactor = {0.8f, 0.3f, 0.2f, 1};
  Node lod0, lod1;
  lod0.mesh = 0;
  lod1.mesh = 1;
  lod0.extensions = Json::parse(R"({"MSFT_lod":{"ids":[1]},"TOONBAKE_lod":{"center":[0,0,0],"radius":0.87,"levels":[
      {"switchDistance":0.0,"vertexCelDistance":6.0,"shading":"fragment","triangles":192,"vertices":150,"hausdorffError":0,"hausdorffErrorPx":0,"bandErrorPx":0.5},
      {"switchDistance":12.0,"vertexCelDistance":12.0,"shading":"vertex","triangles":12,"vertices":24,"hausdorffError":0.001,"hausdorffErrorPx":0.2,"bandErrorPx":0.9}]}})");
  lod0.extras = Json::parse(R"({"MSFT_screencoverage":[0.5,0.1]})");
  s.nodes = {lod0, lod1};
  s.scenes.push_back(SceneRoot{});
  s.scenes[0].nodes = {0};
  s.defaultScene = 0;
  const fs::path dir = test::freshDir("runtime_lod");
  writeAsset(s, dir / "lod.glb", WriteOptions{});
  return dir / "lod.glb";
}

TEST(RuntimeRender, LodLevelAndVertexCelFollowTheBakedDistances) {
  const rt::BakedScene scene = rt::loadBakedFile(lodFile());
  ASSERT_TRUE(scene.nodes[0].lod.has_value());
  ASSERT_EQ(scene.nodes[0].lod->levels.size(), 2u);
  EXPECT_EQ(scene.nodes[0].lod->levels[1].node, 1);
  EXPECT_TRUE(scene.nodes[1].lodLevelOnly);
  EXPECT_EQ(rt::drawnNodes(scene), std::vector<int>{0});
  rt::Renderer renderer(scene, validated(64, 64));
  struct Case {
    float distance;
    uint32_t level, vertexCel;
    uint64_t triangles;
  };
  for (const Case& c : {Case{3, 0, 0, 192}, Case{8, 0, 1, 192}, Case{20, 1, 1, 12}}) {
    rt::Camera camera;
    camera.eye = {0, 0, c.distance};
    camera.target = {0, 0, 0};
    rt::FrameStats stats;
    renderer.render(camera, &stats);
    ASSERT_EQ(stats.lodLevelDraws.size(), c.level + 1) << c.distance;
    EXPECT_EQ(stats.lodLevelDraws[c.level], 1u) << c.distance;
    EXPECT_EQ(stats.vertexCelDraws, c.vertexCel) << c.distance;
    EXPECT_EQ(stats.trianglesSubmitted, c.triangles) << c.distance;
    EXPECT_EQ(stats.pipelines, (std::vector<std::string>{"toon:opaque", "toon:opaque+vertexCel"}));
    EXPECT_EQ(stats.validationMessages, 0u);
  }
}

// EXT_mesh_gpu_instancing is one instanced draw; TOONBAKE_cluster bounds, not
// the geometry, decide culling.
TEST(RuntimeRender, InstancedNodeIsOneDrawAndClusterBoundsCull) {
  Scene s;
  s.meshes = {boxMesh(0.5f, 1)};  // 12 triangles
  s.materials.resize(1);
  Node instanced, clustered;
  instanced.mesh = clustered.mesh = 0;
  instanced.instanceAttributes.push_back(Attribute{"TRANSLATION", 3, {-2, 0, 0, 0, 0, 0, 2, 0, 0}});
  clustered.extensions = Json::parse(R"({"TOONBAKE_cluster":{"bounds":{"min":[100,100,100],"max":[101,101,101]}}})");
  s.nodes = {instanced, clustered};
  s.scenes.push_back(SceneRoot{});
  s.scenes[0].nodes = {0, 1};
  s.defaultScene = 0;
  const fs::path dir = test::freshDir("runtime_instancing");
  writeAsset(s, dir / "inst.glb", WriteOptions{});
  const rt::BakedScene scene = rt::loadBakedFile(dir / "inst.glb");
  ASSERT_EQ(scene.nodes[0].instances.size(), 3u);
  EXPECT_EQ(scene.nodes[0].instances[2][12], 2.0f);
  ASSERT_TRUE(scene.nodes[1].clusterBounds.has_value());
  rt::Renderer renderer(scene, validated(64, 64));
  rt::Camera camera;
  camera.eye = {0, 1, 8};
  camera.target = {0, 0, 0};
  rt::FrameStats stats;
  renderer.render(camera, &stats);
  EXPECT_EQ(stats.geometryDraws, 1u);
  EXPECT_EQ(stats.nodesCulled, 1u);  // its box is at the origin, its cluster bounds are not
  EXPECT_EQ(stats.trianglesSubmitted, 36u);
  EXPECT_EQ(stats.statistics.inputAssemblyPrimitives, 36u);
  EXPECT_EQ(stats.validationMessages, 0u);
}

double srgb(double c) { return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1 / 2.4) - 0.055; }

// Textures carry their mip chain: a 1-texel black/white checker, repeated 16
// times over a quad seen from far enough that ~16 texels fall on a pixel,
// averages to mid-grey (linear 0.5, sRGB ~188); sampled from level 0 only, it
// aliases into black and white pixels.
TEST(RuntimeRender, MinifiedCheckerAveragesThroughItsMipChain) {
  const fs::path dir = test::freshDir("runtime_mips");
  rt::RenderedImage checker;
  checker.width = checker.height = 64;
  checker.rgba.resize(64 * 64 * 4);
  for (uint32_t y = 0; y < 64; ++y)
    for (uint32_t x = 0; x < 64; ++x) {
      const uint8_t v = (x + y) % 2 ? 255 : 0;
      uint8_t* px = &checker.rgba[(y * 64 + x) * 4];
      px[0] = px[1] = px[2] = v;
      px[3] = 255;
    }
  Mesh quad;
  Primitive p;
  p.attributes = {Attribute{"POSITION", 3, {-4, -4, 0, 4, -4, 0, 4, 4, 0, -4, 4, 0}},
                  Attribute{"NORMAL", 3, {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1}},
                  Attribute{"TEXCOORD_0", 2, {0, 0, 16, 0, 16, 16, 0, 16}}};
  p.indices = {0, 1, 2, 0, 2, 3};
  p.hasIndices = true;
  p.material = 0;
  quad.primitives.push_back(p);
  Scene s = oneNodeScene(quad);
  s.materials[0].baseColorTexture.texture = 0;
  s.materials[0].extensions = Json::parse(R"({"KHR_materials_unlit":{}})");
  s.textures.resize(1);
  s.textures[0].source = 0;
  s.images.resize(1);
  s.images[0].mimeType = "image/png";
  s.images[0].data = rt::encodePng(checker);
  writeAsset(s, dir / "checker.glb", WriteOptions{});
  ASSERT_EQ(test::runCommand(std::string(TOONBAKE_CLI) + " bake -q " + (dir / "checker.glb").string() + " -o " +
                             (dir / "baked.glb").string()),
            0);
  const rt::BakedScene scene = rt::loadBakedFile(dir / "baked.glb");
  rt::Renderer renderer(scene, validated(64, 64));
  rt::Camera camera;
  camera.eye = {0, 0, 10};
  camera.target = {0, 0, 0};
  rt::FrameStats stats;
  const rt::RenderedImage image = renderer.render(camera, &stats);
  EXPECT_EQ(stats.validationMessages, 0u);
  // The quad covers the middle ~42 px; its central 16x16 block is grey throughout.
  int lo = 255, hi = 0;
  for (uint32_t y = 24; y < 40; ++y)
    for (uint32_t x = 24; x < 40; ++x)
      for (int c = 0; c < 3; ++c) {
        const int v = image.rgba[(y * 64 + x) * 4 + uint32_t(c)];
        lo = std::min(lo, v), hi = std::max(hi, v);
      }
  EXPECT_GE(lo, 170);
  EXPECT_LE(hi, 205);
}

// The device is used through core 1.3 entry points, or on a 1.1 device
// through the extensions; TOONBAKE_VULKAN_API=1.1 takes that path on lavapipe
// (ctest runs every RuntimeRender case a second time so, as Vk11.*).
TEST(RuntimeRender, RunsOnTheVulkanPathItReports) {
  const Scene s = oneNodeScene(boxMesh(0.5f, 1));
  const fs::path dir = test::freshDir("runtime_api_path");
  writeAsset(s, dir / "box.glb", WriteOptions{});
  const rt::BakedScene scene = rt::loadBakedFile(dir / "box.glb");
  rt::Renderer renderer(scene, validated(32, 32));
  rt::Camera camera;
  camera.eye = {0, 1, 4};
  camera.target = {0, 0, 0};
  rt::FrameStats stats;
  renderer.render(camera, &stats);
  const char* api = std::getenv("TOONBAKE_VULKAN_API");
  EXPECT_EQ(stats.vulkanApi,
            api && std::string(api) == "1.1" ? "1.1 + extensions (device Vulkan 1.1)" : "1.3 core (device Vulkan 1.3)");
  EXPECT_EQ(stats.geometryDraws, 1u);
  EXPECT_EQ(stats.trianglesSubmitted, 12u);
  EXPECT_EQ(stats.validationMessages, 0u);
}

TEST(RuntimeRender, VertexCelLevelUsesTheBakedNdotL) {
  const rt::BakedScene scene = rt::loadBakedFile(lodFile());
  rt::Renderer renderer(scene, validated(128, 128));
  rt::Camera camera;
  camera.eye = {0.3f, 0.2f, 13};
  camera.target = {0, 0, 0};
  rt::FrameStats stats;
  const rt::RenderedImage image = renderer.render(camera, &stats);
  ASSERT_EQ(stats.lodLevelDraws.size(), 2u);
  EXPECT_EQ(stats.vertexCelDraws, 1u);
  // The material model with N·L = 0: cel 0, lit = the ambient floor 0.1, no rim (PBR
  // default strength 0 for a material without the toon extension), shade = base × (0.6, 0.55, 0.75).
  const double base[3] = {0.8, 0.3, 0.2}, tint[3] = {0.6, 0.55, 0.75};
  const uint8_t* centre = &image.rgba[(64 * 128 + 64) * 4];
  for (int c = 0; c < 3; ++c) {
    const double shade = base[c] * tint[c];
    const double expected = 255.0 * srgb(shade + (base[c] - shade) * 0.1);
    EXPECT_NEAR(double(centre[c]), expected, 1.5) << "channel " << c;
  }
}

TEST(RuntimeRender, RefusedFileIsOneLineExitOneAndNoPng) {
  const fs::path dir = test::freshDir("runtime_cli");
  test::writeBytes(dir / "bad.glb", test::makeGlb(triangleJson("44", "4000"), triangleBin()));
  std::string out;
  const int rc = test::runCommand(
      std::string(TOONBAKE_CLI) + " render " + (dir / "bad.glb").string() + " -o " + (dir / "bad.png").string(), &out);
  EXPECT_EQ(rc, 1);
  EXPECT_EQ(out, "toonbake: error: bad.glb: /bufferViews/0: range [0, 4000) lies outside buffer 0 (44 bytes)\n");
  EXPECT_FALSE(fs::exists(dir / "bad.png"));

  // A stereo frame is written side by side; the stats file has the frame's figures.
  ASSERT_EQ(test::runCommand(std::string(TOONBAKE_CLI) + " render " + unbatchedLevel().string() + " -o " +
                                 (dir / "pair.png").string() + " --stereo --width 64 --height 48 --stats " +
                                 (dir / "pair.json").string(),
                             &out),
            0)
      << out;
  const rt::RenderedImage pair = rt::decodePng(test::readBytes(dir / "pair.png"), "pair.png");
  EXPECT_EQ(pair.width, 128u);
  EXPECT_EQ(pair.height, 48u);
  const Json stats = Json::parse(test::readBytes(dir / "pair.json"));
  EXPECT_EQ(stats["views"], 2);
  EXPECT_EQ(stats["drawCalls"], 376);
  EXPECT_EQ(stats["nodesCulled"], 0);
}

TEST(RuntimeRender, CompareReportsNoVisibleChangeForTheDefaultBake) {
  const fs::path dir = levelDir();
  std::string out;
  const int rc = test::runCommand("TOONBAKE_VULKAN_VALIDATION=1 " + std::string(TOONBAKE_CLI) + " compare " +
                                      (dir / "level.glb").string() + " " + bakedLevel().string() + " --json -o " +
                                      (dir / "diff.png").string(),
                                  &out);
  ASSERT_EQ(rc, 0) << out;
  const Json j = Json::parse(out);
  EXPECT_EQ(j["original"]["stats"][0]["drawCalls"], 376);
  EXPECT_EQ(j["original"]["stats"][0]["validationMessages"], 0);
  EXPECT_EQ(j["baked"]["stats"][0]["validationMessages"], 0);
  EXPECT_LE(j["baked"]["stats"][0]["drawCalls"].get<int>(), 376);
  EXPECT_LE(j["difference"]["pixelsBeyondTolerance"].get<double>(), 0.005);
  EXPECT_EQ(j["noVisibleChange"], true);
  EXPECT_EQ(j["difference"]["pixels"], 256 * 256);
  const rt::RenderedImage diff = rt::decodePng(test::readBytes(dir / "diff.png"), "diff.png");
  EXPECT_EQ(diff.width, 3u * 256);
  EXPECT_EQ(diff.height, 256u);
}

int animationNamed(const rt::BakedScene& s, const std::string& name) {
  for (size_t i = 0; i < s.animations.size(); ++i)
    if (s.animations[i].name == name) return int(i);
  return -1;
}

TEST(RuntimeAnimation, PosesTheFixturesChannelsAtTheChosenTime) {
  rt::BakedScene s = rt::loadBakedFile(bakedLevel());
  const int lamp = animationNamed(s, "lamp_bob"), door = animationNamed(s, "door_swing"),
            flag = animationNamed(s, "flag_wave");
  ASSERT_GE(lamp, 0);
  ASSERT_GE(door, 0);
  ASSERT_GE(flag, 0);
  const int lampNode = s.animations[size_t(lamp)].channels[0].node;
  const float restY = s.animations[size_t(lamp)].channels[0].values[1];
  rt::applyAnimation(s, lamp, 0.5f);  // LINEAR, halfway from +0 to +0.1
  EXPECT_NEAR(s.nodes[size_t(lampNode)].translation[1], restY + 0.05f, 1e-6f);
  const int doorNode = s.animations[size_t(door)].channels[0].node;
  rt::applyAnimation(s, door, 1.99f);  // STEP: still the first key (0 degrees)
  EXPECT_NEAR(s.nodes[size_t(doorNode)].rotation[3], 1.0f, 1e-6f);
  rt::applyAnimation(s, door, 2.0f);  // the second key: -95 degrees about y
  EXPECT_NEAR(s.nodes[size_t(doorNode)].rotation[1], float(std::sin(-95.0 * 3.14159265358979 / 360.0)), 1e-6f);
  const int flagNode = s.animations[size_t(flag)].channels[0].node;
  rt::applyAnimation(s, flag, 1.5f);  // weights halfway from (1, 0) to (0.3, 0.7)
  ASSERT_EQ(s.nodes[size_t(flagNode)].weights.size(), 2u);
  EXPECT_NEAR(s.nodes[size_t(flagNode)].weights[0], 0.65f, 1e-6f);
  EXPECT_NEAR(s.nodes[size_t(flagNode)].weights[1], 0.35f, 1e-6f);
}

// Looks at `node` from 2.5 m in front and slightly above.
rt::Camera cameraOn(const rt::BakedScene& s, int node) {
  const std::vector<rt::Mat4d> world = rt::worldMatrices(s);
  rt::Camera c;
  c.target = {float(world[size_t(node)][12]), float(world[size_t(node)][13]), float(world[size_t(node)][14])};
  c.eye = {c.target[0] + 0.4f, c.target[1] + 0.6f, c.target[2] + 2.5f};
  return c;
}

double changedShare(const rt::BakedScene& s, const rt::Camera& camera, int animation, float time) {
  rt::RenderOptions rest = validated(128, 128), posed = rest;
  posed.animation = animation;
  posed.time = time;
  rt::FrameStats a, b;
  const rt::RenderedImage restImage = rt::Renderer(s, rest).render(camera, &a);
  const rt::RenderedImage posedImage = rt::Renderer(s, posed).render(camera, &b);
  EXPECT_EQ(a.validationMessages, 0u);
  EXPECT_EQ(b.validationMessages, 0u);
  return rt::compareImages(restImage, posedImage, 16).pixelsBeyondTolerance;
}

TEST(RuntimeAnimation, SkinnedTentacleAndMorphedFlagMoveWhenPosed) {
  const rt::BakedScene s = rt::loadBakedFile(bakedLevel());
  const int tentacle = animationNamed(s, "tentacle_wave"), flag = animationNamed(s, "flag_wave");
  ASSERT_GE(tentacle, 0);
  ASSERT_GE(flag, 0);
  // The tentacle's first animated joint; the flag's node.
  const int joint = s.animations[size_t(tentacle)].channels[0].node;
  const int flagNode = s.animations[size_t(flag)].channels[0].node;
  EXPECT_GT(changedShare(s, cameraOn(s, joint), tentacle, 0.75f), 0.005);  // 25 and -30 degrees at the joints
  EXPECT_GT(changedShare(s, cameraOn(s, flagNode), flag, 3.0f), 0.001);  // morph weights (0, 1): a small flag at 2.5 m
  // Posing at the rest time changes nothing.
  EXPECT_EQ(changedShare(s, cameraOn(s, joint), tentacle, 0.0f), 0.0);
}

TEST(RuntimeRender, SkinnedMToonCharacter) {
  const fs::path src = test::assetsDir() / "godot-vrm/vrm_samples/Godette_vrm_v4.vrm";
  if (!fs::exists(src)) GTEST_SKIP() << "needs " << src;
  const fs::path dir = test::freshDir("runtime_godette");
  bakeFile(src, dir / "godette.glb", BakeOptions{});
  const rt::BakedScene scene = rt::loadBakedFile(dir / "godette.glb");
  rt::Renderer renderer(scene, validated());
  rt::Camera camera;
  camera.eye = {0, 0.8f, -2.5f};
  camera.target = {0, 0.7f, 0};
  rt::FrameStats stats;
  const rt::RenderedImage image = renderer.render(camera, &stats);
  EXPECT_EQ(stats.geometryDraws, 4u);
  // Face and Body ask for VRM 0.x's screen-coordinates outline: an inverted
  // hull whose width is a fraction of screen height (hull.vert), as three-vrm
  // draws it; the backpack and logo (glTF shader) keep the screen pass.
  EXPECT_EQ(stats.hullOutlineDraws, 2u);
  EXPECT_EQ(stats.pipelines, (std::vector<std::string>{"toon:opaque+textured+skinned", "toon:blend+textured+skinned",
                                                       "hullOutline+skinned", "screenOutline"}));
  EXPECT_EQ(stats.validationMessages, 0u);
  expectGolden(image, "runtime_godette_skinned");
}

}  // namespace
}  // namespace toonbake
