// The procedural VR level (fixtures/vr_level.h): its counts are part of the
// contract other tests and benchmarks rely on, so they are pinned exactly.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>
#include <vector>

#include "fixtures/vr_level.h"
#include "scene/scene_ops.h"

namespace toonbake {
namespace {

// Scale-1 numbers of the generator. Change them only together with the
// generator, and say why in the commit.
constexpr size_t kDraws = 375;
constexpr size_t kMaterials = 60;
constexpr size_t kBaseColourVariants = 43;
constexpr size_t kMeshes = 85;
constexpr size_t kNodes = 286;  // 284 per district + camera + light
constexpr size_t kNodesPerDistrict = 284;
constexpr size_t kTriangles = 59174;
constexpr size_t kVertices = 70179;
constexpr size_t kAnimatedNodes = 6;  // fan blades, hanging lamp, door, 2 joints, flag

const Scene& level1() {
  static const Scene scene = makeVrLevel({});
  return scene;
}

size_t drawCalls(const Scene& s) {
  size_t draws = 0;
  forEachDrawnNode(s, [&](int n) {
    const Node& node = s.nodes[size_t(n)];
    if (node.mesh >= 0) draws += s.meshes[size_t(node.mesh)].primitives.size();
  });
  return draws;
}

bool sameRef(const TextureRef& a, const TextureRef& b) {
  return a.texture == b.texture && a.texCoord == b.texCoord && a.scale == b.scale && a.extensions == b.extensions &&
         a.extras == b.extras;
}

// Everything but the name and baseColorFactor.
bool sameButBaseColour(const Material& a, const Material& b) {
  return sameRef(a.baseColorTexture, b.baseColorTexture) && a.metallicFactor == b.metallicFactor &&
         a.roughnessFactor == b.roughnessFactor && sameRef(a.metallicRoughnessTexture, b.metallicRoughnessTexture) &&
         a.pbrExtensions == b.pbrExtensions && a.pbrExtras == b.pbrExtras && a.hasPbr == b.hasPbr &&
         sameRef(a.normalTexture, b.normalTexture) && sameRef(a.occlusionTexture, b.occlusionTexture) &&
         sameRef(a.emissiveTexture, b.emissiveTexture) && a.emissiveFactor == b.emissiveFactor &&
         a.alphaMode == b.alphaMode && a.alphaCutoff == b.alphaCutoff && a.doubleSided == b.doubleSided &&
         a.extensions == b.extensions && a.extras == b.extras;
}

template <typename T>
bool sameBytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

bool sameAttribute(const Attribute& a, const Attribute& b) {
  return a.semantic == b.semantic && a.components == b.components && a.sourceType == b.sourceType &&
         a.sourceNormalized == b.sourceNormalized && sameBytes(a.data, b.data);
}

bool sameAttributes(const std::vector<Attribute>& a, const std::vector<Attribute>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (!sameAttribute(a[i], b[i])) return false;
  return true;
}

bool sameTransform(const Node& a, const Node& b) {
  return a.hasMatrix == b.hasMatrix && a.matrix == b.matrix && a.translation == b.translation &&
         a.rotation == b.rotation && a.scale == b.scale && a.world == b.world;
}

void expectSameScene(const Scene& a, const Scene& b) {
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  for (size_t i = 0; i < a.nodes.size(); ++i) {
    const Node &x = a.nodes[i], &y = b.nodes[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.parent, y.parent);
    EXPECT_EQ(x.children, y.children);
    EXPECT_TRUE(sameTransform(x, y)) << x.name;
    EXPECT_EQ(x.mesh, y.mesh);
    EXPECT_EQ(x.skin, y.skin);
    EXPECT_EQ(x.camera, y.camera);
    EXPECT_EQ(x.light, y.light);
  }
  ASSERT_EQ(a.meshes.size(), b.meshes.size());
  for (size_t i = 0; i < a.meshes.size(); ++i) {
    const Mesh &x = a.meshes[i], &y = b.meshes[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.weights, y.weights);
    ASSERT_EQ(x.primitives.size(), y.primitives.size());
    for (size_t p = 0; p < x.primitives.size(); ++p) {
      const Primitive &u = x.primitives[p], &v = y.primitives[p];
      EXPECT_EQ(u.material, v.material);
      EXPECT_TRUE(sameBytes(u.indices, v.indices)) << x.name;
      EXPECT_TRUE(sameAttributes(u.attributes, v.attributes)) << x.name;
      ASSERT_EQ(u.targets.size(), v.targets.size());
      for (size_t t = 0; t < u.targets.size(); ++t)
        EXPECT_TRUE(sameAttributes(u.targets[t].attributes, v.targets[t].attributes)) << x.name;
    }
  }
  ASSERT_EQ(a.materials.size(), b.materials.size());
  for (size_t i = 0; i < a.materials.size(); ++i) {
    EXPECT_EQ(a.materials[i].name, b.materials[i].name);
    EXPECT_EQ(a.materials[i].baseColorFactor, b.materials[i].baseColorFactor);
    EXPECT_TRUE(sameButBaseColour(a.materials[i], b.materials[i]));
  }
  ASSERT_EQ(a.images.size(), b.images.size());
  for (size_t i = 0; i < a.images.size(); ++i) EXPECT_TRUE(sameBytes(a.images[i].data, b.images[i].data));
  ASSERT_EQ(a.skins.size(), b.skins.size());
  for (size_t i = 0; i < a.skins.size(); ++i) {
    EXPECT_EQ(a.skins[i].joints, b.skins[i].joints);
    EXPECT_TRUE(sameBytes(a.skins[i].inverseBindMatrices, b.skins[i].inverseBindMatrices));
  }
  ASSERT_EQ(a.animations.size(), b.animations.size());
  for (size_t i = 0; i < a.animations.size(); ++i) {
    const Animation &x = a.animations[i], &y = b.animations[i];
    ASSERT_EQ(x.samplers.size(), y.samplers.size());
    for (size_t s = 0; s < x.samplers.size(); ++s) {
      EXPECT_TRUE(sameBytes(x.samplers[s].input, y.samplers[s].input));
      EXPECT_TRUE(sameAttribute(x.samplers[s].output, y.samplers[s].output));
      EXPECT_EQ(x.samplers[s].interpolation, y.samplers[s].interpolation);
    }
    ASSERT_EQ(x.channels.size(), y.channels.size());
    for (size_t c = 0; c < x.channels.size(); ++c) {
      EXPECT_EQ(x.channels[c].node, y.channels[c].node);
      EXPECT_EQ(x.channels[c].path, y.channels[c].path);
    }
  }
}

std::set<int> animatedNodes(const Scene& s) {
  std::set<int> nodes;
  for (const Animation& a : s.animations)
    for (const AnimationChannel& c : a.channels) nodes.insert(c.node);
  return nodes;
}

TEST(VrLevel, DrawCallsAtScaleOne) {
  const size_t draws = drawCalls(level1());
  EXPECT_GE(draws, 340u);
  EXPECT_EQ(draws, kDraws);
}

TEST(VrLevel, PinnedCounts) {
  const Scene& s = level1();
  EXPECT_EQ(s.nodes.size(), kNodes);
  EXPECT_EQ(s.meshes.size(), kMeshes);
  size_t triangles = 0, vertices = 0;
  for (const Mesh& m : s.meshes)
    for (const Primitive& p : m.primitives) {
      triangles += p.indices.size() / 3;
      vertices += p.vertexCount();
    }
  EXPECT_EQ(triangles, kTriangles);
  EXPECT_EQ(vertices, kVertices);
  EXPECT_EQ(s.images.size(), 4u);
  EXPECT_EQ(s.textures.size(), 4u);
  EXPECT_EQ(s.samplers.size(), 1u);
  EXPECT_EQ(s.cameras.size(), 1u);
  ASSERT_EQ(s.lights.size(), 1u);
  EXPECT_EQ(s.lights[0].type, "directional");
  EXPECT_TRUE(s.asset.generator.empty());
  EXPECT_EQ(s.asset.version, "2.0");
}

TEST(VrLevel, Materials) {
  const Scene& s = level1();
  EXPECT_GE(s.materials.size(), 55u);
  EXPECT_EQ(s.materials.size(), kMaterials);
  size_t variants = 0, emissive = 0;
  std::set<float> roughness, metallic;
  for (size_t i = 0; i < s.materials.size(); ++i) {
    const Material& m = s.materials[i];
    EXPECT_FALSE(m.name.empty());
    roughness.insert(m.roughnessFactor);
    metallic.insert(m.metallicFactor);
    if (m.emissiveFactor != std::array<float, 3>{0, 0, 0}) ++emissive;
    for (size_t j = 0; j < s.materials.size(); ++j)
      if (j != i && sameButBaseColour(m, s.materials[j])) {
        ++variants;
        break;
      }
  }
  EXPECT_EQ(variants, kBaseColourVariants);
  EXPECT_GE(emissive, 3u);
  EXPECT_GE(roughness.size(), 10u);
  EXPECT_GE(metallic.size(), 4u);

  // Every material is drawn; textured ones have UVs and a sampler.
  std::vector<int> uses(s.materials.size());
  for (const Mesh& m : s.meshes)
    for (const Primitive& p : m.primitives) {
      ASSERT_GE(p.material, 0);
      ASSERT_LT(size_t(p.material), s.materials.size());
      ++uses[size_t(p.material)];
      const TextureRef& tex = s.materials[size_t(p.material)].baseColorTexture;
      if (tex.texture < 0) continue;
      EXPECT_NE(p.find("TEXCOORD_0"), nullptr) << m.name;
      ASSERT_LT(size_t(tex.texture), s.textures.size());
      EXPECT_GE(s.textures[size_t(tex.texture)].sampler, 0);
    }
  for (size_t i = 0; i < uses.size(); ++i) EXPECT_GT(uses[i], 0) << s.materials[i].name;
  // Textures shared by several materials.
  std::vector<int> texUses(s.textures.size());
  for (const Material& m : s.materials)
    if (m.baseColorTexture.texture >= 0) ++texUses[size_t(m.baseColorTexture.texture)];
  for (int n : texUses) EXPECT_GE(n, 2);
}

TEST(VrLevel, ImagesArePng) {
  const Scene& s = level1();
  const uint8_t signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  for (const Image& img : s.images) {
    EXPECT_EQ(img.mimeType, "image/png");
    ASSERT_GT(img.data.size(), 8u);
    EXPECT_EQ(std::memcmp(img.data.data(), signature, 8), 0) << img.name;
  }
}

TEST(VrLevel, GeometryIsValid) {
  const Scene& s = level1();
  for (const Mesh& m : s.meshes) {
    EXPECT_FALSE(m.name.empty());
    for (const Primitive& p : m.primitives) {
      EXPECT_EQ(p.mode, PrimitiveMode::Triangles);
      ASSERT_TRUE(p.hasIndices);
      ASSERT_EQ(p.indices.size() % 3, 0u);
      const Attribute* pos = p.find("POSITION");
      const Attribute* nrm = p.find("NORMAL");
      const Attribute* uv = p.find("TEXCOORD_0");
      ASSERT_TRUE(pos && nrm && uv) << m.name;
      ASSERT_EQ(pos->components, 3);
      ASSERT_EQ(nrm->components, 3);
      ASSERT_EQ(uv->components, 2);
      const size_t n = p.vertexCount();
      ASSERT_EQ(nrm->count(), n);
      ASSERT_EQ(uv->count(), n);
      for (uint32_t i : p.indices) ASSERT_LT(i, n) << m.name;
      for (size_t v = 0; v < n; ++v) {
        const double x = nrm->data[v * 3], y = nrm->data[v * 3 + 1], z = nrm->data[v * 3 + 2];
        ASSERT_NEAR(std::sqrt(x * x + y * y + z * z), 1.0, 1e-5) << m.name;
      }
      // Counter-clockwise winding agrees with the (outward) normals.
      for (size_t t = 0; t < p.indices.size(); t += 3) {
        const float* a = &pos->data[size_t(p.indices[t]) * 3];
        const float* b = &pos->data[size_t(p.indices[t + 1]) * 3];
        const float* c = &pos->data[size_t(p.indices[t + 2]) * 3];
        const double e1[3] = {double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]};
        const double e2[3] = {double(c[0]) - a[0], double(c[1]) - a[1], double(c[2]) - a[2]};
        const double g[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                             e1[0] * e2[1] - e1[1] * e2[0]};
        const float* nn = &nrm->data[size_t(p.indices[t]) * 3];
        ASSERT_GT(g[0] * nn[0] + g[1] * nn[1] + g[2] * nn[2], 0.0) << m.name << " triangle " << t / 3;
      }
    }
  }
}

TEST(VrLevel, Hierarchy) {
  const Scene& s = level1();
  ASSERT_EQ(s.scenes.size(), 1u);
  EXPECT_EQ(s.defaultScene, 0);
  std::vector<int> roots;
  for (size_t i = 0; i < s.nodes.size(); ++i) {
    const Node& n = s.nodes[i];
    EXPECT_FALSE(n.name.empty());
    if (n.parent < 0) roots.push_back(int(i));
    else {
      const auto& siblings = s.nodes[size_t(n.parent)].children;
      EXPECT_EQ(std::count(siblings.begin(), siblings.end(), int(i)), 1) << n.name;
    }
    for (int c : n.children) EXPECT_EQ(s.nodes[size_t(c)].parent, int(i));
    if (!n.hasMatrix) {
      const auto& q = n.rotation;
      EXPECT_NEAR(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], 1.0, 1e-12) << n.name;
    }
  }
  EXPECT_EQ(s.scenes[0].nodes, roots);
  std::vector<int> seen(s.nodes.size());
  forEachDrawnNode(s, [&](int n) { ++seen[size_t(n)]; });
  for (size_t i = 0; i < seen.size(); ++i) EXPECT_EQ(seen[i], 1) << s.nodes[i].name;

