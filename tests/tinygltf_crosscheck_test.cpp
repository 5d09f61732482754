// An independent reader for what we write: tinygltf (Debian's header,
// compiled here with TINYGLTF_ENABLE_DRACO in this one translation unit, as
// docs/design-notes.md prescribes, and without linking Debian's Draco-less libtinygltf)
// opens every round-trip output, plain and Draco, and must see the same
// meshes, counts and, for plain files, the same position values as our
// loader.
// Our headers first: tiny_gltf.h includes nlohmann/json.hpp under hidden
// visibility, which must not become the visibility of our Scene's Json.
#include "scene/error.h"
#include "scene/loader.h"
#include "tests/test_util.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_ENABLE_DRACO
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

namespace toonbake {
namespace {

namespace fs = std::filesystem;

bool keepImageBytes(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int,
                    void*) {
  return true;  // images are not decoded; only geometry is compared
}

std::vector<fs::path> outputs(const fs::path& manifest) {
  std::vector<fs::path> out;
  std::ifstream f(manifest);
  std::string line;
  while (std::getline(f, line))
    if (const size_t tab = line.find('\t'); tab != std::string::npos) out.emplace_back(line.substr(tab + 1));
  return out;
}

// Tightly packed float VEC3 positions as tinygltf sees them.
std::vector<float> positions(const tinygltf::Model& m, int accessorIndex) {
  const tinygltf::Accessor& a = m.accessors[size_t(accessorIndex)];
  std::vector<float> out(a.count * 3, 0.0f);
  if (a.bufferView < 0) return out;
  const tinygltf::BufferView& v = m.bufferViews[size_t(a.bufferView)];
  const size_t stride = v.byteStride ? v.byteStride : 12;
  const unsigned char* base = m.buffers[size_t(v.buffer)].data.data() + v.byteOffset + a.byteOffset;
  for (size_t i = 0; i < a.count; ++i) std::memcpy(&out[i * 3], base + i * stride, 12);
  return out;
}

void crossCheck(const fs::path& manifest, bool draco) {
  const std::vector<fs::path> files = outputs(manifest);
  ASSERT_FALSE(files.empty()) << manifest << " is empty or missing (run the RoundTrip test first)";
  tinygltf::TinyGLTF reader;
  reader.SetImageLoader(keepImageBytes, nullptr);
  size_t checked = 0, dracoPrimitives = 0;
  for (const fs::path& file : files) {
    SCOPED_TRACE(file.filename().string());
    tinygltf::Model model;
    std::string err, warn;
    ASSERT_TRUE(reader.LoadBinaryFromFile(&model, &err, &warn, file.string())) << err;
    const Scene ours = loadAsset(file);
    ASSERT_EQ(model.meshes.size(), ours.meshes.size());
    ASSERT_EQ(model.nodes.size(), ours.nodes.size());
    ASSERT_EQ(model.materials.size(), ours.materials.size());
    ASSERT_EQ(model.animations.size(), ours.animations.size());
    for (size_t m = 0; m < ours.meshes.size(); ++m) {
      ASSERT_EQ(model.meshes[m].primitives.size(), ours.meshes[m].primitives.size());
      for (size_t p = 0; p < ours.meshes[m].primitives.size(); ++p) {
        const tinygltf::Primitive& tp = model.meshes[m].primitives[p];
        const Primitive& op = ours.meshes[m].primitives[p];
        EXPECT_EQ(tp.mode, int(op.mode));
        EXPECT_EQ(tp.attributes.size(), op.attributes.size());
        const auto pos = tp.attributes.find("POSITION");
        if (pos == tp.attributes.end()) continue;
        EXPECT_EQ(model.accessors[size_t(pos->second)].count, op.vertexCount());
        if (op.hasIndices) EXPECT_EQ(model.accessors[size_t(tp.indices)].count, op.indices.size());
        EXPECT_EQ(positions(model, pos->second), op.find("POSITION")->data);
        if (tp.extensions.count("KHR_draco_mesh_compression")) ++dracoPrimitives;
      }
    }
    ++checked;
  }
  std::printf("tinygltf read %zu files (%zu Draco primitives) the same way as toonbake\n", checked, dracoPrimitives);
  if (draco) EXPECT_GT(dracoPrimitives, 500u);
  else EXPECT_EQ(dracoPrimitives, 0u);
}

TEST(TinygltfCrossCheck, ReadsPlainOutputsIdentically) {
  if (test::assetsDir().empty()) GTEST_SKIP() << "../shared/assets is absent: no round-trip outputs";
  crossCheck(fs::path(TOONBAKE_TEST_OUT) / "roundtrip" / "manifest.tsv", false);
}

TEST(TinygltfCrossCheck, DecodesDracoOutputsIdentically) {
  if (test::assetsDir().empty()) GTEST_SKIP() << "../shared/assets is absent: no round-trip outputs";
  crossCheck(fs::path(TOONBAKE_TEST_OUT) / "roundtrip_draco" / "manifest.tsv", true);
}

}  // namespace
}  // namespace toonbake
