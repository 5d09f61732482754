// Uploads for the renderer (see renderer_impl.h). Streams are copied as they
// are into one geometry buffer (no interleaving, no per-vertex repacking);
// primitives of a node with non-zero morph weights get their own morphed
// position/normal copies, computed once at the chosen animation time.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <deque>
#include <map>
#include <tuple>

#include "renderer_impl.h"

namespace toonbake::rt {
namespace {

VkDeviceSize align16(VkDeviceSize v) { return (v + 15) & ~VkDeviceSize(15); }

struct Staging {
  std::vector<uint8_t> bytes;
  // A stream handed out twice (an accessor several primitives share) is
  // uploaded once: the loader gives the same bytes the same address.
  std::map<std::pair<const void*, size_t>, VkDeviceSize> placed;
  VkDeviceSize add(const void* data, size_t size) {
    // (The bytes are compared too: a freed temporary's address may come back.)
    if (auto it = placed.find({data, size});
        it != placed.end() && std::memcmp(bytes.data() + it->second, data, size) == 0)
      return it->second;
    const VkDeviceSize at = align16(bytes.size());
    placed[{data, size}] = at;
    bytes.resize(size_t(at) + size);
    std::memcpy(bytes.data() + at, data, size);
    return at;
  }
  VkDeviceSize add(const FloatStream& s) { return s.present() ? add(s.bytes, s.byteSize()) : kAbsent; }
};

const std::vector<float>& nodeWeights(const BakedScene& scene, const Node& node) {
  return node.weights.empty() ? scene.meshes[size_t(node.mesh)].weights : node.weights;
}

}  // namespace

Renderer::Renderer(const BakedScene& scene, const RenderOptions& options)
    : impl_(std::make_unique<Impl>(scene, options)) {}
Renderer::~Renderer() = default;
RenderedImage Renderer::render(const Camera& camera, FrameStats* stats) { return impl_->renderFrame(camera, stats); }

Renderer::Impl::Impl(const BakedScene& source, const RenderOptions& opts) : options(opts), vk(opts.validation) {
  if (options.width == 0 || options.height == 0 || options.width > 8192 || options.height > 8192)
    throw RenderError("image size must be 1..8192 pixels each way");
  layers = options.stereo ? 2 : 1;
  instancedStereo = options.stereo && options.stereoMode == RenderOptions::StereoMode::Instanced;
  // Our copy keeps the structure (posed by the animation); stream bytes and
  // images are read from `source` during construction only.
  scene.file = source.file;
  scene.nodes = source.nodes;
  scene.roots = source.roots;
  scene.meshes = source.meshes;
  for (Mesh& m : scene.meshes)
    for (Primitive& p : m.primitives) {
      for (FloatStream* f :
           {&p.position, &p.normal, &p.texcoord0, &p.outlineNormal, &p.celNdotL, &p.joints0, &p.weights0})
        f->bytes = nullptr;
      p.indices.bytes = nullptr;
      p.targets.clear();
    }
  scene.materials = source.materials;
  scene.textures = source.textures;
  scene.samplers = source.samplers;
  scene.skins = source.skins;
  scene.animations = source.animations;
  scene.lights = source.lights;
  applyAnimation(scene, options.animation, options.time);
  world = worldMatrices(scene);
  drawn = drawnNodes(scene);
  if (options.gpuDriven) {
    gpuDrivenRefusal = gpuDrivenRefusalReason();
    if (gpuDrivenRefusal.empty()) gpu = std::make_unique<GpuDrivenState>();
  }
  const std::vector<uint8_t> geometryBytes = uploadGeometry(source);
  uploadMaterials(source);
  createTargetsAndDescriptors();
  if (gpu) setupGpuDriven(geometryBytes);
  createPipelines();
}

Renderer::Impl::~Impl() {
  VkDevice d = vk.device;
  vkDeviceWaitIdle(d);
  destroyGpuDriven();
  for (auto& [key, p] : pipelines) vkDestroyPipeline(d, p, nullptr);
  vkDestroyPipelineLayout(d, geometryLayout, nullptr);
  vkDestroyPipelineLayout(d, outlinePipelineLayout, nullptr);
  vkDestroyDescriptorSetLayout(d, frameLayout, nullptr);
  vkDestroyDescriptorSetLayout(d, materialLayout, nullptr);
  vkDestroyDescriptorSetLayout(d, outlineLayout, nullptr);
  vkDestroyDescriptorPool(d, pool, nullptr);
  for (VkSampler s : samplers) vkDestroySampler(d, s, nullptr);
  for (auto& i : textureImages) vk.destroy(i);
  for (auto& i : dataImages) vk.destroy(i);
  vk.destroy(color);
  vk.destroy(normal);
  vk.destroy(depth);
  for (Buffer* b : {&geometry, &zeros, &frameBuffer, &materialBuffer, &instanceBuffer, &jointBuffer, &readback})
    vk.destroy(*b);
  if (timestamps) vkDestroyQueryPool(d, timestamps, nullptr);
  if (statistics) vkDestroyQueryPool(d, statistics, nullptr);
  if (fence) vkDestroyFence(d, fence, nullptr);
}

// The Vulkan format that reads a glTF normalized integer stream of `components`
// as it is stored (elements padded to 4 bytes); UNDEFINED when there is none.
StreamFormat nativeFormat(uint16_t type, uint32_t components) {
  switch (type) {
    case 5120: return components >= 3 ? StreamFormat{VK_FORMAT_R8G8B8A8_SNORM, 4, type}
                                      : StreamFormat{components == 2 ? VK_FORMAT_R8G8_SNORM : VK_FORMAT_R8_SNORM, 4, type};
    case 5121: return components >= 3 ? StreamFormat{VK_FORMAT_R8G8B8A8_UNORM, 4, type}
                                      : StreamFormat{components == 2 ? VK_FORMAT_R8G8_UNORM : VK_FORMAT_R8_UNORM, 4, type};
    case 5122: return components >= 3 ? StreamFormat{VK_FORMAT_R16G16B16A16_SNORM, 8, type}
                                      : StreamFormat{components == 2 ? VK_FORMAT_R16G16_SNORM : VK_FORMAT_R16_SNORM, 4, type};
    case 5123: return components >= 3 ? StreamFormat{VK_FORMAT_R16G16B16A16_UNORM, 8, type}
                                      : StreamFormat{components == 2 ? VK_FORMAT_R16G16_UNORM : VK_FORMAT_R16_UNORM, 4, type};
    default: return {VK_FORMAT_UNDEFINED, 0, 0};
  }
}

size_t storedComponentSize(uint16_t type) { return type == 5120 || type == 5121 ? 1 : 2; }

std::vector<uint8_t> Renderer::Impl::uploadGeometry(const BakedScene& source) {
  Staging st;
  // Every primitive to upload (each mesh's, then the posed morph copies), its
  // streams per binding; formats are chosen over all of them first.
  struct Pending {
    const Primitive* primitive;
    FloatStream streams[kBindingCount];
  };
  std::vector<Pending> pending;
  std::deque<std::vector<uint8_t>> morphed;  // alive until the staging copy below
  auto addPrimitive = [&](const Primitive& p, const FloatStream& position, const FloatStream& normalStream) {
    Pending q{&p, {}};
    q.streams[kPosition] = position;
    q.streams[kNormal] = normalStream;
    q.streams[kTexcoord] = p.texcoord0;
    q.streams[kCelNdotL] = p.celNdotL;
    q.streams[kJoints] = p.joints0;
    q.streams[kWeights] = p.weights0;
    q.streams[kOutlineNormal] = p.outlineNormal;
    q.streams[kColor] = p.color0;
    q.streams[kToonRim] = p.toonRim;
    pending.push_back(q);
  };
  for (const Mesh& m : source.meshes) {
    meshFirstPrimitive.push_back(pending.size());
    for (const Primitive& p : m.primitives) addPrimitive(p, p.position, p.normal);
  }
  // Morph targets at the posed weights: a node's own copy of its mesh.
  std::vector<int> morphNodes;
  for (size_t n = 0; n < scene.nodes.size(); ++n) {
    const Node& node = scene.nodes[n];
    if (node.mesh < 0) continue;
    const std::vector<float>& w = nodeWeights(scene, node);
    bool any = false;
    for (float x : w) any |= x != 0.0f;
    bool hasTargets = false;
    for (const Primitive& p : source.meshes[size_t(node.mesh)].primitives) hasTargets |= !p.targets.empty();
    if (!any || !hasTargets) continue;
    morphedFirstPrimitive[int(n)] = pending.size();  // primitives are made from `pending` in order
    for (const Primitive& p : source.meshes[size_t(node.mesh)].primitives) {
      std::vector<float> pos(size_t(p.vertexCount) * 3), nor(p.normal.present() ? size_t(p.vertexCount) * 3 : 0);
      for (size_t i = 0; i < pos.size(); ++i) pos[i] = p.position.at(i / 3, i % 3);
      for (size_t i = 0; i < nor.size(); ++i) nor[i] = p.normal.at(i / 3, i % 3);
      for (size_t t = 0; t < p.targets.size() && t < w.size(); ++t) {
        if (w[t] == 0.0f) continue;
        if (p.targets[t].position.present())
          for (size_t i = 0; i < pos.size(); ++i) pos[i] += w[t] * p.targets[t].position.at(i / 3, i % 3);
        if (p.targets[t].normal.present() && !nor.empty())
          for (size_t i = 0; i < nor.size(); ++i) nor[i] += w[t] * p.targets[t].normal.at(i / 3, i % 3);
      }
      auto& posBytes = morphed.emplace_back(pos.size() * 4);
      std::memcpy(posBytes.data(), pos.data(), posBytes.size());
      FloatStream ps{posBytes.data(), p.vertexCount, 3}, ns;
      if (!nor.empty()) {
        auto& norBytes = morphed.emplace_back(nor.size() * 4);
        std::memcpy(norBytes.data(), nor.data(), norBytes.size());
        ns = FloatStream{norBytes.data(), p.vertexCount, 3};
      }
      addPrimitive(p, ps, ns);
    }
  }
  // One format per binding for the whole scene: the stored integers where
  // every stream of the binding has the same normalized type and component
  // count (joints are integers read as floats; _CEL_NDOTL is one float).
  for (uint32_t b = 0; b < kBindingCount; ++b) {
    if (b == kJoints || b == kCelNdotL) continue;
    uint16_t type = 0;
    uint32_t components = 0;
    bool uniform = true, any = false;
    for (const Pending& q : pending) {
      const FloatStream& f = q.streams[b];
      if (!f.present()) continue;
      if (!f.stored || (any && (f.storedType != type || f.components != components))) uniform = false;
      any = true;
      type = f.storedType;
      components = f.components;
    }
    const StreamFormat native = nativeFormat(type, components);
    // A VEC3 colour stored as bytes has no alpha byte to read: floats.
    if (any && uniform && native.format != VK_FORMAT_UNDEFINED && !(b == kColor && components != 4))
      streamFormats[b] = native;
  }
  // Stored stream -> offset, so a stream shared by several primitives is uploaded once (two
  // accessors may start at the same byte with other counts or types: all of it is the key).
  std::map<std::tuple<const uint8_t*, uint32_t, uint32_t, uint16_t>, VkDeviceSize> placedNative;
  auto addStream = [&](const FloatStream& f, uint32_t b) -> VkDeviceSize {
    if (!f.present()) return kAbsent;
    const StreamFormat& format = streamFormats[b];
    if (format.storedType == 0) return st.add(f);
    const auto key = std::tuple{f.stored, f.count, f.components, f.storedType};
    if (auto it = placedNative.find(key); it != placedNative.end()) return it->second;
    const size_t element = storedComponentSize(format.storedType) * f.components;
    std::vector<uint8_t> packed(size_t(f.count) * format.stride, 0);
    for (size_t i = 0; i < f.count; ++i)
      std::memcpy(&packed[i * format.stride], f.stored + i * f.storedStride, std::min<size_t>(element, format.stride));
    return placedNative[key] = st.add(packed.data(), packed.size());
  };
  for (const Pending& q : pending) {
    const Primitive& p = *q.primitive;
    GpuPrimitive g;
    g.triangles = p.triangles;
    for (uint32_t b = 0; b < kBindingCount; ++b) g.offsets[b] = addStream(q.streams[b], b);
    g.elementCount = p.elementCount();
    g.vertexCount = p.vertexCount;
    if (p.indices.present()) {
      g.indexOffset = st.add(p.indices.bytes, p.indices.byteSize());
      g.indexType = p.indices.bytesPerIndex == 2 ? VK_INDEX_TYPE_UINT16 : VK_INDEX_TYPE_UINT32;
    }
    primitives.push_back(g);
  }
  std::vector<uint8_t> keptBytes;
  if (gpu) {  // the GPU-driven pools are made from these bytes (setupGpuDriven)
    keptBytes = std::move(st.bytes);
    st.bytes.assign(16, 0);  // a placeholder buffer: nothing draws from it
  }
  geometry = vk.uploadBuffer(st.bytes, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_INDEX_BUFFER_BIT);
  zeros = vk.createBuffer(64, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT, false);
  vk.submitNow([&](VkCommandBuffer c) {
    vkCmdFillBuffer(c, zeros.buffer, 0, VK_WHOLE_SIZE, 0);
    vkCmdFillBuffer(c, zeros.buffer, kOnesOffset, 16, 0x3F800000u);       // 1.0f × 4
    vkCmdFillBuffer(c, zeros.buffer, kOnesBytesOffset, 16, 0xFFFFFFFFu);  // 255 × 16
  });
  // Instances and joints: capacity for every drawn node at once.
  uint32_t instances = 0, jointCount = 0;
  for (int n : drawn) {
    const Node& node = scene.nodes[size_t(n)];
    instances += node.instances.empty() ? 1u : uint32_t(node.instances.size());
    if (node.skin >= 0) {
      jointBase[n] = jointCount;
      jointCount += uint32_t(scene.skins[size_t(node.skin)].joints.size());
    }
  }
  instanceCapacity = instances;
  instanceBuffer = vk.createBuffer(VkDeviceSize(instances ? instances : 1) * sizeof(gpu::InstanceData),
                                   VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
  jointBuffer = vk.createBuffer(VkDeviceSize(jointCount ? jointCount : 1) * sizeof(gpu::mat4),
                                VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
  auto* joints = static_cast<gpu::mat4*>(jointBuffer.mapped);
  for (const auto& [n, base] : jointBase) {
    const Skin& skin = scene.skins[size_t(scene.nodes[size_t(n)].skin)];
    for (size_t j = 0; j < skin.joints.size(); ++j)
      joints[base + j] = toGpu(toFloat(multiply(world[size_t(skin.joints[j])], skin.inverseBindMatrices[j])));
  }
  return keptBytes;
}

namespace {

VkSamplerAddressMode wrapMode(int w) {
  if (w == 33071) return VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  if (w == 33648) return VK_SAMPLER_ADDRESS_MODE_MIRRORED_REPEAT;
  return VK_SAMPLER_ADDRESS_MODE_REPEAT;
}

// mips: how the mip chain is sampled (glTF minFilter *_MIPMAP_*), or not at
// all (NEAREST/LINEAR: level 0 only, maxLod 0).
enum class MipUse { None, Nearest, Linear };

VkSampler makeSampler(VkDevice d, VkFilter mag, VkFilter min, VkSamplerAddressMode u, VkSamplerAddressMode v,
                      MipUse mips = MipUse::None) {
  VkSamplerCreateInfo sci{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
  sci.magFilter = mag;
  sci.minFilter = min;
  sci.mipmapMode = mips == MipUse::Linear ? VK_SAMPLER_MIPMAP_MODE_LINEAR : VK_SAMPLER_MIPMAP_MODE_NEAREST;
  sci.addressModeU = u;
  sci.addressModeV = v;
  sci.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  sci.maxLod = mips == MipUse::None ? 0.0f : VK_LOD_CLAMP_NONE;
  VkSampler s;
  vkCheck(vkCreateSampler(d, &sci, nullptr, &s), "vkCreateSampler");
  return s;
}

}  // namespace

void Renderer::Impl::uploadMaterials(const BakedScene& source) {
  // Materials → GPU structs (plus the default material at the end).
  std::vector<ToonMaterial> all = scene.materials;
  ToonMaterial fallback;
  all.push_back(fallback);
  for (const ToonMaterial& m : all) {
    gpu::MaterialData g{};
    g.baseColor = {m.baseColor[0], m.baseColor[1], m.baseColor[2], m.baseColor[3]};
    g.shadeColor = {m.shadeColor[0], m.shadeColor[1], m.shadeColor[2], m.ambientFloor};
    g.bands = {float(m.bands), m.bandSoftness, m.bandShift, m.unlit ? 1.0f : 0.0f};
    g.rimColor = {m.rimColor[0], m.rimColor[1], m.rimColor[2], m.rimStrength};
    g.rimParams = {m.rimPower, m.rimLift, m.rimLightingMix, m.alphaCutoff};
    g.outlineColor = {m.outlineColor[0], m.outlineColor[1], m.outlineColor[2], m.outlineWidth};
    g.emissive = {m.emissive[0] * m.emissiveStrength, m.emissive[1] * m.emissiveStrength,
                  m.emissive[2] * m.emissiveStrength, m.shadeOcclusionTexture.strength};
    auto has = [&](const TextureSlot& s) {
      return s.texture >= 0 && scene.textures[size_t(s.texture)].image >= 0 ? 1u : 0u;
    };
    g.textures = {has(m.baseColorTexture), has(m.shadeTexture), has(m.shadeOcclusionTexture), has(m.emissiveTexture)};
    g.flags = {uint32_t(m.outlineMode == OutlineMode::Screen ? 1
                        : m.outlineMode == OutlineMode::Hull ? (m.outlineWidthInScreen ? 3 : 2)
                                                             : 0),
               uint32_t(m.alphaMode), m.rimFromTexture ? 2u : m.rimFromVertex ? 1u : 0u, 0};
    const std::array<float, 4>& rimScale = m.rimFromTexture ? m.rimTextureScale : m.rimVertexScale;
    g.rimVertexScale = {rimScale[0], rimScale[1], rimScale[2], rimScale[3]};
    g.rimTexture = {m.rimTextureOffset[0], m.rimTextureOffset[1], 0, 0};
    const TextureSlot* slots[4] = {&m.baseColorTexture, &m.shadeTexture, &m.shadeOcclusionTexture, &m.emissiveTexture};
    for (size_t k = 0; k < 4; ++k) {
      const std::array<float, 6>& t = slots[k]->uvTransform;
      g.uvTransform[2 * k] = {t[0], t[1], t[2], 0};
      g.uvTransform[2 * k + 1] = {t[3], t[4], t[5], 0};
      if (t != std::array<float, 6>{1, 0, 0, 0, 1, 0}) g.flags.w |= 1u << k;
    }
    materialTextured.push_back(g.textures.x || g.textures.y || g.textures.z || g.textures.w);
    materialData.push_back(g);
  }
  materialBuffer =
      vk.createBuffer(materialData.size() * sizeof(gpu::MaterialData), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
  std::memcpy(materialBuffer.mapped, materialData.data(), materialData.size() * sizeof(gpu::MaterialData));

  // Images: sRGB for colour, UNORM for occlusion; a white 1×1 stands in for anything absent.
  std::vector<bool> asData(source.images.size(), false), asColor(source.images.size(), false);
  for (const ToonMaterial& m : scene.materials) {
    for (const TextureSlot* s : {&m.baseColorTexture, &m.shadeTexture, &m.emissiveTexture})
      if (s->texture >= 0 && scene.textures[size_t(s->texture)].image >= 0)
        asColor[size_t(scene.textures[size_t(s->texture)].image)] = true;
    if (m.shadeOcclusionTexture.texture >= 0 && scene.textures[size_t(m.shadeOcclusionTexture.texture)].image >= 0)
      asData[size_t(scene.textures[size_t(m.shadeOcclusionTexture.texture)].image)] = true;
  }
  // Textures get their whole mip chain, made on the GPU by linear blits
  // (sRGB images are filtered in linear light, as blits decode and re-encode
  // them): a VR view minifies most surfaces, and one level aliases badly.
  auto upload = [&](uint32_t w, uint32_t h, const uint8_t* rgba, VkFormat format) {
    uint32_t levels = 1;
    if (vk.canBlitMips(format))
      while ((std::max(w, h) >> levels) > 0) ++levels;
    ImageResource img =
        vk.createImage(format, w, h, 1,
                       VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT |
                           (levels > 1 ? VkImageUsageFlags(VK_IMAGE_USAGE_TRANSFER_SRC_BIT) : VkImageUsageFlags(0)),
                       VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_VIEW_TYPE_2D, levels);
    for (uint32_t k = 0; k < levels; ++k) textureBytes += uint64_t(std::max(w >> k, 1u)) * std::max(h >> k, 1u) * 4;
    Buffer staging = vk.createBuffer(VkDeviceSize(w) * h * 4, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
    std::memcpy(staging.mapped, rgba, size_t(w) * h * 4);
    vk.submitNow([&](VkCommandBuffer c) {
      vk.imageBarrier(c, img.image, VK_IMAGE_ASPECT_COLOR_BIT, 1, VK_IMAGE_LAYOUT_UNDEFINED,
                      VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_PIPELINE_STAGE_2_NONE, 0, VK_PIPELINE_STAGE_2_COPY_BIT,
                      VK_ACCESS_2_TRANSFER_WRITE_BIT, 0, levels);
      VkBufferImageCopy region{};
      region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
      region.imageExtent = {w, h, 1};
      vkCmdCopyBufferToImage(c, staging.buffer, img.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
      // Level k-1 (written) becomes a blit source, level k is made from it.
      for (uint32_t k = 1; k < levels; ++k) {
        vk.imageBarrier(c, img.image, VK_IMAGE_ASPECT_COLOR_BIT, 1, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                        VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT,
                        VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT,
                        VK_ACCESS_2_TRANSFER_READ_BIT, k - 1, 1);
        VkImageBlit blit{};
        blit.srcSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, k - 1, 0, 1};
        blit.srcOffsets[1] = {int32_t(std::max(w >> (k - 1), 1u)), int32_t(std::max(h >> (k - 1), 1u)), 1};
        blit.dstSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, k, 0, 1};
        blit.dstOffsets[1] = {int32_t(std::max(w >> k, 1u)), int32_t(std::max(h >> k, 1u)), 1};
        vkCmdBlitImage(c, img.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, img.image,
                       VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &blit, VK_FILTER_LINEAR);
      }
      if (levels > 1)
        vk.imageBarrier(c, img.image, VK_IMAGE_ASPECT_COLOR_BIT, 1, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                        VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT,
                        VK_ACCESS_2_TRANSFER_READ_BIT, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                        VK_ACCESS_2_SHADER_SAMPLED_READ_BIT, 0, levels - 1);
      vk.imageBarrier(c, img.image, VK_IMAGE_ASPECT_COLOR_BIT, 1, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                      VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_ALL_TRANSFER_BIT,
                      VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                      VK_ACCESS_2_SHADER_SAMPLED_READ_BIT, levels - 1, 1);
    });
    vk.destroy(staging);
    return img;
  };
  const uint8_t white[4] = {255, 255, 255, 255};
  for (size_t i = 0; i < source.images.size(); ++i) {
    const Image& im = source.images[i];
    const bool ok = im.width > 0 && !im.rgba.empty();
    textureImages.push_back(ok && asColor[i] ? upload(im.width, im.height, im.rgba.data(), VK_FORMAT_R8G8B8A8_SRGB)
                                             : ImageResource{});
    dataImages.push_back(ok && asData[i] ? upload(im.width, im.height, im.rgba.data(), VK_FORMAT_R8G8B8A8_UNORM)
                                         : ImageResource{});
  }
  textureImages.push_back(upload(1, 1, white, VK_FORMAT_R8G8B8A8_UNORM));  // the stand-in

  // glTF minFilter: 9728 NEAREST, 9729 LINEAR (no mips), 9984/9985 *_MIPMAP_NEAREST,
  // 9986/9987 *_MIPMAP_LINEAR; absent: trilinear.
  for (const Sampler& s : scene.samplers) {
    const MipUse mips = s.minFilter == 9728 || s.minFilter == 9729   ? MipUse::None
                        : s.minFilter == 9984 || s.minFilter == 9985 ? MipUse::Nearest
                                                                     : MipUse::Linear;
    samplers.push_back(makeSampler(
        vk.device, s.magFilter == 9728 ? VK_FILTER_NEAREST : VK_FILTER_LINEAR,
        (s.minFilter == 9728 || s.minFilter == 9984 || s.minFilter == 9986) ? VK_FILTER_NEAREST : VK_FILTER_LINEAR,
        wrapMode(s.wrapS), wrapMode(s.wrapT), mips));
  }
  samplers.push_back(makeSampler(vk.device, VK_FILTER_LINEAR, VK_FILTER_LINEAR, VK_SAMPLER_ADDRESS_MODE_REPEAT,
                                 VK_SAMPLER_ADDRESS_MODE_REPEAT, MipUse::Linear));  // glTF default
  samplers.push_back(makeSampler(vk.device, VK_FILTER_NEAREST, VK_FILTER_NEAREST, VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE,
                                 VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE));  // render targets
}

void Renderer::Impl::createTargetsAndDescriptors() {
  VkDevice d = vk.device;
  const uint32_t w = options.width, h = options.height;
  color = vk.createImage(VK_FORMAT_R8G8B8A8_SRGB, w, h, layers,
                         VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                         VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_VIEW_TYPE_2D_ARRAY);
  normal = vk.createImage(VK_FORMAT_R16G16B16A16_SFLOAT, w, h, layers,
                          VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_SAMPLED_BIT, VK_IMAGE_ASPECT_COLOR_BIT,
                          VK_IMAGE_VIEW_TYPE_2D_ARRAY);
  depth = vk.createImage(VK_FORMAT_D32_SFLOAT, w, h, layers,
                         VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_IMAGE_USAGE_SAMPLED_BIT,
                         VK_IMAGE_ASPECT_DEPTH_BIT, VK_IMAGE_VIEW_TYPE_2D_ARRAY);
  readback = vk.createBuffer(VkDeviceSize(w) * h * 4 * layers, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
  frameBuffer = vk.createBuffer(sizeof(gpu::FrameData), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT, true);

  auto layout = [&](const std::vector<VkDescriptorSetLayoutBinding>& b) { return vk.createDescriptorSetLayout(b); };
  const VkShaderStageFlags vf = VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;
  frameLayout = layout({{0, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1, vf, nullptr},
                        {1, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, vf, nullptr},
                        {2, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_VERTEX_BIT, nullptr},
                        {3, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_VERTEX_BIT, nullptr}});
  materialLayout = layout({{0, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
                           {1, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
                           {2, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
                           {3, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr}});
  outlineLayout = layout({{0, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
                          {1, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
                          {2, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
                          {3, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr}});
  VkPushConstantRange push{vf, 0, sizeof(gpu::DrawConstants)};
  VkDescriptorSetLayout geometrySets[2] = {frameLayout, materialLayout};
  VkPipelineLayoutCreateInfo pli{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  pli.setLayoutCount = 2;
  pli.pSetLayouts = geometrySets;
  pli.pushConstantRangeCount = 1;
  pli.pPushConstantRanges = &push;
  vkCheck(vkCreatePipelineLayout(d, &pli, nullptr, &geometryLayout), "vkCreatePipelineLayout");
  VkPipelineLayoutCreateInfo oli{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  oli.setLayoutCount = 1;
  oli.pSetLayouts = &outlineLayout;
  vkCheck(vkCreatePipelineLayout(d, &oli, nullptr, &outlinePipelineLayout), "vkCreatePipelineLayout");

  const uint32_t textured = uint32_t(materialData.size());
  VkDescriptorPoolSize sizes[3] = {{VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 2},
                                   {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 4},
                                   {VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 4 * textured + 2}};
  VkDescriptorPoolCreateInfo dpi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
  dpi.maxSets = textured + 2;
  dpi.poolSizeCount = 3;
  dpi.pPoolSizes = sizes;
  vkCheck(vkCreateDescriptorPool(d, &dpi, nullptr, &pool), "vkCreateDescriptorPool");
  auto allocate = [&](VkDescriptorSetLayout l) { return vk.allocateDescriptorSet(pool, l); };
  frameSet = allocate(frameLayout);
  outlineSet = allocate(outlineLayout);
  VkDescriptorBufferInfo frameInfo{frameBuffer.buffer, 0, VK_WHOLE_SIZE},
      materialInfo{materialBuffer.buffer, 0, VK_WHOLE_SIZE}, instanceInfo{instanceBuffer.buffer, 0, VK_WHOLE_SIZE},
      jointInfo{jointBuffer.buffer, 0, VK_WHOLE_SIZE};
  VkDescriptorImageInfo depthInfo{samplers.back(), depth.view, VK_IMAGE_LAYOUT_DEPTH_STENCIL_READ_ONLY_OPTIMAL};
  VkDescriptorImageInfo normalInfo{samplers.back(), normal.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
  auto write = [](auto&&... a) { return descriptorWrite(a...); };
  std::vector<VkWriteDescriptorSet> writes = {
      write(frameSet, 0, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, &frameInfo, nullptr),
      write(frameSet, 1, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, &materialInfo, nullptr),
      write(frameSet, 2, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, &instanceInfo, nullptr),
      write(frameSet, 3, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, &jointInfo, nullptr),
      write(outlineSet, 0, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, &frameInfo, nullptr),
      write(outlineSet, 1, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, &materialInfo, nullptr),
      write(outlineSet, 2, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, nullptr, &depthInfo),
      write(outlineSet, 3, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, nullptr, &normalInfo)};
  vkUpdateDescriptorSets(d, uint32_t(writes.size()), writes.data(), 0, nullptr);

  // Per textured material: its four slots (the white stand-in where absent),
  // one set per distinct slot contents.
  const size_t defaultSampler = samplers.size() - 2;
  std::map<std::array<uint64_t, 8>, int> setOfSlots;
  std::vector<VkDescriptorSet> distinctSets;
  for (size_t m = 0; m < materialData.size(); ++m) {
    if (!materialTextured[m]) {
      materialSets.push_back(VK_NULL_HANDLE);
      materialSetId.push_back(-1);
      continue;
    }
    const ToonMaterial& mat = scene.materials[m];
    VkDescriptorImageInfo infos[4];
    const TextureSlot* slots[4] = {&mat.baseColorTexture, &mat.shadeTexture, &mat.shadeOcclusionTexture,
                                   &mat.emissiveTexture};
    std::array<uint64_t, 8> contents{};
    for (int k = 0; k < 4; ++k) {
      VkImageView view = textureImages.back().view;
      VkSampler sampler = samplers[defaultSampler];
      if (slots[k]->texture >= 0) {
        const Texture& t = scene.textures[size_t(slots[k]->texture)];
        if (t.image >= 0) view = (k == 2 ? dataImages : textureImages)[size_t(t.image)].view;
        if (t.sampler >= 0) sampler = samplers[size_t(t.sampler)];
      }
      infos[k] = {sampler, view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
      contents[size_t(k) * 2] = uint64_t(reinterpret_cast<uintptr_t>(view));
      contents[size_t(k) * 2 + 1] = uint64_t(reinterpret_cast<uintptr_t>(sampler));
    }
    auto [it, added] = setOfSlots.try_emplace(contents, int(distinctSets.size()));
    if (added) {
      VkDescriptorSet set = allocate(materialLayout);
      std::vector<VkWriteDescriptorSet> mw;
      for (uint32_t k = 0; k < 4; ++k)
        mw.push_back(write(set, k, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, nullptr, &infos[k]));
      vkUpdateDescriptorSets(d, 4, mw.data(), 0, nullptr);
      distinctSets.push_back(set);
    }
    materialSets.push_back(distinctSets[size_t(it->second)]);
    materialSetId.push_back(it->second);
  }

  VkQueryPoolCreateInfo tq{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
  tq.queryType = VK_QUERY_TYPE_TIMESTAMP;
  tq.queryCount = 2;
  vkCheck(vkCreateQueryPool(d, &tq, nullptr, &timestamps), "vkCreateQueryPool");
  VkQueryPoolCreateInfo sq{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
  sq.queryType = VK_QUERY_TYPE_PIPELINE_STATISTICS;
  sq.queryCount = 1;
  sq.pipelineStatistics = VK_QUERY_PIPELINE_STATISTIC_INPUT_ASSEMBLY_PRIMITIVES_BIT |
                          VK_QUERY_PIPELINE_STATISTIC_VERTEX_SHADER_INVOCATIONS_BIT |
                          VK_QUERY_PIPELINE_STATISTIC_CLIPPING_INVOCATIONS_BIT |
                          VK_QUERY_PIPELINE_STATISTIC_FRAGMENT_SHADER_INVOCATIONS_BIT;
  vkCheck(vkCreateQueryPool(d, &sq, nullptr, &statistics), "vkCreateQueryPool");
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = vk.commandPool;
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  vkCheck(vkAllocateCommandBuffers(d, &ai, &cmd), "vkAllocateCommandBuffers");
  VkFenceCreateInfo fi{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  vkCheck(vkCreateFence(d, &fi, nullptr, &fence), "vkCreateFence");
}

}  // namespace toonbake::rt
