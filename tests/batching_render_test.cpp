// Issue 6's acceptance through the runtime (toonbake render / compare on
// lavapipe): the default bake of the VR level looks the same as the original
// from eye-height cameras and while every animation plays, and a copy of the
// level 1e5 m from the origin renders like the one at the origin.
#include <gtest/gtest.h>

#include <filesystem>

#include <unistd.h>

#include "material/image_codec.h"
#include "material/toon_model.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;
using toonbake::Json;
namespace test = toonbake::test;

namespace {

const std::string kCli = TOONBAKE_CLI;

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

Json compare(const fs::path& original, const fs::path& baked, const std::string& extra) {
  std::string out;
  const int rc =
      test::runCommand(kCli + " compare " + q(original) + " " + q(baked) + " --json " + extra + " 2>&1", &out);
  EXPECT_EQ(rc, 0) << out;
  return Json::parse(out.substr(out.find('{')));
}

class BatchingRender : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = test::freshDir("batching_render_" + std::to_string(getpid()));
    ASSERT_EQ(test::runCommand(kCli + " fixture vr-level -o " + q(dir_ / "level.glb")), 0);
    ASSERT_EQ(test::runCommand(kCli + " bake -q " + q(dir_ / "level.glb") + " -o " + q(dir_ / "baked.glb")), 0);
  }
  static fs::path dir_;
};
fs::path BatchingRender::dir_;

}  // namespace

TEST_F(BatchingRender, NoVisibleChangeAlongAnEyeHeightPathWithFewerDraws) {
  const Json j = compare(dir_ / "level.glb", dir_ / "baked.glb", "--camera-path 6 --width 192 --height 192");
  EXPECT_TRUE(j["noVisibleChange"].get<bool>()) << j["difference"].dump();
  EXPECT_LE(j["difference"]["pixelsBeyondTolerancePercent"].get<double>(), 0.5);
  ASSERT_EQ(j["original"]["stats"].size(), 6u);
  for (size_t v = 0; v < 6; ++v) {
    const Json& a = j["original"]["stats"][v];
    const Json& b = j["baked"]["stats"][v];
    EXPECT_LT(b["geometryDraws"].get<int>(), a["geometryDraws"].get<int>()) << v;
    // Materials sampling the same textures share a descriptor set, so the
    // original binds one set per texture (5-6 per view). The baked file adds
    // the families' palette and splits draws over instanced and per-vertex-cel
    // pipelines, each rebinding its sets (measured 10-12 against 5-6): a few
    // binds more against 80-210 draws fewer; all commands together 0.33-0.51x.
    EXPECT_LE(b["descriptorBinds"].get<int>(), 2 * a["descriptorBinds"].get<int>() + 1) << v;
    EXPECT_LT(b["geometryDraws"].get<int>() + b["pipelineBinds"].get<int>() + b["descriptorBinds"].get<int>(),
              0.6 * (a["geometryDraws"].get<int>() + a["pipelineBinds"].get<int>() + a["descriptorBinds"].get<int>()))
        << v;
  }
}

// The fan (LINEAR rotation), the hanging lamp, the door (STEP), the morphing
// flag and the skinned tentacle were left alone by batching, so posed at any
// time the baked level still matches the original.
TEST_F(BatchingRender, EveryAnimationPlaysAsBefore) {
  for (int animation = 0; animation < 5; ++animation)
    for (double t : {0.7, 2.9}) {
      const Json j = compare(dir_ / "level.glb", dir_ / "baked.glb",
                             "--camera-path 2 --width 160 --height 160 --animation " + std::to_string(animation) +
                                 " --time " + std::to_string(t));
      EXPECT_TRUE(j["noVisibleChange"].get<bool>()) << animation << " at " << t << ": " << j["difference"].dump();
    }
}

// Cluster nodes keep a local origin, so the level baked 1e5 m away renders
// like the one at the origin from the same relative camera: the cluster
// translations (~1e5) are kept in double by the runtime and the camera is
// subtracted before anything becomes float. (With float node transforms, 3.5 %
// of these pixels differed: clusters placed to float's 8 mm at 1e5 m.)
TEST_F(BatchingRender, FarFromOriginRendersWithoutJitter) {
  ASSERT_EQ(test::runCommand(kCli + " fixture vr-level --offset 100000,0,0 -o " + q(dir_ / "far.glb")), 0);
  ASSERT_EQ(test::runCommand(kCli + " bake -q " + q(dir_ / "far.glb") + " -o " + q(dir_ / "far_baked.glb")), 0);
  ASSERT_EQ(test::runCommand(kCli + " bake -q " + q(dir_ / "level.glb") + " -o " + q(dir_ / "near_baked.glb")), 0);
  // Pixels with a channel off by more than 8/255 between the two renders.
  auto differingPixels = [&](const std::string& flags, const std::string& name) -> size_t {
    std::string out;
    EXPECT_EQ(test::runCommand(kCli + " render " + q(dir_ / "near_baked.glb") + " -o " +
                                   q(dir_ / (name + "_near.png")) + " " + flags + " --camera 3,1.6,-6,3,1.2,6 2>&1",
                               &out),
              0)
        << out;
    EXPECT_EQ(test::runCommand(kCli + " render " + q(dir_ / "far_baked.glb") + " -o " + q(dir_ / (name + "_far.png")) +
                                   " " + flags + " --camera 100003,1.6,-6,100003,1.2,6 2>&1",
                               &out),
              0)
        << out;
    const toonbake::ImageCodec& codec = toonbake::imageCodec();
    toonbake::DecodedImage a, b;
    std::string error;
    const auto na = test::readBytes(dir_ / (name + "_near.png")), fa = test::readBytes(dir_ / (name + "_far.png"));
    EXPECT_TRUE(codec.decode(na.data(), na.size(), "png", &a, &error)) << error;
    EXPECT_TRUE(codec.decode(fa.data(), fa.size(), "png", &b, &error)) << error;
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    EXPECT_EQ(a.channels, b.channels);
    if (a.pixels.size() != b.pixels.size() || a.pixels.empty()) return SIZE_MAX;
    size_t beyond = 0;
    const size_t pixels = size_t(a.width) * size_t(a.height);
    for (size_t p = 0; p < pixels; ++p) {
      bool off = false;
      for (int c = 0; c < std::min(a.channels, 3); ++c) {
        const size_t i = p * size_t(a.channels) + size_t(c);
        off = off || std::fabs(a.pixels[i] - b.pixels[i]) * 255 > 8;
      }
      beyond += off ? 1 : 0;
    }
    return beyond;
  };
  // Mono, and stereo: the eyes' 64 mm offset is added to the camera-relative
  // eye, so it is not rounded to float's 8 mm steps at 1e5 m either.
  EXPECT_EQ(differingPixels("--width 256 --height 256", "mono"), 0u);
  EXPECT_EQ(differingPixels("--width 128 --height 128 --stereo --stereo-mode instanced", "stereo"), 0u);
}
