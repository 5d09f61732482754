// The asset-yard fixture (fixtures/asset_yard.h) on three real assets: a
// ground, a node-animated truck and a skinned, animated fox. Every copy's
// indices must land in the yard's own objects, the loader must take the yard
// back, and the same options must give the same bytes.
#include <gtest/gtest.h>

#include "fixtures/asset_yard.h"
#include "scene/inspect.h"
#include "scene/loader.h"
#include "scene/writer.h"
#include "tests/test_util.h"

namespace toonbake {
namespace {

namespace fs = std::filesystem;

AssetYardOptions yardOptions() {
  const fs::path a = test::assetsDir();
  AssetYardOptions o;
  o.assets = {a / "bevy/assets/models/terrain/Mountains.gltf",
              a / "google-draco/testdata/CesiumMilkTruck/glTF/CesiumMilkTruck.gltf",
              a / "google-draco/testdata/Fox/glTF/Fox.gltf"};
  o.copies = 3;
  return o;
}

bool assetsPresent(const AssetYardOptions& o) {
  for (const fs::path& p : o.assets)
    if (!fs::exists(p)) return false;
  return true;
}

TEST(AssetYard, CopiesEveryPropWithItsOwnNodesSkinsAndAnimations) {
  const AssetYardOptions o = yardOptions();
  if (!assetsPresent(o)) GTEST_SKIP() << "needs ../shared/assets";
  const Scene ground = loadAsset(o.assets[0]), truck = loadAsset(o.assets[1]), fox = loadAsset(o.assets[2]);
  const Scene yard = makeAssetYard(o);
  // One placement node per copy, the ground once.
  EXPECT_EQ(yard.nodes.size(), ground.nodes.size() + 1 + 3 * (truck.nodes.size() + 1 + fox.nodes.size() + 1));
  EXPECT_EQ(yard.scenes.size(), 1u);
  EXPECT_EQ(yard.scenes[0].nodes.size(), 7u);
  // Shared: meshes, materials and images once per asset.
  EXPECT_EQ(yard.meshes.size(), ground.meshes.size() + truck.meshes.size() + fox.meshes.size());
  EXPECT_EQ(yard.materials.size(), ground.materials.size() + truck.materials.size() + fox.materials.size());
  EXPECT_EQ(yard.images.size(), ground.images.size() + truck.images.size() + fox.images.size());
  // Own: skins and animations per copy.
  EXPECT_EQ(yard.skins.size(), 3 * fox.skins.size());
  EXPECT_EQ(yard.animations.size(), 3 * (truck.animations.size() + fox.animations.size()));
  const InspectFigures g = inspectScene(ground), t = inspectScene(truck), f = inspectScene(fox),
                       y = inspectScene(yard);
  EXPECT_EQ(y.drawCalls, g.drawCalls + 3 * (t.drawCalls + f.drawCalls));
  EXPECT_EQ(y.triangles, g.triangles + 3 * (t.triangles + f.triangles));
  // Each fox copy's skin names joints of that copy only.
  for (size_t s = 0; s < yard.skins.size(); ++s)
    for (int j : yard.skins[s].joints) {
      int root = j;
      while (yard.nodes[size_t(root)].parent >= 0) root = yard.nodes[size_t(root)].parent;
      EXPECT_EQ(yard.nodes[size_t(root)].name, "Fox_" + std::to_string(s)) << "skin " << s;
    }
}

TEST(AssetYard, WritesTheSameBytesAndLoadsBack) {
  const AssetYardOptions o = yardOptions();
  if (!assetsPresent(o)) GTEST_SKIP() << "needs ../shared/assets";
  const fs::path dir = test::freshDir("asset_yard");
  writeAsset(makeAssetYard(o), dir / "a.glb", WriteOptions{});
  writeAsset(makeAssetYard(o), dir / "b.glb", WriteOptions{});
  EXPECT_EQ(test::readBytes(dir / "a.glb"), test::readBytes(dir / "b.glb"));
  const Scene back = loadAsset(dir / "a.glb");
  EXPECT_EQ(inspectScene(back).drawCalls, inspectScene(makeAssetYard(o)).drawCalls);
  AssetYardOptions other = o;
  other.seed = 2;
  writeAsset(makeAssetYard(other), dir / "c.glb", WriteOptions{});
  EXPECT_NE(test::readBytes(dir / "a.glb"), test::readBytes(dir / "c.glb"));
}

}  // namespace
}  // namespace toonbake