  size_t mirrored = 0, matrices = 0, reused = 0;
  for (const Node& n : s.nodes) {
    if (determinant3x3(n.world) < 0) ++mirrored;
    if (n.hasMatrix) ++matrices;
  }
  EXPECT_EQ(mirrored, 1u);
  EXPECT_EQ(matrices, 1u);
  std::vector<int> meshUses(s.meshes.size());
  for (const Node& n : s.nodes)
    if (n.mesh >= 0) ++meshUses[size_t(n.mesh)];
  for (int u : meshUses) {
    EXPECT_GE(u, 1);
    if (u >= 4) ++reused;
  }
  EXPECT_GE(reused, 8u);  // crates, barrels, lamps, chairs, pillars...
}

TEST(VrLevel, CameraAndLight) {
  const Scene& s = level1();
  size_t cameras = 0, lights = 0;
  for (const Node& n : s.nodes) {
    if (n.camera >= 0) ++cameras;
    if (n.light >= 0) ++lights;
  }
  EXPECT_EQ(cameras, 1u);
  EXPECT_EQ(lights, 1u);
  EXPECT_GT(s.cameras[0].yfov, 0);
  EXPECT_GT(s.cameras[0].zfar, s.cameras[0].znear);
}

TEST(VrLevel, Skin) {
  const Scene& s = level1();
  ASSERT_EQ(s.skins.size(), 1u);
  const Skin& skin = s.skins[0];
  ASSERT_EQ(skin.joints.size(), 4u);
  ASSERT_EQ(skin.inverseBindMatrices.size(), 16u * skin.joints.size());
  for (size_t j = 1; j < skin.joints.size(); ++j)
    EXPECT_EQ(s.nodes[size_t(skin.joints[j])].parent, skin.joints[j - 1]);  // a chain
  for (size_t j = 0; j < skin.joints.size(); ++j) {
    Mat4 ibm;
    for (size_t k = 0; k < 16; ++k) ibm[k] = skin.inverseBindMatrices[j * 16 + k];
    const Mat4 product = multiply(s.nodes[size_t(skin.joints[j])].world, ibm);
    for (size_t k = 0; k < 16; ++k) EXPECT_NEAR(product[k], kIdentity[k], 1e-5);
  }
  size_t skinned = 0;
  for (const Node& n : s.nodes) {
    if (n.skin < 0) continue;
    ++skinned;
    EXPECT_EQ(n.skin, 0);
    EXPECT_EQ(n.parent, -1);
    const Primitive& p = s.meshes[size_t(n.mesh)].primitives[0];
    const Attribute* joints = p.find("JOINTS_0");
    const Attribute* weights = p.find("WEIGHTS_0");
    ASSERT_TRUE(joints && weights);
    EXPECT_EQ(joints->sourceType, ComponentType::UnsignedByte);
    ASSERT_EQ(joints->count(), p.vertexCount());
    ASSERT_EQ(weights->count(), p.vertexCount());
    for (size_t v = 0; v < p.vertexCount(); ++v) {
      double sum = 0;
      for (size_t k = 0; k < 4; ++k) {
        const float j = joints->data[v * 4 + k];
        EXPECT_EQ(j, std::floor(j));
        EXPECT_LT(j, float(skin.joints.size()));
        EXPECT_GE(weights->data[v * 4 + k], 0.0f);
        sum += weights->data[v * 4 + k];
      }
      EXPECT_NEAR(sum, 1.0, 1e-6);
    }
  }
  EXPECT_EQ(skinned, 1u);
  // A joint is animated.
  const std::set<int> animated = animatedNodes(s);
  size_t animatedJoints = 0;
  for (int j : skin.joints) animatedJoints += animated.count(j);
  EXPECT_GE(animatedJoints, 1u);
}

