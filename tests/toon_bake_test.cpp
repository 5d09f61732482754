// Every textured model the toon-material issue names, plus the MToon samples,
// baked in-process (load → materials pass with --max-texture-size 256 →
// write) into the build tree's test-output/toon/. Every material must carry
// TOONBAKE_materials_toon with a valid outline mode; the ToonValidator ctest
// step then runs gltf-validator on the outputs (0 errors required).
#include <gtest/gtest.h>

#include <fstream>

#include "material/toon_materials.h"
#include "scene/loader.h"
#include "scene/writer.h"
#include "tests/test_util.h"

namespace toonbake {
namespace {

namespace fs = std::filesystem;

TEST(ToonBake, TexturedModelsCarryTheToonExtensionOnEveryMaterial) {
  const fs::path assets = test::assetsDir();
  if (assets.empty()) GTEST_SKIP() << "../shared/assets is absent";
  const char* files[] = {
      "bevy/assets/models/FlightHelmet/FlightHelmet.gltf",
      "gltf-transform/packages/view/assets/DamagedHelmet.glb",
      "godot-demo-projects/3d/antialiasing/polyhaven/dutch_ship_medium_1k.gltf",
      "google-draco/testdata/CesiumMilkTruck/glTF/CesiumMilkTruck.gltf",
      "google-draco/testdata/KhronosSampleModels/TextureTransformTest/glTF/TextureTransformTest.gltf",
      "google-draco/testdata/glTF/TextureTransformTestWithRequired/TextureTransformTestWithRequired.gltf",
      "google-draco/testdata/glTF/KhrTextureTransformWithFallback/KhrTextureTransformWithFallback.gltf",
      "tinygltf/models/Cube-texture-ext/Cube-textransform.gltf",
      "three-vrm/packages/three-vrm-materials-mtoon/examples/models/cube.gltf",
      "three-vrm/packages/three-vrm-materials-mtoon/examples/models/khr-materials-emissive-strength-test.gltf",
      "vrm-specification/samples/VRMC_materials_mtoon_UV_Animation_Test/vrm/VRMC_materials_mtoon_UV_Animation_Test.vrm",
      "godot-vrm/vrm_samples/Godette_vrm_v4.vrm",
      "vrm-addon-for-blender/tests/resources/vrm/5.2/out/blend/mtoon1_vrm0_gamma.vrm",
      "vrm-addon-for-blender/tests/resources/vrm/5.2/out/blend/multi_uv_vrm1.vrm",
  };
  const fs::path out = test::freshDir("toon");
  ToonOptions options;
  options.maxTextureSize = 256;
  for (const char* rel : files) {
    SCOPED_TRACE(rel);
    Scene scene = loadAsset(assets / rel);
    const size_t materials = scene.materials.size();
    ASSERT_GT(materials, 0u);
    const Json details = convertMaterialsToToon(scene, options);
    EXPECT_EQ(details["materials"], int(materials));
    EXPECT_EQ(details["warnings"].size(), 0u);
    for (const Material& m : scene.materials) {
      ASSERT_TRUE(m.extensions.contains(kToonExtension)) << m.name;
      const std::string mode = m.extensions[kToonExtension]["outline"]["mode"].get<std::string>();
      EXPECT_TRUE(mode == "none" || mode == "screen" || mode == "hull") << mode;
      EXPECT_EQ(m.extensions[kMToonExtension]["specVersion"], "1.0");
    }
    writeAsset(scene, out / (fs::path(rel).stem().string() + ".glb"), WriteOptions{});
  }
  // FlightHelmet: 15 PNGs, 14 of 512x512 → 256x256 (one is 32x32 and stays):
  // the 5 base colours resized in linear light (sRGB), the 9 normal and
  // occlusion-roughness-metal maps as data.
  Scene helmet = loadAsset(assets / files[0]);
  const Json d = convertMaterialsToToon(helmet, options);
  EXPECT_EQ(d["textures"]["decoded"], 15);
  EXPECT_EQ(d["textures"]["resized"], 14);
  int srgb = 0;
  for (const Json& r : d["textures"]["resizedImages"]) {
    EXPECT_EQ(r["to"], Json::parse("[256,256]"));
    srgb += r["space"] == "sRGB";
  }
  EXPECT_EQ(srgb, 5);
}

}  // namespace
}  // namespace toonbake
