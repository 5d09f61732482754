// The renderer's internal state, shared by its three files:
//   gpu_scene.cpp   uploads: geometry (one buffer), morphed copies, textures,
//                   materials, descriptor sets, render targets, queries
//   pipelines.cpp   the variants the scene needs, and their creation
//   frame.cpp       one frame: LOD, culling, draw list, recording, readback, stats
#pragma once

#include <chrono>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "../shaders/shared.h"
#include "glm_math.h"
#include "toonbake/renderer.h"
#include "vk_context.h"

namespace toonbake::rt {

inline constexpr VkDeviceSize kAbsent = ~VkDeviceSize(0);

// Vertex bindings, the same numbers in every geometry pipeline.
enum Binding : uint32_t {
  kPosition = 0,
  kNormal,
  kTexcoord,
  kCelNdotL,
  kJoints,
  kWeights,
  kOutlineNormal,
  kColor,
  kToonRim,
  kBindingCount
};
// Where an absent stream reads from in the constant buffer (stride 0): zeros,
// except COLOR_0, which reads ones (white, opaque): 1.0f x 4 for a float
// binding, 0xFF bytes for a normalized unsigned (byte or short) one.
inline constexpr VkDeviceSize kOnesOffset = 32;
inline constexpr VkDeviceSize kOnesBytesOffset = 48;

// How one vertex binding is fed, the same for the whole scene: FLOAT, or the
// file's own normalized integers when every stream of that binding stores the
// same type (then the GPU holds the quantized bytes, not a float copy).
struct StreamFormat {
  VkFormat format;
  uint32_t stride;
  uint16_t storedType = 0;  // glTF componentType read natively; 0: float
};
// Float formats per binding (in Binding order).
inline constexpr StreamFormat kFloatFormats[] = {
    {VK_FORMAT_R32G32B32_SFLOAT, 12},    {VK_FORMAT_R32G32B32_SFLOAT, 12},    {VK_FORMAT_R32G32_SFLOAT, 8},
    {VK_FORMAT_R32_SFLOAT, 4},           {VK_FORMAT_R32G32B32A32_SFLOAT, 16}, {VK_FORMAT_R32G32B32A32_SFLOAT, 16},
    {VK_FORMAT_R32G32B32_SFLOAT, 12},    {VK_FORMAT_R32G32B32A32_SFLOAT, 16}, {VK_FORMAT_R32G32B32A32_SFLOAT, 16}};

struct GpuPrimitive {
  VkDeviceSize offsets[kBindingCount];  // into the geometry buffer; kAbsent: bind zeros
  VkDeviceSize indexOffset = kAbsent;
  VkIndexType indexType = VK_INDEX_TYPE_UINT32;
  uint32_t elementCount = 0;
  uint32_t vertexCount = 0;
  bool triangles = true;
  bool present(Binding b) const { return offsets[b] != kAbsent; }
};

enum class PipelineKind : uint8_t { Toon, Blend, Hull, ScreenOutline };

struct PipelineKey {
  PipelineKind kind = PipelineKind::Toon;
  uint8_t alphaMode = 0;  // 0 opaque, 1 mask, 2 blend
  bool textured = false, vertexCel = false, skinned = false;
  // GPU-driven pipelines only: cull mode is static there (NONE for double-sided
  // materials), so one indirect draw needs no state change inside it.
  bool doubleSided = false;
  auto tie() const { return std::tuple(int(kind), alphaMode, textured, vertexCel, skinned, doubleSided); }
  bool operator<(const PipelineKey& o) const { return tie() < o.tie(); }
  bool operator==(const PipelineKey& o) const { return tie() == o.tie(); }
  std::string name() const;
};

// ---- The GPU-driven path (gpu_driven.cpp; RenderOptions::gpuDriven) ----
// Niagara's shape, kept small: the scene's vertex streams in shared buffers
// (one pool per vertex layout: static and skinned), an object table of node
// instances, and per (object, LOD distance band, primitive) one indirect draw
// slot. A compute pass sets every slot's instanceCount from a frustum test of
// the object's box and its LOD distance; the frame then records one
// vkCmdDrawIndexedIndirect per pipeline state (pipeline, cull mode, front
// face) over a contiguous run of slots. Blended draws keep the CPU path's
// back-to-front order, drawn one by one from the same shared buffers.

// Vertex streams and indices of one vertex layout, every primitive at one
// vertex base in all of its bindings (LOD levels over the same streams share it).
inline constexpr uint32_t kGpuPools = 8;  // skinned × textured × hull

struct GpuVertexPool {
  Buffer vertices;                              // the bindings' regions
  VkDeviceSize bindingOffset[kBindingCount]{};  // kAbsent: no primitive has it (the zeros buffer, stride 0)
  Buffer indices;
  VkIndexType indexType = VK_INDEX_TYPE_UINT32;  // UINT16 when no primitive has more than 65536 vertices
};

// A run of slots drawn by one indirect call: one pipeline (its vertex pool follows from key.skinned).
struct GpuDrawGroup {
  PipelineKey key;
  uint32_t firstSlot = 0, slotCount = 0;
};

// A blended slot: culled and sorted back to front by the CPU every frame,
// which writes the visible ones in that order as indirect commands (one
// indirect draw per run of the same pipeline).
struct GpuBlendSlot {
  PipelineKey key;
  VkDrawIndexedIndirectCommand command{};  // instanceCount set per frame
  gpu::CullSlot box;  // its box and band, tested as cull.comp does
  glm::vec3 origin{};  // the node's origin (anchor-relative): blend order
};

struct GpuDrivenState {
  glm::dvec3 anchor{};  // what object and view matrices are relative to: the drawn scene's centre
  GpuVertexPool pools[kGpuPools];  // per vertex layout (gpu_driven.cpp poolOf)
  std::vector<GpuDrawGroup> groups;  // opaque and mask first, then hulls
  std::vector<GpuBlendSlot> blend;
  uint32_t slotCount = 0;  // culled on the GPU; the blended slots follow them (drawIds, commands)
  std::vector<GpuDrawGroup> blendRuns;  // this frame's, over the blended commands in draw order
  uint64_t blendTriangles = 0;          // this frame's
  Buffer objects, drawIds, slots, commands, cullFrame, cullStats;
  VkDescriptorSetLayout frameLayout = VK_NULL_HANDLE, textureLayout = VK_NULL_HANDLE, cullLayout = VK_NULL_HANDLE;
  VkPipelineLayout geometryLayout = VK_NULL_HANDLE, cullPipelineLayout = VK_NULL_HANDLE;
  VkDescriptorPool pool = VK_NULL_HANDLE;
  VkDescriptorSet frameSet = VK_NULL_HANDLE, textureSet = VK_NULL_HANDLE, cullSet = VK_NULL_HANDLE;
  VkPipeline cullPipeline = VK_NULL_HANDLE;
  uint32_t textureCount = 0;
  uint64_t residentBytes() const {
    uint64_t bytes = 0;
    for (const GpuVertexPool& p : pools) bytes += p.vertices.size + p.indices.size;
    return bytes;
  }
};

// Determinant of the upper 3x3 negative: the winding flips (glTF: mirrored nodes).
inline bool isMirrored(const glm::mat4& m) { return glm::determinant(glm::mat3(m)) < 0; }

inline gpu::mat4 toGpu(const Mat4f& m) {
  gpu::mat4 g;
  std::memcpy(g.m, m.data(), sizeof g.m);
  return g;
}
inline gpu::mat4 toGpu(const glm::mat4& m) {
  gpu::mat4 g;
  std::memcpy(g.m, glm::value_ptr(m), sizeof g.m);
  return g;
}

// One frame's working data (frame.cpp).
struct FrameViews;
struct LodChoice;
struct NodeDraw;
struct DrawItem;
struct DrawLists;
struct BindState;

struct Renderer::Impl {
  std::unique_ptr<GpuDrivenState> gpu;  // set when the GPU-driven path runs
  std::string gpuDrivenRefusal;         // why it does not, when asked for
  BakedScene scene;  // posed copy (animation applied)
  RenderOptions options;
  VulkanContext vk;
  uint32_t layers = 1;
  bool instancedStereo = false;  // layers == 2 and StereoMode::Instanced
  std::vector<Mat4d> world;      // double: see Mat4d
  std::vector<int> drawn;