TEST(VrLevel, MorphTargets) {
  const Scene& s = level1();
  int morphMesh = -1;
  size_t morphMeshes = 0;
  for (size_t i = 0; i < s.meshes.size(); ++i)
    for (const Primitive& p : s.meshes[i].primitives)
      if (!p.targets.empty()) {
        ++morphMeshes;
        morphMesh = int(i);
        ASSERT_EQ(p.targets.size(), 2u);
        for (const MorphTarget& t : p.targets) {
          ASSERT_EQ(t.attributes.size(), 2u);
          EXPECT_EQ(t.attributes[0].semantic, "POSITION");
          EXPECT_EQ(t.attributes[1].semantic, "NORMAL");
          for (const Attribute& a : t.attributes) EXPECT_EQ(a.count(), p.vertexCount());
        }
      }
  ASSERT_EQ(morphMeshes, 1u);
  EXPECT_EQ(s.meshes[size_t(morphMesh)].weights.size(), 2u);
  size_t weightChannels = 0;
  for (const Animation& a : s.animations)
    for (const AnimationChannel& c : a.channels)
      if (c.path == "weights") {
        ++weightChannels;
        EXPECT_EQ(s.nodes[size_t(c.node)].mesh, morphMesh);
        const AnimationSampler& sm = a.samplers[size_t(c.sampler)];
        EXPECT_EQ(sm.output.data.size(), sm.input.size() * 2);
      }
  EXPECT_EQ(weightChannels, 1u);
}

