// The GPU-driven path (renderer_impl.h "The GPU-driven path"): set-up of the
// shared vertex pools, the object table, the indirect draw slots and their
// groups, the culling compute pass; then per frame the culling uniform, the
// dispatch, one indirect draw per group, the blended slots on the CPU, and
// what the culling pass counted.
//
// Slots are made once for every LOD distance band an object can be drawn at,
// so the GPU chooses the level by turning slots on: nothing is compacted or
// re-ordered on the GPU, and the draws keep the order the set-up gave them.
#include <algorithm>
#include <cstring>
#include <map>
#include <set>
#include <tuple>

#include "frame_types.h"
#include "renderer_impl.h"
#include "view_math.h"

namespace toonbake::rt {
namespace {

const uint32_t kCullComp[] = {
#include "cull.comp.inc"
};

constexpr float kFarBand = 3.0e38f;  // a band with no end
constexpr VkDeviceSize kCommandStride = sizeof(VkDrawIndexedIndirectCommand);

VkDeviceSize align16(VkDeviceSize v) { return (v + 15) & ~VkDeviceSize(15); }

// The texture slots of a material, in MaterialData.textures order.
std::array<const TextureSlot*, 4> textureSlots(const ToonMaterial& m) {
  return {&m.baseColorTexture, &m.shadeTexture, &m.shadeOcclusionTexture, &m.emissiveTexture};
}

// One distance band of a drawn node: which node's geometry it draws, over
// which LOD distances, and whether it shades per vertex there.
struct Band {
  int levelNode;
  float from, to;
  bool vertexCel;
};

// The CPU path's choice (lodLevel, chooseLod) as distance bands: level k is
// drawn from its switch distance up to the nearest switch distance of a later
// level, cel-shaded per vertex from its vertexCelDistance on.
std::vector<Band> lodBands(const BakedScene& scene, int n) {
  const Node& node = scene.nodes[size_t(n)];
  if (!node.lod) return {{n, -1.0f, kFarBand, false}};
  std::vector<Band> bands;
  const auto& levels = node.lod->levels;
  for (size_t k = 0; k < levels.size(); ++k) {
    const int ln = k == 0 ? n : levels[k].node;
    const float from = k == 0 ? -1.0f : levels[k].switchDistance;
    float to = kFarBand;
    for (size_t j = k + 1; j < levels.size(); ++j) to = std::min(to, levels[j].switchDistance);
    if (from >= to) continue;  // never chosen
    const std::optional<float>& cel = levels[k].vertexCelDistance;
    if (!cel || *cel >= to) {
      bands.push_back({ln, from, to, false});
    } else if (*cel <= from) {
      bands.push_back({ln, from, to, true});
    } else {
      bands.push_back({ln, from, *cel, false});
      bands.push_back({ln, *cel, to, true});
    }
  }
  return bands;
}

// A slot before it has its place in the shared buffers.
struct PendingSlot {
  PipelineKey key;
  bool hull = false;
  bool mirrored = false;  // drawn with its triangles' winding reversed (the pipelines' front face is fixed)
  size_t primitive = 0;  // into Renderer::Impl::primitives
  gpu::CullSlot box{};
  gpu::uvec4 ids{};
  glm::vec3 origin{};
  int objectKey = -1;  // (node, instance) ordinal: the first slot of each counts the object
  int bandKey = -1;    // (node, instance, band) ordinal
};

// The vertex pool a pipeline draws from, one per vertex layout: skinned or
// not, textured or not, hull or not (bit 0, 1, 2). A pool holds only the
// bindings its pipelines read, so no stream is padded out for primitives
// that never read it (UVs of untextured ones, outline normals of all but hulls).
uint32_t poolOf(const PipelineKey& key) {
  return (key.skinned ? 1u : 0u) | (key.textured ? 2u : 0u) | (key.kind == PipelineKind::Hull ? 4u : 0u);
}

// Whether pool `pool`'s pipelines read binding `b`.
bool poolReads(uint32_t pool, uint32_t b) {
  const bool skinned = pool & 1u, textured = pool & 2u, hull = pool & 4u;
  switch (b) {
    case kPosition: return true;
    case kJoints:
    case kWeights: return skinned;
    case kOutlineNormal: return hull;
    case kTexcoord: return textured && !hull;
    default: return !hull;  // normal, _CEL_NDOTL, colour, _TOON_RIM
  }
}

}  // namespace

std::string Renderer::Impl::gpuDrivenRefusalReason() const {
  if (!vk.gpuDrivenFeatures) return "the device lacks multiDrawIndirect or drawIndirectFirstInstance";
  std::set<std::tuple<int, int, bool>> distinct;  // image, sampler, read as data (occlusion)
  for (const ToonMaterial& m : scene.materials) {
    const auto slots = textureSlots(m);
    for (size_t k = 0; k < 4; ++k)
      if (slots[k]->texture >= 0) {
        const Texture& t = scene.textures[size_t(slots[k]->texture)];
        if (t.image >= 0) distinct.insert({t.image, t.sampler, k == 2});
      }
  }
  if (distinct.size() > GPU_MAX_TEXTURES)
    return std::to_string(distinct.size()) + " distinct textures, more than the " +
           std::to_string(GPU_MAX_TEXTURES) + " one array holds";
  return "";
}

void Renderer::Impl::setupGpuDriven(const std::vector<uint8_t>& geometryBytes) {
  GpuDrivenState& g = *gpu;
  VkDevice d = vk.device;

  // The anchor: the drawn scene's box centre, in double. Object and view
  // matrices are relative to it, so the object table is written once and a
  // level far from the world origin keeps its float precision.
  glm::dvec3 lo(INFINITY), hi(-INFINITY);
  for (int n : drawn) {
    Vec3 a, b;
    if (!nodeLocalBounds(scene, n, a, b)) continue;
    glm::vec3 wlo(INFINITY), whi(-INFINITY);
    growByTransformedBox(toGlm(world[size_t(n)]), toGlm(a), toGlm(b), wlo, whi);
    lo = glm::min(lo, glm::dvec3(wlo));
    hi = glm::max(hi, glm::dvec3(whi));
  }
  if (lo.x <= hi.x) g.anchor = (lo + hi) * 0.5;

  // One texture array: every distinct (view, sampler) a material samples;
  // MaterialData.textures becomes entry + 1 (0: absent, as before).
  const size_t defaultSampler = samplers.size() - 2;
  std::map<std::pair<VkImageView, VkSampler>, uint32_t> entries;
  std::vector<VkDescriptorImageInfo> textureInfos;
  for (size_t m = 0; m < scene.materials.size(); ++m) {
    const auto slots = textureSlots(scene.materials[m]);
    uint32_t* ids[4] = {&materialData[m].textures.x, &materialData[m].textures.y, &materialData[m].textures.z,
                        &materialData[m].textures.w};
    for (size_t k = 0; k < 4; ++k) {
      if (*ids[k] == 0) continue;
      const Texture& t = scene.textures[size_t(slots[k]->texture)];
      VkImageView view = (k == 2 ? dataImages : textureImages)[size_t(t.image)].view;
      if (view == VK_NULL_HANDLE) view = textureImages.back().view;
      VkSampler sampler = t.sampler >= 0 ? samplers[size_t(t.sampler)] : samplers[defaultSampler];
      auto [it, added] = entries.try_emplace({view, sampler}, uint32_t(textureInfos.size()));
      if (added) textureInfos.push_back({sampler, view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL});
      *ids[k] = it->second + 1;
    }
  }
  g.textureCount = uint32_t(textureInfos.size());
  while (textureInfos.size() < GPU_MAX_TEXTURES)  // unused entries: the white stand-in
    textureInfos.push_back({samplers[defaultSampler], textureImages.back().view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL});
  std::memcpy(materialBuffer.mapped, materialData.data(), materialData.size() * sizeof(gpu::MaterialData));

  // Objects (node instances per band level) and their slots, in scene order.
  std::vector<gpu::InstanceData> objects;
  std::vector<PendingSlot> pending;
  int objectKeys = 0, bandKeys = 0;
  for (int n : drawn) {
    const Node& node = scene.nodes[size_t(n)];
    const glm::dmat4 w = toGlm(world[size_t(n)]);
    const bool skinned = node.skin >= 0;
    const glm::vec3 lodCentre =
        node.lod ? glm::vec3(glm::dvec3(transformToFloat(w, toGlm(node.lod->center))) - g.anchor) : glm::vec3(0);
    const std::vector<Band> bands = lodBands(scene, n);
    const size_t instances = std::max<size_t>(1, node.instances.size());
    const int firstObjectKey = objectKeys;
    objectKeys += int(instances);
    for (const Band& band : bands) {
      const Node& level = scene.nodes[size_t(band.levelNode)];
      const Mesh& mesh = scene.meshes[size_t(level.mesh)];
      const auto morphed = morphedFirstPrimitive.find(band.levelNode);
      const size_t firstPrimitive =
          morphed != morphedFirstPrimitive.end() ? morphed->second : meshFirstPrimitive[size_t(level.mesh)];
      // A level's own instances, as the CPU path draws them (the bake gives levels the node's).
      const size_t levelInstances = std::max<size_t>(1, level.instances.size());
      Vec3 meshLo{}, meshHi{};
      const bool bounded = nodeLocalBounds(scene, band.levelNode, meshLo, meshHi);
      for (size_t i = 0; i < levelInstances; ++i) {
        const glm::dmat4 m =
            level.instances.empty() ? w : product(w, glm::dmat4(toGlm(level.instances[i])));
        const glm::mat4 rel = cameraRelative(m, g.anchor);
        const uint32_t object = uint32_t(objects.size());
        objects.push_back({toGpu(rel), toGpu(normalMatrix(glm::mat4(m)))});
        // The box: the node's (as the CPU path culls it), or per instance its mesh's.
        glm::vec3 blo(-kFarBand), bhi(kFarBand);
        if (bounded) {
          glm::vec3 a(INFINITY), b(-INFINITY);
          if (level.instances.empty()) {
            a = toGlm(meshLo);
            b = toGlm(meshHi);
          } else {
            for (const Primitive& p : mesh.primitives) {
              growMin(a, toGlm(p.boundsMin));
              growMax(b, toGlm(p.boundsMax));
            }
          }
          blo = glm::vec3(INFINITY);
          bhi = glm::vec3(-INFINITY);
          growByTransformedBox(rel, a, b, blo, bhi);
        }
        const bool mirrored = isMirrored(glm::mat4(m));
        const int objectKey = firstObjectKey + int(std::min(i, instances - 1));
        const int bandKey = bandKeys++;
        for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
          const size_t prim = firstPrimitive + pi;
          const GpuPrimitive& gp = primitives[prim];
          if (!gp.triangles || gp.elementCount == 0) continue;
          const int mi = materialIndex(mesh.primitives[pi].material);
          const gpu::MaterialData& md = materialData[size_t(mi)];
          const bool doubleSided = mi < int(scene.materials.size()) && scene.materials[size_t(mi)].doubleSided;
          PendingSlot s;
          s.primitive = prim;
          s.key.alphaMode = uint8_t(md.flags.y);
          s.key.kind = md.flags.y == 2 ? PipelineKind::Blend : PipelineKind::Toon;
          s.key.textured = materialTextured[size_t(mi)];
          s.key.vertexCel = band.vertexCel;
          s.key.skinned = skinned && gp.present(kJoints);
          s.key.doubleSided = doubleSided;
          s.mirrored = mirrored;
          s.box.boundsMin = {blo.x, blo.y, blo.z, band.from};
          s.box.boundsMax = {bhi.x, bhi.y, bhi.z, band.to};
          s.box.lodCentre = {lodCentre.x, lodCentre.y, lodCentre.z, 0};
          s.box.draw = {gp.elementCount / 3, skinned ? uint32_t(CULL_SLOT_NEVER_CULLED) : 0u, 0, 0};
          s.ids = {uint32_t(mi), gp.present(kCelNdotL) ? DRAW_CEL_NDOTL : 0u, s.key.skinned ? jointBase.at(n) : 0u,
                   object};
          s.origin = glm::vec3(rel[3]);
          s.objectKey = objectKey;
          s.bandKey = bandKey;
          pending.push_back(s);
          if ((md.flags.x == 2 || md.flags.x == 3) && md.flags.y != 2 && gp.present(kOutlineNormal)) {
            PendingSlot h = s;
            h.hull = true;
            h.key = PipelineKey{};  // culls front faces: only the inverted shell's back faces show
            h.key.kind = PipelineKind::Hull;
            h.key.skinned = s.key.skinned;
            h.box.draw.y |= CULL_SLOT_HULL;
            pending.push_back(h);
          }
        }
      }
    }
  }

