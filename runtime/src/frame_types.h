// One frame's working data, shared by the CPU-culled path (frame.cpp) and
// the GPU-driven path (gpu_driven.cpp).
#pragma once

#include <array>
#include <vector>

#include "renderer_impl.h"
#include "view_math.h"

namespace toonbake::rt {

// What the camera gives the frame (see cameraViews).
struct FrameViews {
  gpu::FrameData frame{};        // per-view matrices and eyes, camera-relative
  std::array<Planes, 2> planes;  // per view, world space (culling)
  glm::vec3 centreEye{};         // between the eyes, world space: LOD distance and blend order
  glm::dvec3 origin{};           // the camera eye: what camera-relative matrices are relative to
};

// One draw call: its pipeline variant, material, primitive, instance range and dynamic state.
struct DrawItem {
  PipelineKey key;
  int material = 0;
  int textureSet = -1;  // materialSetId of the material; -1: untextured
  const GpuPrimitive* primitive = nullptr;
  uint32_t firstInstance = 0, instanceCount = 1;
  float distance = 0;  // blend ordering
  uint32_t celFromAttribute = 0, jointBase = 0;
  VkCullModeFlags cull = VK_CULL_MODE_BACK_BIT;
  VkFrontFace front = VK_FRONT_FACE_COUNTER_CLOCKWISE;
  size_t lodLevel = 0;
};

// The LOD level a drawn node uses this frame (see chooseLod).
struct LodChoice {
  float distance = 0;  // eye centre to the LOD sphere's centre; 0 without a LOD table
  size_t level = 0;
  int drawNode = -1;  // whose geometry is drawn: the node, or its level's node
  bool vertexCel = false;
};

// A drawn node's share of the frame, for its primitives' draw items.
struct NodeDraw {
  int node = -1;
  LodChoice lod;
  uint32_t firstInstance = 0, instanceCount = 0;
  bool mirrored = false;  // negative determinant: the winding flips
  float distance = 0;     // node origin to the eye centre (blend order)
};

// The frame's draws per list, in the order pass 1 records them.
struct DrawLists {
  std::vector<DrawItem> opaque, hull, blend;
};

// What the command buffer has bound, so recording skips (and does not count) redundant binds.
struct BindState {
  VkPipeline pipeline = VK_NULL_HANDLE;
  int materialSet = -1;
  bool frameSet = false;
  VkCullModeFlags cull = ~0u;
  VkFrontFace front = VK_FRONT_FACE_MAX_ENUM;
  int pool = -1;  // GPU-driven path: the vertex pool bound
};

}  // namespace toonbake::rt