TEST(VrLevel, Animations) {
  const Scene& s = level1();
  EXPECT_EQ(animatedNodes(s).size(), kAnimatedNodes);
  bool step = false, linear = false;
  for (const Animation& a : s.animations) {
    EXPECT_FALSE(a.name.empty());
    for (const AnimationChannel& c : a.channels) {
      ASSERT_GE(c.sampler, 0);
      ASSERT_LT(size_t(c.sampler), a.samplers.size());
      ASSERT_GE(c.node, 0);
      ASSERT_LT(size_t(c.node), s.nodes.size());
      const AnimationSampler& sm = a.samplers[size_t(c.sampler)];
      ASSERT_GE(sm.input.size(), 2u);
      for (size_t k = 1; k < sm.input.size(); ++k) EXPECT_LT(sm.input[k - 1], sm.input[k]);
      step |= sm.interpolation == "STEP";
      linear |= sm.interpolation == "LINEAR";
      if (c.path == "rotation") {
        ASSERT_EQ(sm.output.components, 4);
        ASSERT_EQ(sm.output.count(), sm.input.size());
        for (size_t k = 0; k < sm.output.count(); ++k) {
          double len = 0;
          for (size_t i = 0; i < 4; ++i) len += double(sm.output.data[k * 4 + i]) * sm.output.data[k * 4 + i];
          EXPECT_NEAR(len, 1.0, 1e-6);
        }
      } else if (c.path == "translation") {
        ASSERT_EQ(sm.output.components, 3);
        ASSERT_EQ(sm.output.count(), sm.input.size());
      }
    }
  }
  EXPECT_TRUE(step);
  EXPECT_TRUE(linear);
}

