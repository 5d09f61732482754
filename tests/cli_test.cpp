// The toonbake command line as a user and a CI job meet it: exit codes, the
// one-line error format, inspect's JSON keys, deterministic and atomic output.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cstring>

#include <fmt/format.h>

#include "cli/one_bake_heap.h"
#include "scene/scene.h"
#include "tests/test_util.h"

namespace toonbake {
namespace {

namespace fs = std::filesystem;

const std::string kCli = TOONBAKE_CLI;

int run(const std::string& args, std::string* out = nullptr) { return test::runCommand(kCli + " " + args, out); }

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

TEST(Cli, VersionHelpAndUsageErrors) {
  std::string out;
  EXPECT_EQ(run("--version", &out), 0);
  EXPECT_EQ(out, "toonbake 0.1.0\n");
  EXPECT_EQ(run("", &out), 2);
  EXPECT_EQ(run("bake in.glb", &out), 2);  // -o missing
  EXPECT_NE(out.find("--output is required"), std::string::npos) << out;
  EXPECT_EQ(run("frobnicate", &out), 2);
  for (const char* sub : {"inspect", "bake", "fixture"}) {
    EXPECT_EQ(run(std::string(sub) + " --help", &out), 0) << sub;
    EXPECT_NE(out.find("Usage"), std::string::npos) << sub;
  }
}

TEST(Cli, InspectJsonHasExactlyTheDocumentedKeys) {
  const fs::path assets = test::assetsDir();
  if (assets.empty()) GTEST_SKIP() << "../shared/assets is absent";
  std::string out;
  ASSERT_EQ(run("inspect --json " +
                    quoted(assets / "assimp/test/models/glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb"),
                &out),
            0);
  const Json j = Json::parse(out);
  std::vector<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
  EXPECT_EQ(keys, (std::vector<std::string>{"nodes", "meshes", "primitives", "drawCalls", "pipelines", "materials",
                                            "textures", "images", "triangles", "vertices", "extensionsUsed",
                                            "extensionsRequired"}));
  // gltfpack -v on this file: 82 nodes, 29 meshes (34 primitives), 34 materials,
  // 115 draw calls, 121496 triangles.
  EXPECT_EQ(j["nodes"], 82);
  EXPECT_EQ(j["meshes"], 29);
  EXPECT_EQ(j["primitives"], 34);
  EXPECT_EQ(j["materials"], 34);
  EXPECT_EQ(j["drawCalls"], 115);
  EXPECT_EQ(j["triangles"], 121496);
  // Untextured, opaque, single-sided, no vertex colours, skins or morphs: one
  // pipeline variant for all 115 draws.
  EXPECT_EQ(j["pipelines"], 1);
}

TEST(Cli, BadInputIsOneErrorLineWithFileAndPointerAndExitOne) {
  const fs::path dir = test::freshDir("cli_bad");
  test::writeText(
      dir / "scene.gltf",
      R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":4,"uri":"data:application/octet-stream;base64,AAAAAA=="}],
    "bufferViews":[{"buffer":0,"byteLength":4}],"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}]})");
  test::writeText(dir / "out.glb", "old");
  std::string out;
  EXPECT_EQ(run("bake " + quoted(dir / "scene.gltf") + " -o " + quoted(dir / "out.glb"), &out), 1);
  EXPECT_EQ(out, "toonbake: error: scene.gltf: /accessors/0: reads 32 bytes past the end of bufferView 0\n");
  // The failed bake left the existing output alone and created nothing else.
  EXPECT_EQ(test::readBytes(dir / "out.glb"), (std::vector<uint8_t>{'o', 'l', 'd'}));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 2);
  EXPECT_EQ(run("inspect " + quoted(dir / "missing.glb"), &out), 1);
  EXPECT_EQ(out, "toonbake: error: missing.glb: cannot open " + (dir / "missing.glb").string() + "\n");
}

// Hostile sizes are refused from the header and JSON alone: with the address
// space capped at 100 MB, a document claiming 2 and 17 GB gets the bounds
// error, not an allocation failure. (OpenImageIO, whose ~260 shared libraries
// need ~500 MB of address space, is only in the image codec plugin.)
TEST(Cli, HostileSizesAreRefusedBeforeAllocating) {
  const fs::path dir = test::freshDir("cli_hostile");
  test::writeText(
      dir / "count.gltf",
      R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":12,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAA"}],
    "bufferViews":[{"buffer":0,"byteLength":12}],"accessors":[{"bufferView":0,"componentType":5126,"count":268435455,"type":"MAT4"}]})");
  const std::string json = R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":2147483640}]})";
  std::vector<uint8_t> glb = test::makeGlb(json, {1, 2, 3, 4});
  const uint32_t huge = 0x7FFFFFF8u;
  std::memcpy(glb.data() + 12 + 8 + ((json.size() + 3) & ~size_t(3)), &huge, 4);  // the BIN chunk's length
  test::writeBytes(dir / "chunk.glb", glb);
  const std::string cap = "ulimit -v 100000; ";
  std::string out;
  EXPECT_EQ(test::runCommand(cap + kCli + " inspect " + quoted(dir / "count.gltf"), &out), 1);
  EXPECT_EQ(out, "toonbake: error: count.gltf: /accessors/0: reads 17179869108 bytes past the end of bufferView 0\n");
  EXPECT_EQ(test::runCommand(cap + kCli + " inspect " + quoted(dir / "chunk.glb"), &out), 1);
  EXPECT_EQ(out, "toonbake: error: chunk.glb: GLB: chunk 1 length 2147483640 runs past the end of the file\n");
}

