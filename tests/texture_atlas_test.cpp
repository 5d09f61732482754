// Texture atlases (material/texture_atlas.cpp) with real PNGs through the
// codec plugin: every remapped UV samples the colour the original texture had
// there, the padding repeats each tile's edge, and what relies on wrapping is
// left alone.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>

#include "material/image_codec.h"
#include "material/toon_materials.h"
#include "tests/test_util.h"

using namespace toonbake;

namespace {

// A w x h RGBA image whose pixel (x, y) encodes (x, y, tag): every texel is unique.
std::vector<float> pattern(int w, int h, int tag) {
  std::vector<float> px(size_t(w) * size_t(h) * 4);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float* p = &px[(size_t(y) * size_t(w) + size_t(x)) * 4];
      p[0] = float(x * 8) / 255.0f;
      p[1] = float(y * 8) / 255.0f;
      p[2] = float(tag * 60) / 255.0f;
      p[3] = 1.0f;
    }
  return px;
}

std::vector<uint8_t> png(int w, int h, int tag) {
  std::vector<uint8_t> bytes;
  std::string error;
  const std::vector<float> px = pattern(w, h, tag);
  EXPECT_TRUE(imageCodec().encode("png", w, h, 4, SampleType::Uint8, px.data(), &bytes, &error)) << error;
  return bytes;
}

DecodedImage decode(const Image& img) {
  DecodedImage d;
  std::string error;
  EXPECT_TRUE(imageCodec().decode(img.data.data(), img.data.size(), "png", &d, &error)) << error;
  return d;
}

std::array<int, 3> texel(const DecodedImage& d, int x, int y) {
  const float* p = &d.pixels[(size_t(y) * size_t(d.width) + size_t(x)) * size_t(d.channels)];
  return {int(std::lround(p[0] * 255)), int(std::lround(p[1] * 255)), int(std::lround(p[2] * 255))};
}

// Five materials with a texture each (image(w, h, i) gives its PNG; by
// default a pattern through the codec), three of which may share an atlas.
Scene texturedScene(const std::function<std::vector<uint8_t>(int, int, int)>& image = png) {
  Scene s;
  const int sizes[5][2] = {{16, 16}, {32, 16}, {8, 8}, {16, 16}, {8, 8}};
  for (int i = 0; i < 5; ++i) {
    Image img;
    img.mimeType = "image/png";
    img.data = image(sizes[i][0], sizes[i][1], i);
    s.images.push_back(img);
    Texture t;
    t.source = i;
    t.sampler = 0;
    s.textures.push_back(t);
    Material m;
    m.name = "crate_" + std::to_string(i);
    m.baseColorTexture.texture = i;
    m.metallicFactor = 0;
    // The fifth samples another texture through an extension: it cannot join.
    if (i == 4) m.extensions = {{"KHR_materials_sheen", {{"sheenColorTexture", {{"index", 0}}}}}};
    s.materials.push_back(m);
    Primitive p;
    // A quad over the texel centres; the fourth material tiles its texture twice.
    const float e = i == 3 ? 2.0f : 1.0f;
    p.attributes.push_back({"POSITION", 3, {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}});
    p.attributes.push_back({"TEXCOORD_0", 2, {0, 0, e, 0, e, e, 0, e}});
    p.indices = {0, 1, 2, 0, 2, 3};
    p.hasIndices = true;
    p.material = i;
    Mesh mesh;
    mesh.primitives.push_back(p);
    s.meshes.push_back(mesh);
    Node n;
    n.mesh = i;
    s.nodes.push_back(n);
  }
  Sampler smp;
  smp.magFilter = 9729;
  smp.minFilter = 9987;
  s.samplers.push_back(smp);
  s.scenes.push_back({"", {0, 1, 2, 3, 4}, {}, {}});
  s.defaultScene = 0;
  ToonOptions o;
  o.dedupImages = false;
  convertMaterialsToToon(s, o);
  return s;
}

}  // namespace

// An atlas larger than maxSize is refused from the images' headers: no
// image is decoded and the codec plugin is not loaded (three 512² PNGs of
// FlightHelmet, checked by stb_image in the toon pass, need 2048² with
// their padding; maxSize 1024). (ctest runs each test in its own process.)
TEST(Atlas, AnAtlasOverMaxSizeIsRefusedWithoutDecodingItsImages) {
  const std::filesystem::path dir = test::assetsDir() / "bevy/assets/models/FlightHelmet";
  if (test::assetsDir().empty()) GTEST_SKIP() << "../shared/assets is absent";
  if (imageCodecLoaded()) GTEST_SKIP() << "the codec was loaded by an earlier test in this process";
  const char* names[5] = {"GlassPlasticMat", "LeatherPartsMat", "LensesMat", "MetalPartsMat", "RubberWoodMat"};
  Scene s = texturedScene([&](int, int, int i) {
    return test::readBytes(dir / ("FlightHelmet_Materials_" + std::string(names[i]) + "_BaseColor.png"));
  });
  AtlasOptions o;
  o.maxSize = 1024;
  const Json r = buildTextureAtlases(s, o);
  EXPECT_EQ(r["atlases"].size(), 0u) << r.dump(1);
  EXPECT_EQ(r["blocked"].value("atlas larger than maxSize", 0), 3) << r.dump(1);
  EXPECT_FALSE(imageCodecLoaded());
}