  // Geometry: one device-local buffer; per mesh the first GpuPrimitive index.
  Buffer geometry, zeros;
  StreamFormat streamFormats[kBindingCount] = {kFloatFormats[0], kFloatFormats[1], kFloatFormats[2],
                                               kFloatFormats[3], kFloatFormats[4], kFloatFormats[5],
                                               kFloatFormats[6], kFloatFormats[7], kFloatFormats[8]};
  uint64_t textureBytes = 0;  // every uploaded texture level (FrameStats::gpuTextureBytes)
  std::vector<GpuPrimitive> primitives;
  std::vector<size_t> meshFirstPrimitive;
  std::map<int, size_t> morphedFirstPrimitive;  // node → its own morphed copies of its mesh's primitives

  // Materials (the last one is the default for primitives without a material).
  std::vector<gpu::MaterialData> materialData;
  std::vector<bool> materialTextured;
  std::vector<ImageResource> textureImages;   // per glTF image (sRGB); [images] = white
  std::vector<ImageResource> dataImages;      // per glTF image (UNORM) when used as occlusion
  std::vector<VkSampler> samplers;            // per glTF sampler, then the default, then the target sampler
  // Per material, the set of its texture slots (VK_NULL_HANDLE for untextured
  // materials) and that set's number: materials that sample the same images
  // with the same samplers share one set, so switching between them binds nothing.
  std::vector<VkDescriptorSet> materialSets;
  std::vector<int> materialSetId;  // -1 for untextured materials