  // Blended slots are drawn in back-to-front order, one indirect draw per run
  // of the same pipeline: so that runs do not alternate, every blended slot of
  // a pool uses one pipeline. Textured if any is (an untextured material
  // samples nothing there), no face culling (a single-sided material drops
  // back faces in the fragment stage), per-vertex cel chosen per draw.
  bool anyTexturedBlend = false;
  for (const PendingSlot& s : pending) anyTexturedBlend |= s.key.kind == PipelineKind::Blend && s.key.textured;
  for (PendingSlot& s : pending) {
    if (s.key.kind != PipelineKind::Blend) continue;
    if (s.key.vertexCel) s.ids.y |= DRAW_VERTEX_CEL;
    if (!s.key.doubleSided) s.ids.y |= DRAW_CULL_BACK;
    s.key.textured = anyTexturedBlend;
    s.key.vertexCel = false;
    s.key.doubleSided = true;
  }

  // Group order: opaque and mask, then hulls (the CPU path's pass order), each by
  // pipeline state; a stable sort keeps scene order inside a group. Blended
  // slots go last: they are drawn one by one, sorted per frame.
  std::stable_sort(pending.begin(), pending.end(), [](const PendingSlot& a, const PendingSlot& b) {
    const int ra = a.key.kind == PipelineKind::Blend ? 2 : a.hull ? 1 : 0;
    const int rb = b.key.kind == PipelineKind::Blend ? 2 : b.hull ? 1 : 0;
    if (ra != rb) return ra < rb;
    return ra != 2 && a.key < b.key;
  });

