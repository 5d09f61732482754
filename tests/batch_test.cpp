// `toonbake batch` as a CI job runs it: a directory of good and bad assets,
// JUnit and JSON reports, the cache, shards, job counts, manifests, and being
// killed half-way.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <map>
#include <thread>

#include "bake/bake_cache.h"
#include "bake/memory_estimate.h"
#include "bake/pipeline.h"
#include "scene/image_type.h"
#include "scene/scene.h"
#include "tests/test_util.h"

namespace toonbake {
namespace {

namespace fs = std::filesystem;

const std::string kCli = TOONBAKE_CLI;

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }
int batch(const std::string& args, std::string* out = nullptr) {
  return test::runCommand(kCli + " batch " + args, out);
}

// Relative path → bytes of every regular file under dir.
std::map<std::string, std::vector<uint8_t>> treeOf(const fs::path& dir) {
  std::map<std::string, std::vector<uint8_t>> files;
  if (!fs::exists(dir)) return files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).generic_string()] = test::readBytes(e.path());
  return files;
}

size_t countTemporaries(const fs::path& dir) {
  size_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(".tmp-") != std::string::npos) ++n;
  return n;
}

const char* kGood[] = {
    "google-draco/testdata/Box/glTF/Box.gltf",
    "google-draco/testdata/Box/glTF/Box0.bin",
    "google-draco/testdata/Box/glTF_Binary/Box_Draco.glb",
    "assimp/test/models/glTF2/BoxTextured-glTF-Binary/BoxTextured.glb",
    "assimp/test/models/glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb",
    "gltf-transform/packages/extensions/test/in/BoxMeshopt.glb",
};
const char* kBad[] = {
    "khronos-gltf-validator/test/base/data/accessor/small_stride.gltf",
    "khronos-gltf-validator/test/base/data/node/node_loop.gltf",
    "khronos-gltf-validator/test/base/data/glb/invalid_magic.glb",
};