TEST(VrLevel, ScaleMultipliesTheLevel) {
  const Scene s3 = makeVrLevel({1, 3});
  EXPECT_EQ(drawCalls(s3), 3 * kDraws);
  EXPECT_EQ(s3.meshes.size(), 3 * kMeshes);
  EXPECT_EQ(s3.nodes.size(), 3 * kNodesPerDistrict + 2);
  EXPECT_EQ(s3.materials.size(), kMaterials);
  EXPECT_EQ(s3.skins.size(), 3u);
  EXPECT_EQ(animatedNodes(s3).size(), 3 * kAnimatedNodes);
  size_t triangles = 0;
  for (const Mesh& m : s3.meshes)
    for (const Primitive& p : m.primitives) triangles += p.indices.size() / 3;
  EXPECT_EQ(triangles, 3 * kTriangles);
}

TEST(VrLevel, SameSeedSameScene) { expectSameScene(level1(), makeVrLevel({})); }

TEST(VrLevel, OtherSeedChangesLayoutNotCounts) {
  const Scene& a = level1();
  const Scene b = makeVrLevel({7, 1});
  EXPECT_EQ(drawCalls(b), kDraws);
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  ASSERT_EQ(a.meshes.size(), b.meshes.size());
  EXPECT_EQ(a.materials.size(), b.materials.size());
  size_t movedNodes = 0, changedPrimitives = 0;
  for (size_t i = 0; i < a.nodes.size(); ++i) {
    EXPECT_EQ(a.nodes[i].name, b.nodes[i].name);
    EXPECT_EQ(a.nodes[i].mesh, b.nodes[i].mesh);
    if (!sameTransform(a.nodes[i], b.nodes[i])) ++movedNodes;
  }
  for (size_t i = 0; i < a.meshes.size(); ++i) {
    ASSERT_EQ(a.meshes[i].primitives.size(), b.meshes[i].primitives.size());
    for (size_t p = 0; p < a.meshes[i].primitives.size(); ++p) {
      const Primitive &u = a.meshes[i].primitives[p], &v = b.meshes[i].primitives[p];
      EXPECT_EQ(u.vertexCount(), v.vertexCount());
      EXPECT_EQ(u.indices.size(), v.indices.size());
      if (!sameAttributes(u.attributes, v.attributes)) ++changedPrimitives;
    }
  }
  EXPECT_GT(movedNodes, 100u);
  EXPECT_GT(changedPrimitives, 0u);
}

}  // namespace
}  // namespace toonbake
