// Pipeline variants (see renderer_impl.h). Only the combinations the loaded
// scene uses are created: per drawn primitive (and each LOD level it may
// switch to) its alpha mode, whether its material is textured, whether the
// level may be cel-shaded per vertex, whether it is skinned, whether it has a
// hull outline; the screen-outline pipeline only when a material asks for it.
// Culling mode and front face are dynamic state, so double-sided and mirrored
// geometry need no variants of their own.
#include <set>

#include "renderer_impl.h"

namespace toonbake::rt {
namespace {

const uint32_t kToonVert[] = {
#include "toon.vert.inc"
};
const uint32_t kToonFrag[] = {
#include "toon.frag.inc"
};
const uint32_t kToonTexturedFrag[] = {
#include "toon_textured.frag.inc"
};
const uint32_t kToonBlendFrag[] = {
#include "toon_blend.frag.inc"
};
const uint32_t kToonBlendTexturedFrag[] = {
#include "toon_blend_textured.frag.inc"
};
const uint32_t kHullVert[] = {
#include "hull.vert.inc"
};
const uint32_t kToonInstancedVert[] = {
#include "toon_instanced.vert.inc"
};
const uint32_t kHullInstancedVert[] = {
#include "hull_instanced.vert.inc"
};
const uint32_t kHullFrag[] = {
#include "hull.frag.inc"
};
// The GPU-driven path's variants (GPU_DRIVEN: per-draw ids from the slot, textures from one array).
const uint32_t kToonGpuVert[] = {
#include "toon_gpu.vert.inc"
};
const uint32_t kToonGpuInstancedVert[] = {
#include "toon_gpu_instanced.vert.inc"
};
const uint32_t kToonGpuFrag[] = {
#include "toon_gpu.frag.inc"
};
const uint32_t kToonGpuTexturedFrag[] = {
#include "toon_gpu_textured.frag.inc"
};
const uint32_t kToonGpuBlendFrag[] = {
#include "toon_gpu_blend.frag.inc"
};
const uint32_t kToonGpuBlendTexturedFrag[] = {
#include "toon_gpu_blend_textured.frag.inc"
};
const uint32_t kHullGpuVert[] = {
#include "hull_gpu.vert.inc"
};
const uint32_t kHullGpuInstancedVert[] = {
#include "hull_gpu_instanced.vert.inc"
};
const uint32_t kHullGpuFrag[] = {
#include "hull_gpu.frag.inc"
};
const uint32_t kFullscreenVert[] = {
#include "fullscreen.vert.inc"
};
const uint32_t kScreenOutlineFrag[] = {
#include "screen_outline.frag.inc"
};

VkShaderModule module(VkDevice d, const uint32_t* code, size_t bytes) {
  VkShaderModuleCreateInfo ci{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  ci.codeSize = bytes;
  ci.pCode = code;
  VkShaderModule m;
  vkCheck(vkCreateShaderModule(d, &ci, nullptr, &m), "vkCreateShaderModule");
  return m;
}

}  // namespace

std::string PipelineKey::name() const {
  std::string n;
  switch (kind) {
    case PipelineKind::Toon: n = "toon"; break;
    case PipelineKind::Blend: n = "toon"; break;
    case PipelineKind::Hull: n = "hullOutline"; break;
    case PipelineKind::ScreenOutline: return "screenOutline";
  }
  if (kind != PipelineKind::Hull) n += alphaMode == 0 ? ":opaque" : alphaMode == 1 ? ":mask" : ":blend";
  if (textured) n += "+textured";
  if (vertexCel) n += "+vertexCel";
  if (skinned) n += "+skinned";
  if (doubleSided) n += "+doubleSided";
  return n;
}

std::vector<PipelineKey> Renderer::Impl::neededPipelines() const {
  std::set<PipelineKey> keys;
  if (gpu) {  // the GPU-driven path: the pipelines its slots were grouped by
    for (const GpuDrawGroup& group : gpu->groups) keys.insert(group.key);
    for (const GpuBlendSlot& b : gpu->blend) keys.insert(b.key);
    for (const gpu::MaterialData& m : materialData)
      if (m.flags.x == 1) keys.insert(PipelineKey{PipelineKind::ScreenOutline});
    return {keys.begin(), keys.end()};
  }
  for (int n : drawn) {
    const Node& node = scene.nodes[size_t(n)];
    std::vector<std::pair<int, bool>> levels = {{n, false}};  // node, may be vertex cel
    if (node.lod)
      for (size_t k = 0; k < node.lod->levels.size(); ++k) {
        const LodLevel& l = node.lod->levels[k];
        const int ln = k == 0 ? n : l.node;
        if (k > 0) levels.push_back({ln, false});
        if (l.vertexCelDistance) levels.push_back({ln, true});
      }
    for (const auto& [ln, vertexCel] : levels) {
      const Node& level = scene.nodes[size_t(ln)];
      const Mesh& mesh = scene.meshes[size_t(level.mesh)];
      for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
        const Primitive& p = mesh.primitives[pi];
        const GpuPrimitive& g = primitives[meshFirstPrimitive[size_t(level.mesh)] + pi];
        if (!p.triangles) continue;
        const int m = materialIndex(p.material);
        const ToonMaterial& mat = m < int(scene.materials.size()) ? scene.materials[size_t(m)] : ToonMaterial{};
        PipelineKey k;
        k.alphaMode = uint8_t(mat.alphaMode);
        k.kind = mat.alphaMode == AlphaMode::Blend ? PipelineKind::Blend : PipelineKind::Toon;
        k.textured = materialTextured[size_t(m)];
        k.vertexCel = vertexCel;
        k.skinned = node.skin >= 0 && g.present(kJoints);
        keys.insert(k);
        if (mat.outlineMode == OutlineMode::Hull && mat.alphaMode != AlphaMode::Blend && g.present(kOutlineNormal)) {
          PipelineKey h;
          h.kind = PipelineKind::Hull;
          h.skinned = k.skinned;
          keys.insert(h);
        }
      }
    }
  }
  for (const gpu::MaterialData& m : materialData)
    if (m.flags.x == 1) {
      PipelineKey s;
      s.kind = PipelineKind::ScreenOutline;
      keys.insert(s);
    }
  return {keys.begin(), keys.end()};
}

void Renderer::Impl::createPipelines() {
  VkDevice d = vk.device;
#define TOONBAKE_MODULE(cpu, gpuDriven) \
  (gpu ? module(d, gpuDriven, sizeof gpuDriven) : module(d, cpu, sizeof cpu))
  VkShaderModule toonVert = instancedStereo ? TOONBAKE_MODULE(kToonInstancedVert, kToonGpuInstancedVert)
                                            : TOONBAKE_MODULE(kToonVert, kToonGpuVert),
                 toonFrag = TOONBAKE_MODULE(kToonFrag, kToonGpuFrag),
                 blendFrag = TOONBAKE_MODULE(kToonBlendFrag, kToonGpuBlendFrag),
                 texturedFrag = TOONBAKE_MODULE(kToonTexturedFrag, kToonGpuTexturedFrag),
                 blendTexturedFrag = TOONBAKE_MODULE(kToonBlendTexturedFrag, kToonGpuBlendTexturedFrag),
                 hullVert = instancedStereo ? TOONBAKE_MODULE(kHullInstancedVert, kHullGpuInstancedVert)
                                            : TOONBAKE_MODULE(kHullVert, kHullGpuVert),
                 hullFrag = TOONBAKE_MODULE(kHullFrag, kHullGpuFrag),
                 fsVert = module(d, kFullscreenVert, sizeof kFullscreenVert),
                 outlineFrag = module(d, kScreenOutlineFrag, sizeof kScreenOutlineFrag);
#undef TOONBAKE_MODULE
  const uint32_t viewMask = layers == 2 && !instancedStereo ? 0b11u : 0u;
  const VkFormat colorFormats[2] = {color.format, normal.format};

  for (const PipelineKey& key : neededPipelines()) {
    if (key.kind == PipelineKind::ScreenOutline) anyScreenOutline = true;
    // Specialization: 0 VERTEX_CEL, 1 SKINNED, 3 ALPHA_MODE (2 unused: TEXTURED is a define).
    // 5 TEXTURE_COUNT: the GPU-driven texture array's used entries (gpu_textures.glsl).
    const uint32_t spec[5] = {key.vertexCel ? 1u : 0u, key.skinned ? 1u : 0u, key.textured ? 1u : 0u, key.alphaMode,
                              gpu ? gpu->textureCount : 0u};
    const VkSpecializationMapEntry entries[5] = {{0, 0, 4}, {1, 4, 4}, {2, 8, 4}, {3, 12, 4}, {5, 16, 4}};
    VkSpecializationInfo si{gpu ? 5u : 4u, entries, sizeof spec, spec};
    VkPipelineShaderStageCreateInfo stages[2] = {{VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO},
                                                 {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO}};
    stages[0].stage = VK_SHADER_STAGE_VERTEX_BIT;
    stages[1].stage = VK_SHADER_STAGE_FRAGMENT_BIT;
    stages[0].pName = stages[1].pName = "main";
    stages[0].pSpecializationInfo = stages[1].pSpecializationInfo = &si;
    std::vector<VkVertexInputBindingDescription> bindings;
    std::vector<VkVertexInputAttributeDescription> attributes;
    auto add = [&](uint32_t binding, uint32_t location) {  // the scene's format for the binding
      bindings.push_back({binding, streamFormats[binding].stride, VK_VERTEX_INPUT_RATE_VERTEX});
      attributes.push_back({location, binding, streamFormats[binding].format, 0});
    };
    switch (key.kind) {
      case PipelineKind::Toon:
      case PipelineKind::Blend:
        stages[0].module = toonVert;
        stages[1].module = key.kind == PipelineKind::Blend ? (key.textured ? blendTexturedFrag : blendFrag)
                                                           : (key.textured ? texturedFrag : toonFrag);
        add(kPosition, 0);
        add(kNormal, 1);
        add(kTexcoord, 2);
        add(kCelNdotL, 3);
        add(kJoints, 4);
        add(kWeights, 5);
        add(kColor, 6);
        add(kToonRim, 7);
        break;
      case PipelineKind::Hull:
        stages[0].module = hullVert;
        stages[1].module = hullFrag;
        add(kPosition, 0);
        add(kJoints, 4);
        add(kWeights, 5);
        add(kOutlineNormal, 6);
        break;
      case PipelineKind::ScreenOutline:
        stages[0].module = fsVert;
        stages[1].module = outlineFrag;
        break;
    }
    VkPipelineVertexInputStateCreateInfo vi{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
    vi.vertexBindingDescriptionCount = uint32_t(bindings.size());
    vi.pVertexBindingDescriptions = bindings.data();
    vi.vertexAttributeDescriptionCount = uint32_t(attributes.size());
    vi.pVertexAttributeDescriptions = attributes.data();
    VkPipelineInputAssemblyStateCreateInfo ia{VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
    ia.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
    VkPipelineViewportStateCreateInfo vp{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
    vp.viewportCount = 1;
    vp.scissorCount = 1;
    VkPipelineRasterizationStateCreateInfo rs{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
    rs.polygonMode = VK_POLYGON_MODE_FILL;
    rs.lineWidth = 1;
    rs.cullMode = VK_CULL_MODE_NONE;  // dynamic, except for the outline pass
    rs.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
    // GPU-driven: static, so nothing changes inside an indirect draw (mirrored
    // objects have their triangles reversed instead of a front-face flip).
    if (gpu && key.kind != PipelineKind::ScreenOutline)
      rs.cullMode = key.kind == PipelineKind::Hull ? VK_CULL_MODE_FRONT_BIT
                    : key.doubleSided              ? VK_CULL_MODE_NONE
                                                   : VK_CULL_MODE_BACK_BIT;
    VkPipelineMultisampleStateCreateInfo ms{VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
    ms.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
    VkPipelineDepthStencilStateCreateInfo ds{VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
    ds.depthTestEnable = key.kind != PipelineKind::ScreenOutline;
    ds.depthWriteEnable = key.kind == PipelineKind::Toon || key.kind == PipelineKind::Hull;
    ds.depthCompareOp = VK_COMPARE_OP_LESS_OR_EQUAL;
    VkPipelineColorBlendAttachmentState blend[2] = {};
    for (auto& b : blend) b.colorWriteMask = 0xF;
    if (key.kind == PipelineKind::Blend) {
      blend[0].blendEnable = VK_TRUE;
      blend[0].srcColorBlendFactor = VK_BLEND_FACTOR_SRC_ALPHA;
      blend[0].dstColorBlendFactor = VK_BLEND_FACTOR_ONE_MINUS_SRC_ALPHA;
      blend[0].colorBlendOp = VK_BLEND_OP_ADD;
      blend[0].srcAlphaBlendFactor = VK_BLEND_FACTOR_ONE;
      blend[0].dstAlphaBlendFactor = VK_BLEND_FACTOR_ONE_MINUS_SRC_ALPHA;
      blend[0].alphaBlendOp = VK_BLEND_OP_ADD;
    }
    const bool twoTargets = key.kind != PipelineKind::ScreenOutline;
    if (key.kind == PipelineKind::Blend) blend[1].colorWriteMask = 0;  // the normal target stays the opaque surface's
    VkPipelineColorBlendStateCreateInfo cb{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
    cb.attachmentCount = twoTargets ? 2 : 1;
    cb.pAttachments = blend;
    std::vector<VkDynamicState> dyn = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
    if (key.kind != PipelineKind::ScreenOutline) {
      if (!gpu) {
        dyn.push_back(VK_DYNAMIC_STATE_CULL_MODE);
        dyn.push_back(VK_DYNAMIC_STATE_FRONT_FACE);
      }
      dyn.push_back(VK_DYNAMIC_STATE_VERTEX_INPUT_BINDING_STRIDE);
    }
    VkPipelineDynamicStateCreateInfo dy{VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO};
    dy.dynamicStateCount = uint32_t(dyn.size());
    dy.pDynamicStates = dyn.data();
    VkPipelineRenderingCreateInfo ri{VK_STRUCTURE_TYPE_PIPELINE_RENDERING_CREATE_INFO};
    ri.viewMask = key.kind == PipelineKind::ScreenOutline ? 0 : viewMask;  // layered instead (fullscreen.vert)
    ri.colorAttachmentCount = twoTargets ? 2 : 1;
    ri.pColorAttachmentFormats = colorFormats;
    ri.depthAttachmentFormat = key.kind == PipelineKind::ScreenOutline ? VK_FORMAT_UNDEFINED : depth.format;
    VkGraphicsPipelineCreateInfo pci{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO};
    pci.pNext = &ri;
    pci.stageCount = 2;
    pci.pStages = stages;
    pci.pVertexInputState = &vi;
    pci.pInputAssemblyState = &ia;
    pci.pViewportState = &vp;
    pci.pRasterizationState = &rs;
    pci.pMultisampleState = &ms;
    pci.pDepthStencilState = &ds;
    pci.pColorBlendState = &cb;
    pci.pDynamicState = &dy;
    pci.layout = key.kind == PipelineKind::ScreenOutline ? outlinePipelineLayout
                 : gpu                                   ? gpu->geometryLayout
                                                         : geometryLayout;
    VkPipeline p;
    vkCheck(vkCreateGraphicsPipelines(d, VK_NULL_HANDLE, 1, &pci, nullptr, &p), "vkCreateGraphicsPipelines");
    pipelines[key] = p;
  }
  for (VkShaderModule m :
       {toonVert, toonFrag, blendFrag, texturedFrag, blendTexturedFrag, hullVert, hullFrag, fsVert, outlineFrag})
    vkDestroyShaderModule(d, m, nullptr);
}

}  // namespace toonbake::rt