class Batch : public ::testing::Test {
 protected:
  void SetUp() override {
    assets_ = test::assetsDir();
    if (assets_.empty()) GTEST_SKIP() << "../shared/assets is absent";
    root_ = test::freshDir(std::string("batch_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    in_ = root_ / "in";
    for (const char* rel : kGood) copyAsset(rel, in_ / "good");
    for (const char* rel : kBad) copyAsset(rel, in_ / "bad");
  }
  void copyAsset(const std::string& rel, const fs::path& dir) {
    const fs::path src = assets_ / rel;
    ASSERT_TRUE(fs::exists(src)) << src;
    fs::create_directories(dir);
    fs::copy_file(src, dir / src.filename(), fs::copy_options::overwrite_existing);
  }
  fs::path assets_, root_, in_;
};

TEST_F(Batch, BakesTheGoodReportsTheBadAndExitsOne) {
  std::string out;
  const fs::path o = root_ / "out";
  EXPECT_EQ(batch(quoted(in_) + " -o " + quoted(o) + " -q --junit " + quoted(root_ / "j.xml") + " --report " +
                      quoted(root_ / "r.json"),
                  &out),
            1)
      << out;
  // Every good asset has its output, mirroring the tree.
  for (const char* name : {"good/Box.gltf", "good/Box.bin", "good/Box_Draco.glb", "good/BoxTextured.glb",
                           "good/2CylinderEngine.glb", "good/BoxMeshopt.glb"})
    EXPECT_TRUE(fs::exists(o / name)) << name;
  EXPECT_FALSE(fs::exists(o / "bad"));  // failed assets write nothing (their folder is made, no file in it)
  const Json r = Json::parse(test::readBytes(root_ / "r.json"));
  EXPECT_EQ(r["assets"], 8);
  EXPECT_EQ(r["baked"], 5);
  EXPECT_EQ(r["failed"], 3);
  // Eight bakes, three failing half-way, leave no descriptor open (the image codec opened on the way included).
  EXPECT_EQ(r["process"]["openFilesAtEnd"], r["process"]["openFilesAtStart"]);
  EXPECT_GT(r["process"]["peakResidentBytes"].get<uint64_t>(), 1u << 20);
  const std::vector<uint8_t> junitBytes = test::readBytes(root_ / "j.xml");
  const std::string junit(junitBytes.begin(), junitBytes.end());
  EXPECT_NE(junit.find("<testsuites name=\"toonbake batch\" tests=\"8\" failures=\"3\""), std::string::npos) << junit;
  EXPECT_NE(junit.find("<testcase classname=\"toonbake.bake\" name=\"bad/node_loop.gltf\""), std::string::npos);
  EXPECT_NE(junit.find("message=\"node_loop.gltf: /nodes/0: node is part of a cycle in the node graph\""),
            std::string::npos)
      << junit;
  EXPECT_NE(junit.find("message=\"invalid_magic.glb: GLB: bad magic\""), std::string::npos) << junit;
  // The outputs are validator-clean.
  std::string validation;
  const int rc = test::runCommand("node " + quoted(fs::path(TOONBAKE_SOURCE_DIR) / "tests/validate.mjs") + " " +
                                      quoted(o / "good/Box.gltf") + " " + quoted(o / "good/Box_Draco.glb") + " " +
                                      quoted(o / "good/BoxTextured.glb") + " " +
                                      quoted(o / "good/2CylinderEngine.glb") + " " + quoted(o / "good/BoxMeshopt.glb"),
                                  &validation);
  EXPECT_EQ(rc, 0) << validation;
}

// The cache stores the bytes the bake wrote, never a file changed since: a
// .bin another run replaced, or one left over beside a later .gltf.
TEST_F(Batch, CacheStoresOnlyTheBytesTheBakeWrote) {
  const fs::path input = fs::path(TOONBAKE_ASSETS_DIR) / "google-draco/testdata/Box/glTF/Box.gltf";
  if (!fs::exists(input)) GTEST_SKIP() << input << " is absent";
  const fs::path out = root_ / "out", cacheDir = root_ / "cache";
  fs::create_directories(out);
  BakeOptions options;
  options.toon.enabled = false;
  options.write.hashFiles = true;  // as batch asks when it has a cache
  const BakeReport baked = bakeFile(input, out / "Box.gltf", options);
  ASSERT_EQ(baked.files.size(), 2u);  // Box.gltf + Box.bin
  ASSERT_EQ(baked.fileSha256.size(), 2u);
  const BakeCache cache(cacheDir);
  const CacheKey key = computeCacheKey(input, "Box.gltf", Json::object());

  test::writeText(out / "Box.bin", "replaced after the bake");
  EXPECT_FALSE(cache.store(key, baked.files, baked.fileSha256, Json::object()));
  Json report;
  EXPECT_EQ(cache.restore(key, root_ / "restored", report), BakeCache::Lookup::Miss);

  const BakeReport again = bakeFile(input, out / "Box.gltf", options);
  EXPECT_TRUE(cache.store(key, again.files, again.fileSha256, Json::object()));
  fs::create_directories(root_ / "restored");
  EXPECT_EQ(cache.restore(key, root_ / "restored", report), BakeCache::Lookup::Hit);
  EXPECT_EQ(test::readBytes(root_ / "restored/Box.bin"), test::readBytes(out / "Box.bin"));
  EXPECT_EQ(test::readBytes(root_ / "restored/Box.gltf"), test::readBytes(out / "Box.gltf"));
}

TEST_F(Batch, SecondRunWithTheCacheRebakesNothingAndACorruptEntryIsRebuilt) {
  const fs::path cache = root_ / "cache", a = root_ / "a", b = root_ / "b";
  std::string out;
  batch(quoted(in_ / "good") + " -o " + quoted(a) + " -q --cache " + quoted(cache), &out);
  EXPECT_EQ(batch(quoted(in_ / "good") + " -o " + quoted(b) + " -q --cache " + quoted(cache) + " --report " +
                      quoted(root_ / "r.json"),
                  &out),
            0)
      << out;
  Json r = Json::parse(test::readBytes(root_ / "r.json"));
  EXPECT_EQ(r["baked"], 0);
  EXPECT_EQ(r["cached"], 5);
  EXPECT_EQ(treeOf(a), treeOf(b));
  // Corrupt every cached .glb: the next run must notice, rebake and store again.
  for (const auto& e : fs::recursive_directory_iterator(cache))
    if (e.path().extension() == ".glb") test::writeText(e.path(), "garbage");
  const fs::path c = root_ / "c";
  EXPECT_EQ(batch(quoted(in_ / "good") + " -o " + quoted(c) + " -q --cache " + quoted(cache) + " --report " +
                      quoted(root_ / "r.json"),
                  &out),
            0);
  r = Json::parse(test::readBytes(root_ / "r.json"));
  EXPECT_EQ(r["baked"], 4);   // the four .glb assets
  EXPECT_EQ(r["cached"], 1);  // Box.gltf (+ .bin) was intact
  EXPECT_EQ(treeOf(a), treeOf(c));
  // Changing a referenced file (the .gltf's .bin) changes the key.
  std::vector<uint8_t> bin = test::readBytes(in_ / "good/Box0.bin");
  bin[0] ^= 1;
  test::writeBytes(in_ / "good/Box0.bin", bin);
  batch(quoted(in_ / "good") + " -o " + quoted(root_ / "d") + " -q --cache " + quoted(cache) + " --report " +
            quoted(root_ / "r.json"),
        &out);
  r = Json::parse(test::readBytes(root_ / "r.json"));
  EXPECT_EQ(r["baked"], 1);
  EXPECT_EQ(r["cached"], 4);
}

TEST_F(Batch, ShardsPartitionTheRunAndJobCountsGiveIdenticalBytes) {
  std::string out;
  batch(quoted(in_) + " -o " + quoted(root_ / "all") + " -q -j 1", &out);
  batch(quoted(in_) + " -o " + quoted(root_ / "all2") + " -q -j 2", &out);
  const auto all = treeOf(root_ / "all");
  EXPECT_EQ(all, treeOf(root_ / "all2"));
  EXPECT_EQ(all.size(), 6u);
  std::map<std::string, std::vector<uint8_t>> merged;
  for (int k = 1; k <= 3; ++k) {
    const fs::path dir = root_ / ("shard" + std::to_string(k));
    batch(quoted(in_) + " -o " + quoted(dir) + " -q --shard " + std::to_string(k) + "/3", &out);
    for (auto& [name, bytes] : treeOf(dir)) EXPECT_TRUE(merged.emplace(name, bytes).second) << name << " in two shards";
  }
  EXPECT_EQ(merged, all);
}

// --max-memory holds: with 120 MiB, a DamagedHelmet (estimate 179 MB: five
// 2048^2 JPEGs) runs alone and fixtures (34 MB each) run in pairs, so the peak
// RSS above the process's baseline (a batch of one small textured asset, so
// the image codec is loaded) stays under the budget. Measured (2026-12-17): baseline 130 MiB,
// one helmet alone ~89 MiB above it; two at once, as without a budget, ~156.
TEST_F(Batch, MaxMemoryKeepsThePeakAboveTheBaselineUnderTheBudget) {
  const fs::path assets = test::assetsDir();
  if (assets.empty()) GTEST_SKIP() << "../shared/assets is absent";
  const fs::path tree = root_ / "memory", tiny = root_ / "tiny";
  fs::create_directories(tree);
  fs::create_directories(tiny);
  const fs::path helmet = assets / "gltf-transform/packages/view/assets/DamagedHelmet.glb";
  fs::copy_file(helmet, tree / "h1.glb");
  fs::copy_file(helmet, tree / "h2.glb");
  ASSERT_EQ(test::runCommand(kCli + " fixture vr-level --scale 1 -o " + quoted(tree / "l1.glb")), 0);
  fs::copy_file(tree / "l1.glb", tree / "l2.glb");
  // The baseline needs the image codec loaded (OpenImageIO: ~120 MiB of the 130): a small VRM with textures.
  fs::copy_file(assets / "vrm-specification/samples/VRMC_materials_mtoon_UV_Animation_Test/vrm/"
                         "VRMC_materials_mtoon_UV_Animation_Test.vrm",
                tiny / "small.vrm");
  auto peakOf = [&](const fs::path& in, const std::string& extra) {
    std::string out;
    EXPECT_EQ(batch(quoted(in) + " -o " + quoted(root_ / "memory-out") + " -q -j 2 --report " +
                        quoted(root_ / "memory.json") + extra,
                    &out),
              0)
        << out;
    const Json r = Json::parse(test::readBytes(root_ / "memory.json"));
    fs::remove_all(root_ / "memory-out");
    return r["process"]["peakResidentBytes"].get<uint64_t>();
  };
  const uint64_t baseline = peakOf(tiny, "");
  const uint64_t budgeted = peakOf(tree, " --max-memory 120M");
  EXPECT_LE(budgeted - baseline, uint64_t(120) << 20) << "baseline " << baseline << ", peak " << budgeted;
}

// A symlinked asset is written under its listed name inside -o, never
// through the link's target path.
TEST_F(Batch, SymlinkedAssetsStayInsideTheOutputDirectory) {
  const fs::path elsewhere = root_ / "elsewhere";
  fs::create_directories(elsewhere);
  fs::copy_file(in_ / "good/BoxTextured.glb", elsewhere / "real.glb");
  fs::create_directories(in_ / "links");
  fs::create_symlink(elsewhere / "real.glb", in_ / "links/linked.glb");
  std::string out;
  ASSERT_EQ(batch(quoted(in_ / "links") + " -o " + quoted(root_ / "o") + " -q", &out), 0) << out;
  EXPECT_TRUE(fs::exists(root_ / "o/linked.glb"));
  const auto tree = treeOf(elsewhere);
  EXPECT_EQ(tree.size(), 1u);  // nothing written next to the link's target
}

TEST_F(Batch, ManifestOverridesAndUsageErrors) {
  test::writeText(
      in_ / "manifest.json",
      R"({"assets":[{"input":"good/BoxTextured.glb","options":{"quantize":false}},)"
      R"({"input":"good/2CylinderEngine.glb","options":{"draco":true}}]})");
  std::string out;
  const fs::path o = root_ / "m";
  ASSERT_EQ(batch(quoted(in_ / "manifest.json") + " -o " + quoted(o) + " -q", &out), 0) << out;
  auto jsonOf = [](const fs::path& glb) {
    const std::vector<uint8_t> b = test::readBytes(glb);
    uint32_t len;
    std::memcpy(&len, b.data() + 12, 4);
    return Json::parse(b.begin() + 20, b.begin() + 20 + len);
  };
  EXPECT_EQ(jsonOf(o / "good/2CylinderEngine.glb")["extensionsRequired"], Json::array({"KHR_draco_mesh_compression"}));
  // Draco replaces the integer streams; "quantize": false keeps floats (no required extension at all).
  EXPECT_FALSE(jsonOf(o / "good/BoxTextured.glb").contains("extensionsRequired"));

  // "target": "gpu-driven" bakes for GPU-driven frames (the draw table on the root); another value is refused.
  test::writeText(in_ / "gpu.json", R"({"assets":[{"input":"good/BoxTextured.glb","options":{"target":"gpu-driven"}}]})");
  ASSERT_EQ(batch(quoted(in_ / "gpu.json") + " -o " + quoted(root_ / "g") + " -q", &out), 0) << out;
  EXPECT_EQ(jsonOf(root_ / "g/good/BoxTextured.glb")["extensions"]["TOONBAKE_gpu_driven"]["objects"], 1);
  test::writeText(in_ / "gpu_bad.json", R"({"assets":[{"input":"good/Box.gltf","options":{"target":"gpu"}}]})");
  EXPECT_EQ(batch(quoted(in_ / "gpu_bad.json") + " -o " + quoted(o), &out), 2);
  EXPECT_EQ(out, "toonbake: error: " + (in_ / "good/Box.gltf").string() +
                     "/options/target: expected \"merged\" or \"gpu-driven\", got \"gpu\"\n");

  test::writeText(in_ / "bad.json", R"({"assets":[{"input":"good/Box.gltf","options":{"drako":true}}]})");
  EXPECT_EQ(batch(quoted(in_ / "bad.json") + " -o " + quoted(o), &out), 2);
  EXPECT_EQ(out,
            "toonbake: error: " + (in_ / "good/Box.gltf").string() +
                "/options/drako: unknown option (known: draco, compress, toonMaterials, config, maxTextureSize, "
                "allowMissingTextures, outlineNormals, weldTolerance, batching, target, materialFamilies, instancing, merge, "
                "frameCostBudget, mergeCopyBudget, lod, viewRange, lodPxThreshold, lodMaxLevels, celNdotl, quantize)\n");
  EXPECT_EQ(batch(quoted(in_) + " -o " + quoted(o) + " --shard 4/3", &out), 2);
  EXPECT_EQ(out, "toonbake: error: --shard: 4/3 needs 1 <= K <= N\n");
  EXPECT_EQ(batch(quoted(in_ / "missing") + " -o " + quoted(o), &out), 2);

  // A path segment longer than the file system's NAME_MAX (found by fuzzing the manifest reader):
  // the item is collected lexically and then fails as an unreadable input (exit 1), no exception.
  test::writeText(in_ / "long.json", R"({"assets":[")" + std::string(300, 'x') + R"(.glb"]})");
  EXPECT_EQ(batch(quoted(in_ / "long.json") + " -o " + quoted(root_ / "long") + " -q", &out), 1);
  EXPECT_EQ(out.find("internal error"), std::string::npos) << out;
  EXPECT_NE(out.find(std::string(300, 'x') + ".glb"), std::string::npos) << out;
}

// Killed with SIGTERM the batch stops after the assets in flight; with SIGKILL
// it may leave hidden temporaries, which the next run removes. Either way no
// output or cache entry is partial and the next run completes.
TEST_F(Batch, KilledRunsLeaveNothingPartialAndTheNextRunCompletes) {
  const fs::path level = root_ / "levels";
  fs::create_directories(level);
  ASSERT_EQ(test::runCommand(kCli + " fixture vr-level --scale 4 -o " + quoted(level / "l0.glb")), 0);
  for (int i = 1; i < 12; ++i) fs::copy_file(level / "l0.glb", level / ("l" + std::to_string(i) + ".glb"));
  ASSERT_EQ(test::runCommand(kCli + " bake -q " + quoted(level / "l0.glb") + " -o " + quoted(root_ / "reference.glb")),
            0);
  const std::vector<uint8_t> reference = test::readBytes(root_ / "reference.glb");
  for (int signal : {SIGTERM, SIGKILL}) {
    SCOPED_TRACE(signal == SIGTERM ? "SIGTERM" : "SIGKILL");
    const fs::path out = root_ / ("killed" + std::to_string(signal)),
                   cache = root_ / ("cache" + std::to_string(signal));
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const std::string o = out.string(), c = cache.string(), l = level.string();
      ::execl(kCli.c_str(), kCli.c_str(), "batch", l.c_str(), "-o", o.c_str(), "--cache", c.c_str(), "-q", "-j", "2",
              static_cast<char*>(nullptr));
      _exit(127);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(400));
    ::kill(pid, signal);
    int status = 0;
    ::waitpid(pid, &status, 0);
    if (signal == SIGTERM) {
      EXPECT_TRUE(WIFEXITED(status)) << status;
      if (WIFEXITED(status)) {
        EXPECT_TRUE(WEXITSTATUS(status) == 128 + SIGTERM || WEXITSTATUS(status) == 0) << WEXITSTATUS(status);
      }
      EXPECT_EQ(countTemporaries(out), 0u);
    }
    // Whatever was written is complete.
    for (auto& [name, bytes] : treeOf(out)) {
      if (name.find(".tmp-") == std::string::npos) {
        EXPECT_EQ(bytes, reference) << name;
      }
    }
    // Every cache entry present is whole.
    if (fs::exists(cache)) {
      for (const auto& e : fs::recursive_directory_iterator(cache)) {
        if (e.is_directory() && e.path().filename().string().size() == 64) {
          EXPECT_TRUE(fs::exists(e.path() / "meta.json"));
        }
      }
    }
    std::string log;
    EXPECT_EQ(batch(quoted(level) + " -o " + quoted(out) + " --cache " + quoted(cache) + " -q", &log), 0) << log;
    EXPECT_EQ(countTemporaries(out), 0u);
    EXPECT_EQ(countTemporaries(cache), 0u);
    const auto tree = treeOf(out);
    EXPECT_EQ(tree.size(), 12u);
    for (auto& [name, bytes] : tree) EXPECT_EQ(bytes, reference) << name;
  }
}

TEST_F(Batch, LiveProgressOnATerminalRespectsNoColor) {
  std::string out;
  // script(1) gives the batch a terminal.
  const std::string cmd = kCli + " batch " + quoted(in_ / "bad") + " -o " + quoted(root_ / "tty");
  test::runCommand("script -qec \"" + cmd + "\" /dev/null", &out);
  EXPECT_NE(out.find("\r\033[K["), std::string::npos) << out;
  EXPECT_NE(out.find("\033[31mFAILED"), std::string::npos) << out;
  test::runCommand("NO_COLOR=1 script -qec \"" + cmd + "\" /dev/null", &out);
  EXPECT_NE(out.find("\r\033[K["), std::string::npos) << out;
  EXPECT_EQ(out.find("\033[31m"), std::string::npos) << out;
  EXPECT_NE(out.find("FAILED node_loop.gltf: node_loop.gltf: /nodes/0: node is part of a cycle"), std::string::npos)
      << out;
}

// ---- The memory estimate behind --max-memory ------------------------------------

TEST(ImageSize, PngAndJpegHeadersGiveWidthAndHeight) {
  const fs::path assets = test::assetsDir();
  if (assets.empty()) GTEST_SKIP() << "../shared/assets is absent";
  auto sizeOf = [](const fs::path& f) {
    const std::vector<uint8_t> b = test::readBytes(f);
    const std::optional<ImageSize> s = sniffImageSize(b);
    return s ? std::to_string(s->width) + "x" + std::to_string(s->height) : std::string("none");
  };
  // Sizes as oiiotool --info reports them.
  EXPECT_EQ(sizeOf(assets / "google-draco/testdata/glTF/TextureTransformTestWithRequired/Error.png"), "128x128");
  EXPECT_EQ(sizeOf(assets / "google-draco/testdata/InterpolationTest/glTF/l.jpg"), "1000x100");
  EXPECT_EQ(sizeOf(assets / "google-draco/testdata/pbr_next/sphere/glTF/texture_Thickness.jpg"), "256x256");
  const std::vector<uint8_t> truncated = {0xFF, 0xD8, 0xFF, 0xE0, 0x00, 0x10};
  EXPECT_FALSE(sniffImageSize(truncated));
  EXPECT_FALSE(sniffImageSize(std::vector<uint8_t>{}));
}

// DamagedHelmet.glb: 3,773,916 bytes with five embedded 2048 x 2048 JPEGs
// (oiiotool). One pass thread decodes one image at a time, two threads two.
TEST(BakeMemory, EstimateIsTheInputPlusTheImagesInFlight) {
  const fs::path assets = test::assetsDir();
  if (assets.empty()) GTEST_SKIP() << "../shared/assets is absent";
  const fs::path helmet = assets / "gltf-transform/packages/view/assets/DamagedHelmet.glb";
  const uint64_t image = 2048ull * 2048ull;
  EXPECT_EQ(estimateBakeMemory(helmet, 1), kBytesPerInputByte * 3773916 + kBytesPerPixel * image);
  EXPECT_EQ(estimateBakeMemory(helmet, 2), kBytesPerInputByte * 3773916 + kBytesPerPixel * 2 * image);
  EXPECT_EQ(estimateBakeMemory(helmet, 16), kBytesPerInputByte * 3773916 + kBytesPerPixel * 5 * image);
  // A .gltf counts its .bin and its image files.
  const fs::path box = assets / "assimp/test/models/glTF2/BoxTextured-glTF/BoxTextured.gltf";
  {
    const uint64_t files = fs::file_size(box) + fs::file_size(box.parent_path() / "BoxTextured0.bin") +
                           fs::file_size(box.parent_path() / "CesiumLogoFlat.png");
    const std::optional<ImageSize> logo = sniffImageSize(test::readBytes(box.parent_path() / "CesiumLogoFlat.png"));
    ASSERT_TRUE(logo);
    EXPECT_EQ(estimateBakeMemory(box, 1), kBytesPerInputByte * files + kBytesPerPixel * logo->width * logo->height);
  }
  // Unreadable: nothing to reserve for a bake that will fail at once.
  EXPECT_EQ(estimateBakeMemory(assets / "no-such-file.glb", 1), 0u);
}

}  // namespace
}  // namespace toonbake