TEST(Atlas, ThreeTexturesShareOneAtlasAndEveryUvSamplesItsOldTexel) {
  Scene s = texturedScene();
  const Scene before = s;
  const Json r = buildTextureAtlases(s, AtlasOptions{});
  ASSERT_EQ(r["atlases"].size(), 1u) << r.dump(1);
  EXPECT_EQ(r["atlases"][0]["tiles"], 3);
  EXPECT_EQ(r["atlases"][0]["materials"], 3);
  // Padded tiles 32x32, 48x32, 24x24 on shelves, tallest first: at 64 the
  // second and third each need a new shelf (32 + 32 + 24 > 64 rows); at 128
  // all three fit on one.
  EXPECT_EQ(r["atlases"][0]["size"], 128);
  EXPECT_EQ(r["blocked"], Json::parse(R"j({"UVs outside [0,1] (relies on wrapping)":1,"other textures":1})j"));
  // Materials: the atlas one, the tiling one and the sheen one; textures and
  // images: the atlas, the tiling one's, the sheen one's and texture 0 that
  // its sheen still samples.
  ASSERT_EQ(s.materials.size(), 3u);
  ASSERT_EQ(s.textures.size(), 4u);
  ASSERT_EQ(s.images.size(), 4u);
  const Material& atlasMaterial = s.materials[0];
  EXPECT_EQ(atlasMaterial.extensions[kToonExtension]["key"],
            canonicalKeyOfJson(atlasMaterial.extensions[kToonExtension]));
  EXPECT_EQ(atlasMaterial.extensions[kToonExtension]["shadeTexture"]["index"], atlasMaterial.baseColorTexture.texture);
  const Texture& atlasTexture = s.textures[size_t(atlasMaterial.baseColorTexture.texture)];
  EXPECT_EQ(s.samplers[size_t(atlasTexture.sampler)].wrapS, 33071);
  const DecodedImage atlas = decode(s.images[size_t(atlasTexture.source)]);
  EXPECT_EQ(atlas.width, 128);

  for (int i = 0; i < 3; ++i) {
    const Primitive& was = before.meshes[size_t(i)].primitives[0];
    const Primitive& now = s.meshes[size_t(i)].primitives[0];
    EXPECT_EQ(now.material, 0);
    const DecodedImage original = decode(before.images[size_t(i)]);
    // Texel centres along the quad's diagonal and its corners map to the same colour.
    for (double f : {0.0, 0.26, 0.5, 0.74, 0.999}) {
      const double u = f, v = 1 - f;
      // Interpolate the remapped UV like the rasterizer would (the map is affine).
      const float* a = now.find("TEXCOORD_0")->data.data();
      const float* o = was.find("TEXCOORD_0")->data.data();
      const double su = (a[2] - a[0]) / (o[2] - o[0]), tu = a[0] - su * o[0];
      const double sv = (a[5] - a[3]) / (o[5] - o[3]), tv = a[3] - sv * o[3];
      const int ax = int(std::floor((su * u + tu) * atlas.width)), ay = int(std::floor((sv * v + tv) * atlas.height));
      const int ox = std::min(int(std::floor(u * original.width)), original.width - 1);
      const int oy = std::min(int(std::floor(v * original.height)), original.height - 1);
      EXPECT_EQ(texel(atlas, ax, ay), texel(original, ox, oy)) << "material " << i << " at " << f;
    }
    // Edge dilation: 8 texels left of the tile's left edge repeat column 0.
    const float* a = now.find("TEXCOORD_0")->data.data();
    const int left = int(std::lround(double(a[0]) * atlas.width)), top = int(std::lround(double(a[1]) * atlas.height));
    for (int k = 1; k <= 8; ++k) EXPECT_EQ(texel(atlas, left - k, top), texel(original, 0, 0)) << k;
  }
  // The tiling material kept its own texture and UVs.
  EXPECT_EQ(s.meshes[3].primitives[0].find("TEXCOORD_0")->data,
            before.meshes[3].primitives[0].find("TEXCOORD_0")->data);
  EXPECT_EQ(s.images[size_t(s.textures[size_t(s.materials[1].baseColorTexture.texture)].source)].data,
            before.images[3].data);

  // Deterministic: the same scene gives the same atlas bytes.
  Scene again = texturedScene();
  buildTextureAtlases(again, AtlasOptions{});
  EXPECT_EQ(again.images[size_t(atlasTexture.source)].data, s.images[size_t(atlasTexture.source)].data);
}