  Buffer frameBuffer, materialBuffer, instanceBuffer, jointBuffer, readback;
  uint32_t instanceCapacity = 0;
  std::map<int, uint32_t> jointBase;  // skinned node → first joint matrix

  ImageResource color, normal, depth;
  VkDescriptorPool pool = VK_NULL_HANDLE;
  VkDescriptorSetLayout frameLayout = VK_NULL_HANDLE, materialLayout = VK_NULL_HANDLE, outlineLayout = VK_NULL_HANDLE;
  VkPipelineLayout geometryLayout = VK_NULL_HANDLE, outlinePipelineLayout = VK_NULL_HANDLE;
  VkDescriptorSet frameSet = VK_NULL_HANDLE, outlineSet = VK_NULL_HANDLE;
  std::map<PipelineKey, VkPipeline> pipelines;
  bool anyScreenOutline = false;
  VkQueryPool timestamps = VK_NULL_HANDLE, statistics = VK_NULL_HANDLE;
  VkCommandBuffer cmd = VK_NULL_HANDLE;
  VkFence fence = VK_NULL_HANDLE;

  Impl(const BakedScene& source, const RenderOptions& options);
  ~Impl();

  // gpu_scene.cpp
  // Returns the staged bytes instead of uploading them when the GPU-driven path runs (its pools copy from them).
  std::vector<uint8_t> uploadGeometry(const BakedScene& source);
  void uploadMaterials(const BakedScene& source);
  void createTargetsAndDescriptors();
  // pipelines.cpp
  std::vector<PipelineKey> neededPipelines() const;
  void createPipelines();
  // frame.cpp: renderFrame and the steps it runs, in order (each says why at its definition)
  RenderedImage renderFrame(const Camera& camera, FrameStats* stats);
  FrameStats setupStats() const;
  void writeJointMatrices(const glm::dvec3& origin);
  void writeFrameData(const Camera& camera, gpu::FrameData& frame);
  DrawLists buildDrawLists(const FrameViews& views, FrameStats& stats);
  LodChoice chooseLod(int node, const glm::dmat4& world, const glm::vec3& centreEye) const;
  void writeInstances(const Node& geometryNode, const glm::dmat4& world, const glm::dvec3& origin, uint32_t& cursor);
  void appendPrimitiveDraws(const NodeDraw& node, DrawLists& lists) const;
  void recordFrame(const DrawLists& lists, FrameStats& stats);
  void beginRendering(const VkRenderingAttachmentInfo* colors, uint32_t colorCount,
                      const VkRenderingAttachmentInfo* depthAttachment, bool multiview);
  void recordGeometryPass(const DrawLists& lists, BindState& bound, FrameStats& stats);
  void recordDraws(const std::vector<DrawItem>& items, BindState& bound, FrameStats& stats);
  void bindVertexStreams(const GpuPrimitive& primitive);
  void bindVertexBuffer(VkBuffer buffer, const VkDeviceSize* streamOffsets);
  // Whether binding b reads 1.0 from 0xFF bytes (UNORM8 or UNORM16 alike) rather than from 1.0f.
  bool onesAreBytes(Binding b) const { return streamFormats[b].storedType == 5121 || streamFormats[b].storedType == 5123; }
  void recordScreenOutlinePass(BindState& bound, FrameStats& stats);
  void recordReadbackCopy();
  void submitAndWait(std::chrono::steady_clock::time_point start, FrameStats& stats);
  void readQueryResults(FrameStats& stats);
  RenderedImage readbackImage() const;

  // gpu_driven.cpp
  std::string gpuDrivenRefusalReason() const;
  void setupGpuDriven(const std::vector<uint8_t>& geometryBytes);
  void destroyGpuDriven();
  void prepareGpuDrivenFrame(const FrameViews& views, FrameStats& stats);
  void recordCulling();
  void recordIndirectDraws(BindState& bound, FrameStats& stats);
  void recordIndirectGroup(const GpuDrawGroup& group, BindState& bound, FrameStats& stats);
  void readCullStats(FrameStats& stats) const;

  // Which level of node n's LOD table to draw at distance d (0 without a table).
  size_t lodLevel(int node, float distance) const;
  int materialIndex(int material) const { return material >= 0 ? material : int(scene.materials.size()); }
};

}  // namespace toonbake::rt