// Lantern.gltf's base colour PNG is not in the snapshot: an error naming the
// image, or with --allow-missing-textures a placeholder and a warning.
TEST(Cli, MissingTextureFileIsAnErrorOrAPlaceholderWhenAllowed) {
  const fs::path assets = test::assetsDir();
  if (assets.empty()) GTEST_SKIP() << "../shared/assets is absent";
  const fs::path lantern = assets / "google-draco/testdata/Lantern/glTF/Lantern.gltf";
  const fs::path dir = test::freshDir("cli_missing_texture");
  std::string out;
  EXPECT_EQ(run("bake -q " + quoted(lantern) + " -o " + quoted(dir / "a.glb"), &out), 1);
  EXPECT_EQ(out.rfind("toonbake: error: Lantern.gltf: /images/0/uri: cannot open ", 0), 0u) << out;
  EXPECT_FALSE(fs::exists(dir / "a.glb"));
  EXPECT_EQ(run("bake -q --allow-missing-textures " + quoted(lantern) + " -o " + quoted(dir / "b.glb"), &out), 0)
      << out;
  EXPECT_NE(out.find("toonbake: warning: "), std::string::npos) << out;
  EXPECT_NE(out.find("/images/0/uri: image file Lantern_baseColor.png is missing"), std::string::npos) << out;
  EXPECT_NE(out.find("replaced by a 1x1 placeholder"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(dir / "b.glb"));
}

TEST(Cli, BakeIsDeterministicAndAtomic) {
  const fs::path dir = test::freshDir("cli_bake");
  ASSERT_EQ(run("fixture vr-level -o " + quoted(dir / "level.glb")), 0);
  ASSERT_EQ(run("fixture vr-level -o " + quoted(dir / "level2.glb")), 0);
  EXPECT_EQ(test::readBytes(dir / "level.glb"), test::readBytes(dir / "level2.glb"));
  fs::create_directories(dir / "first");
  fs::create_directories(dir / "second");
  for (const char* ext : {".glb", ".gltf"}) {
    const fs::path a = dir / "first" / (std::string("out") + ext), b = dir / "second" / (std::string("out") + ext);
    ASSERT_EQ(run("bake -q " + quoted(dir / "level.glb") + " -o " + quoted(a)), 0);
    ASSERT_EQ(run("bake -q " + quoted(dir / "level.glb") + " -o " + quoted(b)), 0);
    EXPECT_EQ(test::readBytes(a), test::readBytes(b)) << ext;
    if (std::string(ext) == ".gltf") {
      EXPECT_EQ(test::readBytes(dir / "first/out.bin"), test::readBytes(dir / "second/out.bin"));
    }
  }
  // No temporary files stay behind.
  for (const auto& e : fs::recursive_directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  // A write that cannot happen leaves no file.
  std::string out;
  EXPECT_EQ(run("bake -q " + quoted(dir / "level.glb") + " -o " + quoted(dir / "no/such/dir/x.glb"), &out), 1);
  EXPECT_FALSE(fs::exists(dir / "no"));
  EXPECT_EQ(out.rfind("toonbake: error: ", 0), 0u) << out;
}

TEST(Cli, BakeRestartsWithAHugePageHeapUnlessTheCallerChoseAnother) {
  EXPECT_EQ(hugePageTunables(nullptr), "glibc.malloc.hugetlb=1");
  EXPECT_EQ(hugePageTunables(""), "glibc.malloc.hugetlb=1");
  EXPECT_EQ(hugePageTunables("glibc.malloc.arena_max=2"), "glibc.malloc.arena_max=2:glibc.malloc.hugetlb=1");
  EXPECT_EQ(hugePageTunables("glibc.malloc.hugetlb=0"), "");
  EXPECT_EQ(hugePageTunables("glibc.malloc.arena_max=2:glibc.malloc.hugetlb=2"), "");
  // The heap changes the time, never the bytes: restarted (the default), the
  // caller's own tunable, and no restart give the same file.
  const fs::path dir = test::freshDir("cli_heap");
  ASSERT_EQ(run("fixture vr-level -o " + quoted(dir / "level.glb")), 0);
  ASSERT_EQ(run("bake -q " + quoted(dir / "level.glb") + " -o " + quoted(dir / "restarted.glb")), 0);
  ASSERT_EQ(test::runCommand("GLIBC_TUNABLES=glibc.malloc.hugetlb=0 " + kCli + " bake -q " + quoted(dir / "level.glb") +
                                 " -o " + quoted(dir / "callers.glb")),
            0);
  ASSERT_EQ(test::runCommand("TOONBAKE_HEAP_RESTARTED=1 " + kCli + " bake -q " + quoted(dir / "level.glb") + " -o " +
                                 quoted(dir / "plain.glb")),
            0);
  EXPECT_EQ(test::readBytes(dir / "restarted.glb"), test::readBytes(dir / "callers.glb"));
  EXPECT_EQ(test::readBytes(dir / "restarted.glb"), test::readBytes(dir / "plain.glb"));
}

TEST(Cli, BakeReportHoldsInputOutputFiguresAndTimings) {
  const fs::path dir = test::freshDir("cli_report");
  ASSERT_EQ(run("fixture vr-level -o " + quoted(dir / "level.glb")), 0);
  std::string table;
  ASSERT_EQ(run("bake --no-batching " + quoted(dir / "level.glb") + " -o " + quoted(dir / "out.glb") + " --report " +
                    quoted(dir / "r.json"),
                &table),
            0);
  EXPECT_NE(table.find("drawCalls"), std::string::npos) << table;
  const Json r = Json::parse(test::readBytes(dir / "r.json"));
  EXPECT_GE(r["input"]["figures"]["drawCalls"].get<int>(), 340);
  // Without batching the passes keep every drawn figure (the 60 materials all
  // differ after toon conversion too; inspect counts only LOD0 of a chain);
  // the materials pass adds its two material extensions, cel-lod its two node
  // extensions and the level nodes and meshes (not drawn, so not in
  // drawCalls/triangles/vertices), the quantize pass KHR_mesh_quantization
  // (required: readers without it would misread the integer positions) and,
  // for the unmerged objects' small tiling UV ranges, KHR_texture_transform
  // (required too: the UVs are on its grid).
  Json in = r["input"]["figures"], outFigures = r["output"]["figures"];
  EXPECT_EQ(outFigures["extensionsUsed"],
            Json::parse(R"(["KHR_lights_punctual","KHR_mesh_quantization","KHR_texture_transform","MSFT_lod",)"
                        R"("TOONBAKE_lod","TOONBAKE_materials_toon","VRMC_materials_mtoon"])"));
  EXPECT_EQ(outFigures["extensionsRequired"], Json::array({"KHR_mesh_quantization", "KHR_texture_transform"}));
  EXPECT_GT(outFigures["nodes"].get<int>(), in["nodes"].get<int>());
  EXPECT_GT(outFigures["meshes"].get<int>(), in["meshes"].get<int>());
  for (const char* key : {"extensionsUsed", "extensionsRequired", "nodes", "meshes", "primitives"})
    in.erase(key), outFigures.erase(key);
  EXPECT_EQ(in, outFigures);
  ASSERT_GE(r["timings"].size(), 3u);
  EXPECT_EQ(r["timings"][0]["step"], "load");
  EXPECT_EQ(r["timings"][1]["step"], "materials");
  EXPECT_EQ(r["timings"].back()["step"], "write");
}

// The image codec plugin (OpenImageIO) is dlopen()ed only when an image must
// be decoded: glibc's LD_DEBUG=files lists every object the process loads.
TEST(Cli, BakeLoadsTheImageCodecOnlyForScenesWithImages) {
  const fs::path dir = test::freshDir("cli_image_codec");
  test::writeText(dir / "tri.gltf", R"({"asset":{"version":"2.0"},
    "buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}],
    "bufferViews":[{"buffer":0,"byteLength":36}],
    "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],
    "materials":[{"name":"m","pbrMetallicRoughness":{"baseColorFactor":[1,0,0,1]}}],
    "meshes":[{"primitives":[{"attributes":{"POSITION":0},"material":0}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]})");
  std::string out;
  ASSERT_EQ(
      test::runCommand(
          "LD_DEBUG=files " + kCli + " bake -q " + quoted(dir / "tri.gltf") + " -o " + quoted(dir / "tri.glb"), &out),
      0)
      << out;
  EXPECT_EQ(out.find("imagecodec"), std::string::npos) << out;
  EXPECT_EQ(out.find("OpenImageIO"), std::string::npos) << out;
  // Textured (PNG): checked by stb_image when nothing is resized; a resize
  // needs the codec.
  ASSERT_EQ(run("fixture vr-level -o " + quoted(dir / "level.glb")), 0);
  ASSERT_EQ(
      test::runCommand(
          "LD_DEBUG=files " + kCli + " bake -q " + quoted(dir / "level.glb") + " -o " + quoted(dir / "out.glb"), &out),
      0);
  EXPECT_EQ(out.find("imagecodec"), std::string::npos) << out.substr(0, 2000);
  ASSERT_EQ(test::runCommand("LD_DEBUG=files " + kCli + " bake -q " + quoted(dir / "level.glb") + " -o " +
                                 quoted(dir / "small.glb") + " --max-texture-size 16",
                             &out),
            0);
  EXPECT_NE(out.find("libtoonbake_imagecodec.so [0];  dynamically loaded by"), std::string::npos)
      << out.substr(0, 2000);
}

}  // namespace
}  // namespace toonbake

namespace toonbake {
namespace {

// The bake's table ends with the bytes read and written: for a .gltf the
// document and the buffers and images it names, against the files written.
TEST(Cli, BakeTablePrintsTheFileBytesReadAndWritten) {
  const fs::path dir = test::freshDir("cli_bytes");
  ASSERT_EQ(run("fixture vr-level -o " + quoted(dir / "level.gltf")), 0);
  std::string table;
  ASSERT_EQ(run("bake " + quoted(dir / "level.gltf") + " -o " + quoted(dir / "out.glb"), &table), 0);
  const size_t read = fs::file_size(dir / "level.gltf") + fs::file_size(dir / "level.bin");
  const size_t written = fs::file_size(dir / "out.glb");
  EXPECT_NE(table.find(fmt::format("{:<20}{:>12}{:>12}", "file bytes", read, written)), std::string::npos) << table;
}

}  // namespace
}  // namespace toonbake