  // The vertex pools: per pool, each distinct vertex set (the tuple of its
  // stream offsets: LOD levels over LOD0's streams are one set) at one base.
  struct PoolBuild {
    std::map<std::vector<VkDeviceSize>, int32_t> base;  // vertex set → base vertex
    std::vector<size_t> sets;                           // a primitive per set, in base order
    uint32_t vertices = 0, maxVertices = 0;
    bool present[kBindingCount] = {};
  } build[kGpuPools];
  auto setKey = [&](const GpuPrimitive& p) { return std::vector<VkDeviceSize>(p.offsets, p.offsets + kBindingCount); };
  for (const PendingSlot& s : pending) {
    PoolBuild& b = build[poolOf(s.key)];
    const GpuPrimitive& p = primitives[s.primitive];
    auto [it, added] = b.base.try_emplace(setKey(p), int32_t(b.vertices));
    if (!added) continue;
    b.sets.push_back(s.primitive);
    b.vertices += p.vertexCount;
    b.maxVertices = std::max(b.maxVertices, p.vertexCount);
    for (uint32_t k = 0; k < kBindingCount; ++k) b.present[k] |= p.present(Binding(k)) && poolReads(poolOf(s.key), k);
  }
  // (pool, primitive, mirrored) → first index: a mirrored object's triangles are stored once more, reversed.
  std::map<std::tuple<uint32_t, size_t, bool>, uint32_t> firstIndexOf;
  for (uint32_t pi = 0; pi < kGpuPools; ++pi) {
    PoolBuild& b = build[pi];
    GpuVertexPool& vertexPool = g.pools[pi];
    std::vector<uint8_t> bytes;
    for (uint32_t k = 0; k < kBindingCount; ++k) {
      vertexPool.bindingOffset[k] = kAbsent;
      if (!b.present[k]) continue;
      const uint32_t stride = streamFormats[k].stride;
      vertexPool.bindingOffset[k] = align16(bytes.size());
      bytes.resize(size_t(vertexPool.bindingOffset[k]) + size_t(b.vertices) * stride, 0);
      // An absent stream reads as the CPU path's constants: zeros, ones for COLOR_0.
      for (size_t si : b.sets) {
        const GpuPrimitive& p = primitives[si];
        uint8_t* at = bytes.data() + vertexPool.bindingOffset[k] + size_t(b.base.at(setKey(p))) * stride;
        const size_t size = size_t(p.vertexCount) * stride;
        if (p.present(Binding(k))) {
          std::memcpy(at, geometryBytes.data() + p.offsets[k], size);
        } else if (k == kColor) {
          if (onesAreBytes(Binding(k))) {
            std::memset(at, 0xFF, size);
          } else {
            const float one = 1.0f;
            for (size_t e = 0; e < size / 4; ++e) std::memcpy(at + e * 4, &one, 4);
          }
        }
      }
    }
    vertexPool.indexType = b.maxVertices <= 65536 ? VK_INDEX_TYPE_UINT16 : VK_INDEX_TYPE_UINT32;
    const size_t indexSize = vertexPool.indexType == VK_INDEX_TYPE_UINT16 ? 2 : 4;
    // The indices in a buffer of their own, from offset 0: lavapipe's indexed
    // indirect draws read wrong indices from an index buffer bound at an offset
    // (Mesa 22.3; direct draws of the same binding are right).
    std::vector<uint8_t> indexBytes;
    for (const PendingSlot& s : pending) {
      if (poolOf(s.key) != pi || firstIndexOf.count({pi, s.primitive, s.mirrored})) continue;
      const GpuPrimitive& p = primitives[s.primitive];
      firstIndexOf[{pi, s.primitive, s.mirrored}] = uint32_t(indexBytes.size() / indexSize);
      const size_t at = indexBytes.size();
      indexBytes.resize(at + size_t(p.elementCount) * indexSize);
      for (uint32_t e = 0; e < p.elementCount; ++e) {
        // Mirrored: each triangle's last two corners swapped.
        const uint32_t source = s.mirrored && e % 3 != 0 ? (e % 3 == 1 ? e + 1 : e - 1) : e;
        uint32_t v = source;  // no index buffer: the vertices in order
        if (p.indexOffset != kAbsent) {
          if (p.indexType == VK_INDEX_TYPE_UINT16) {
            uint16_t x;
            std::memcpy(&x, geometryBytes.data() + p.indexOffset + size_t(source) * 2, 2);
            v = x;
          } else {
            std::memcpy(&v, geometryBytes.data() + p.indexOffset + size_t(source) * 4, 4);
          }
        }
        if (indexSize == 2) {
          const uint16_t x = uint16_t(v);
          std::memcpy(&indexBytes[at + size_t(e) * 2], &x, 2);
        } else {
          std::memcpy(&indexBytes[at + size_t(e) * 4], &v, 4);
        }
      }
    }
    vertexPool.vertices = vk.uploadBuffer(bytes, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
    vertexPool.indices = vk.uploadBuffer(indexBytes, VK_BUFFER_USAGE_INDEX_BUFFER_BIT);
  }

  // Slots, commands and groups; blended slots after the indirect ones.
  std::vector<gpu::CullSlot> slots;
  std::vector<VkDrawIndexedIndirectCommand> commands;
  std::vector<gpu::uvec4> drawIds;
  std::set<int> countedObjects, countedBands;
  for (const PendingSlot& s : pending) {
    const GpuPrimitive& p = primitives[s.primitive];
    const uint32_t poolIndex = poolOf(s.key);
    const uint32_t slot = uint32_t(drawIds.size());
    const VkDrawIndexedIndirectCommand command{p.elementCount, 0, firstIndexOf.at({poolIndex, s.primitive, s.mirrored}),
                                               build[poolIndex].base.at(setKey(p)), slot};
    drawIds.push_back(s.ids);
    if (s.key.kind == PipelineKind::Blend) {
      g.blend.push_back({s.key, command, s.box, s.origin});
      continue;
    }
    gpu::CullSlot box = s.box;
    if (countedObjects.insert(s.objectKey).second) box.draw.y |= CULL_SLOT_FIRST_OF_OBJECT;
    if (countedBands.insert(s.bandKey).second) box.draw.y |= CULL_SLOT_FIRST_OF_BAND;
    slots.push_back(box);
    commands.push_back(command);
    if (g.groups.empty() || !(g.groups.back().key == s.key)) g.groups.push_back({s.key, slot, 0});
    ++g.groups.back().slotCount;
  }
  commands.resize(commands.size() + g.blend.size());  // written per frame in blend order
  g.slotCount = uint32_t(slots.size());

  auto storage = [&](const void* data, size_t bytes, VkBufferUsageFlags extra = 0) {
    Buffer b = vk.createBuffer(std::max<size_t>(bytes, 16), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | extra, true);
    if (data) std::memcpy(b.mapped, data, bytes);
    return b;
  };
  g.objects = storage(objects.data(), objects.size() * sizeof(gpu::InstanceData));
  g.drawIds = storage(drawIds.data(), drawIds.size() * sizeof(gpu::uvec4));
  g.slots = storage(slots.data(), slots.size() * sizeof(gpu::CullSlot));
  g.commands = storage(commands.data(), commands.size() * kCommandStride, VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT);
  g.cullStats = storage(nullptr, sizeof(gpu::CullStats), VK_BUFFER_USAGE_TRANSFER_DST_BIT);
  g.cullFrame = vk.createBuffer(sizeof(gpu::CullFrame), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT, true);

  // Descriptors: the geometry pipelines' frame set (the CPU path's bindings
  // plus the slots' ids), the texture array, the culling pass's set.
  auto layout = [&](const std::vector<VkDescriptorSetLayoutBinding>& b) { return vk.createDescriptorSetLayout(b); };
  const VkShaderStageFlags vf = VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;
  g.frameLayout = layout({{0, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1, vf, nullptr},
                          {1, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, vf, nullptr},
                          {2, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_VERTEX_BIT, nullptr},
                          {3, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_VERTEX_BIT, nullptr},
                          {4, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_VERTEX_BIT, nullptr}});
  g.textureLayout = layout(
      {{0, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, GPU_MAX_TEXTURES, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr}});
  g.cullLayout = layout({{0, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr},
                         {1, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr},
                         {2, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr},
                         {3, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr}});
  VkPushConstantRange push{vf, 0, sizeof(gpu::DrawConstants)};  // declared by the shared shader source, unused here
  VkDescriptorSetLayout geometrySets[2] = {g.frameLayout, g.textureLayout};
  VkPipelineLayoutCreateInfo pli{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  pli.setLayoutCount = 2;
  pli.pSetLayouts = geometrySets;
  pli.pushConstantRangeCount = 1;
  pli.pPushConstantRanges = &push;
  vkCheck(vkCreatePipelineLayout(d, &pli, nullptr, &g.geometryLayout), "vkCreatePipelineLayout");
  VkPipelineLayoutCreateInfo cli{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  cli.setLayoutCount = 1;
  cli.pSetLayouts = &g.cullLayout;
  vkCheck(vkCreatePipelineLayout(d, &cli, nullptr, &g.cullPipelineLayout), "vkCreatePipelineLayout");

  VkDescriptorPoolSize sizes[3] = {{VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 2},
                                   {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 7},
                                   {VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, GPU_MAX_TEXTURES}};
  VkDescriptorPoolCreateInfo dpi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
  dpi.maxSets = 3;
  dpi.poolSizeCount = 3;
  dpi.pPoolSizes = sizes;
  vkCheck(vkCreateDescriptorPool(d, &dpi, nullptr, &g.pool), "vkCreateDescriptorPool");
  auto allocate = [&](VkDescriptorSetLayout l) { return vk.allocateDescriptorSet(g.pool, l); };
  g.frameSet = allocate(g.frameLayout);
  g.textureSet = allocate(g.textureLayout);
  g.cullSet = allocate(g.cullLayout);
  const VkDescriptorBufferInfo frameInfo{frameBuffer.buffer, 0, VK_WHOLE_SIZE},
      materialInfo{materialBuffer.buffer, 0, VK_WHOLE_SIZE}, objectInfo{g.objects.buffer, 0, VK_WHOLE_SIZE},
      jointInfo{jointBuffer.buffer, 0, VK_WHOLE_SIZE}, idInfo{g.drawIds.buffer, 0, VK_WHOLE_SIZE},
      cullInfo{g.cullFrame.buffer, 0, VK_WHOLE_SIZE}, slotInfo{g.slots.buffer, 0, VK_WHOLE_SIZE},
      commandInfo{g.commands.buffer, 0, VK_WHOLE_SIZE}, statsInfo{g.cullStats.buffer, 0, VK_WHOLE_SIZE};
  auto write = [](auto&&... a) { return descriptorWrite(a...); };
  const VkDescriptorType ub = VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, sb = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  const std::vector<VkWriteDescriptorSet> writes = {
      write(g.frameSet, 0, ub, &frameInfo),
      write(g.frameSet, 1, sb, &materialInfo),
      write(g.frameSet, 2, sb, &objectInfo),
      write(g.frameSet, 3, sb, &jointInfo),
      write(g.frameSet, 4, sb, &idInfo),
      write(g.textureSet, 0, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, nullptr, textureInfos.data(), GPU_MAX_TEXTURES),
      write(g.cullSet, 0, ub, &cullInfo),
      write(g.cullSet, 1, sb, &slotInfo),
      write(g.cullSet, 2, sb, &commandInfo),
      write(g.cullSet, 3, sb, &statsInfo)};
  vkUpdateDescriptorSets(d, uint32_t(writes.size()), writes.data(), 0, nullptr);

  VkShaderModuleCreateInfo smi{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  smi.codeSize = sizeof kCullComp;
  smi.pCode = kCullComp;
  VkShaderModule cullModule;
  vkCheck(vkCreateShaderModule(d, &smi, nullptr, &cullModule), "vkCreateShaderModule");
  VkComputePipelineCreateInfo cpi{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  cpi.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
  cpi.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  cpi.stage.module = cullModule;
  cpi.stage.pName = "main";
  cpi.layout = g.cullPipelineLayout;
  vkCheck(vkCreateComputePipelines(d, VK_NULL_HANDLE, 1, &cpi, nullptr, &g.cullPipeline), "vkCreateComputePipelines");
  vkDestroyShaderModule(d, cullModule, nullptr);
}

void Renderer::Impl::destroyGpuDriven() {
  if (!gpu) return;
  GpuDrivenState& g = *gpu;
  VkDevice d = vk.device;
  if (g.cullPipeline) vkDestroyPipeline(d, g.cullPipeline, nullptr);
  for (VkPipelineLayout l : {g.geometryLayout, g.cullPipelineLayout})
    if (l) vkDestroyPipelineLayout(d, l, nullptr);
  for (VkDescriptorSetLayout l : {g.frameLayout, g.textureLayout, g.cullLayout})
    if (l) vkDestroyDescriptorSetLayout(d, l, nullptr);
  if (g.pool) vkDestroyDescriptorPool(d, g.pool, nullptr);
  for (GpuVertexPool& vertexPool : g.pools) {
    vk.destroy(vertexPool.vertices);
    vk.destroy(vertexPool.indices);
  }
  for (Buffer* b : {&g.objects, &g.drawIds, &g.slots, &g.commands, &g.cullFrame, &g.cullStats}) vk.destroy(*b);
}

namespace {

// The views' planes and eye centre relative to the anchor (the frame's
// matrices already are): what the culling pass and the blended slots test.
struct AnchoredViews {
  std::array<Planes, 2> planes;
  glm::vec3 centreEye;
};

AnchoredViews anchoredViews(const FrameViews& views, uint32_t layers, const glm::dvec3& anchor) {
  AnchoredViews a;
  for (uint32_t v = 0; v < layers; ++v) a.planes[v] = frustumPlanes(glm::make_mat4(views.frame.viewProj[v].m));
  a.centreEye = glm::vec3(glm::dvec3(views.centreEye) - anchor);
  return a;
}

// cull.comp's test, on the CPU (blended slots).
bool slotOn(const gpu::CullSlot& s, const AnchoredViews& a, uint32_t layers, bool culling) {
  bool visible = !culling || (s.draw.y & CULL_SLOT_NEVER_CULLED) != 0;
  const glm::vec3 lo(s.boundsMin.x, s.boundsMin.y, s.boundsMin.z), hi(s.boundsMax.x, s.boundsMax.y, s.boundsMax.z);
  for (uint32_t v = 0; v < layers && !visible; ++v) visible = !boxOutside(a.planes[v], lo, hi);
  const float d = glm::length(a.centreEye - glm::vec3(s.lodCentre.x, s.lodCentre.y, s.lodCentre.z));
  return visible && d >= s.boundsMin.w && d < s.boundsMax.w;
}

}  // namespace

void Renderer::Impl::prepareGpuDrivenFrame(const FrameViews& views, FrameStats& stats) {
  GpuDrivenState& g = *gpu;
  const AnchoredViews a = anchoredViews(views, layers, g.anchor);
  gpu::CullFrame f{};
  for (uint32_t v = 0; v < layers; ++v)
    for (size_t k = 0; k < 6; ++k) {
      const glm::vec4& p = a.planes[v][k];
      f.planes[v * 6 + k] = {p.x, p.y, p.z, p.w};
    }
  f.centreEye = {a.centreEye.x, a.centreEye.y, a.centreEye.z, 0};
  f.counts = {g.slotCount, layers, instancedStereo ? 2u : 1u, 0};
  // Culling off (RenderOptions::culling): planes every point is inside, only the LOD bands choose.
  if (!options.culling)
    for (gpu::vec4& p : f.planes) p = {0, 0, 0, 1};
  std::memcpy(g.cullFrame.mapped, &f, sizeof f);

  // Blended slots: the visible ones back to front (stable: ties keep scene
  // order, as the CPU path's sort), as commands after the culled ones, in
  // runs of one pipeline each.
  std::vector<std::pair<float, uint32_t>> order;
  for (uint32_t j = 0; j < g.blend.size(); ++j)
    if (slotOn(g.blend[j].box, a, layers, options.culling))
      order.push_back({glm::length(g.blend[j].origin - a.centreEye), j});
  std::stable_sort(order.begin(), order.end(), [](const auto& x, const auto& y) { return x.first > y.first; });
  auto* commands = static_cast<VkDrawIndexedIndirectCommand*>(g.commands.mapped) + g.slotCount;
  g.blendRuns.clear();
  g.blendTriangles = 0;
  for (uint32_t k = 0; k < order.size(); ++k) {
    const GpuBlendSlot& b = g.blend[order[k].second];
    commands[k] = b.command;
    commands[k].instanceCount = instancedStereo ? 2u : 1u;
    if (g.blendRuns.empty() || !(g.blendRuns.back().key == b.key))
      g.blendRuns.push_back({b.key, g.slotCount + k, 0});
    ++g.blendRuns.back().slotCount;
    g.blendTriangles += b.command.indexCount / 3;
  }
  stats.trianglesSubmitted += g.blendTriangles;
}

void Renderer::Impl::recordCulling() {
  GpuDrivenState& g = *gpu;
  vkCmdFillBuffer(cmd, g.cullStats.buffer, 0, VK_WHOLE_SIZE, 0);
  VkMemoryBarrier2 cleared{VK_STRUCTURE_TYPE_MEMORY_BARRIER_2};
  cleared.srcStageMask = VK_PIPELINE_STAGE_2_CLEAR_BIT;
  cleared.srcAccessMask = VK_ACCESS_2_TRANSFER_WRITE_BIT;
  cleared.dstStageMask = VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT;
  cleared.dstAccessMask = VK_ACCESS_2_SHADER_STORAGE_READ_BIT | VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT;
  VkDependencyInfo dep{VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
  dep.memoryBarrierCount = 1;
  dep.pMemoryBarriers = &cleared;
  vk.commands.pipelineBarrier2(cmd, &dep);
  if (g.slotCount > 0) {
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, g.cullPipeline);
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, g.cullPipelineLayout, 0, 1, &g.cullSet, 0, nullptr);
    vkCmdDispatch(cmd, (g.slotCount + CULL_GROUP_SIZE - 1) / CULL_GROUP_SIZE, 1, 1);
  }
  // The commands the culling pass wrote are read by the indirect draws; its counters by the host.
  VkMemoryBarrier2 culled{VK_STRUCTURE_TYPE_MEMORY_BARRIER_2};
  culled.srcStageMask = VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT;
  culled.srcAccessMask = VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT;
  culled.dstStageMask = VK_PIPELINE_STAGE_2_DRAW_INDIRECT_BIT | VK_PIPELINE_STAGE_2_HOST_BIT;
  culled.dstAccessMask = VK_ACCESS_2_INDIRECT_COMMAND_READ_BIT | VK_ACCESS_2_HOST_READ_BIT;
  dep.pMemoryBarriers = &culled;
  vk.commands.pipelineBarrier2(cmd, &dep);
}

void Renderer::Impl::recordIndirectDraws(BindState& bound, FrameStats& stats) {
  for (const GpuDrawGroup& group : gpu->groups) recordIndirectGroup(group, bound, stats);
  for (const GpuDrawGroup& run : gpu->blendRuns) recordIndirectGroup(run, bound, stats);
}

// One indirect draw over a run of commands, binding first what it needs that
// is not bound yet: the pipeline, the frame set, the texture array (textured
// pipelines) and its pool's vertex and index buffers.
void Renderer::Impl::recordIndirectGroup(const GpuDrawGroup& group, BindState& bound, FrameStats& stats) {
  GpuDrivenState& g = *gpu;
  VkPipeline p = pipelines.at(group.key);
  if (p != bound.pipeline) {
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, p);
    bound.pipeline = p;
    ++stats.pipelineBinds;
  }
  if (!bound.frameSet) {
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, g.geometryLayout, 0, 1, &g.frameSet, 0, nullptr);
    bound.frameSet = true;
    ++stats.descriptorBinds;
  }
  if (group.key.textured && bound.materialSet != 0) {
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, g.geometryLayout, 1, 1, &g.textureSet, 0, nullptr);
    bound.materialSet = 0;
    ++stats.descriptorBinds;
  }
  const uint32_t poolIndex = poolOf(group.key);
  if (bound.pool != int(poolIndex)) {
    const GpuVertexPool& vertexPool = g.pools[poolIndex];
    bindVertexBuffer(vertexPool.vertices.buffer, vertexPool.bindingOffset);
    vkCmdBindIndexBuffer(cmd, vertexPool.indices.buffer, 0, vertexPool.indexType);
    bound.pool = int(poolIndex);
  }
  vkCmdDrawIndexedIndirect(cmd, g.commands.buffer, group.firstSlot * kCommandStride, group.slotCount,
                           uint32_t(kCommandStride));
  ++stats.drawCalls;
  if (group.key.kind == PipelineKind::Hull)
    ++stats.hullOutlineDraws;
  else
    ++stats.geometryDraws;
}

void Renderer::Impl::readCullStats(FrameStats& stats) const {
  gpu::CullStats c;
  std::memcpy(&c, gpu->cullStats.mapped, sizeof c);
  stats.objectsTested = c.counts.x;
  stats.objectsDrawn = c.counts.y;
  stats.indirectDrawsOn = c.counts.z;
  stats.trianglesSubmitted += c.triangles.x;
}

}  // namespace toonbake::rt
