// One frame (see renderer_impl.h): views, LOD choice, frustum culling, the
// sorted draw list, command recording for the two passes, submission,
// readback and stats. renderFrame reads as the list of these steps.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>

#include <glm/gtc/matrix_access.hpp>

#include "renderer_impl.h"
#include "frame_types.h"
#include "view_math.h"

namespace toonbake::rt {

namespace {

using Clock = std::chrono::steady_clock;

// The views (mono, or two eyes ± ipd/2 along the camera's right vector): the
// GPU's view-projections and eyes, the culling planes and the eye centre.
// `origin`: what the GPU's matrices are relative to (the CPU path: the eye;
// the GPU-driven path: its fixed anchor, so its object table stays valid).
FrameViews cameraViews(const Camera& camera, const RenderOptions& options, uint32_t layers,
                       const glm::dvec3& origin) {
  FrameViews views;
  const float aspect = float(options.width) / float(options.height);
  const float fovY = camera.fovYDegrees * 3.14159265f / 180.0f;
  const glm::mat4 proj = perspective(fovY, aspect, camera.nearZ, camera.farZ);
  const glm::vec3 eye = toGlm(camera.eye), target = toGlm(camera.target), up = toGlm(camera.up);
  const glm::vec3 forward = normalizeOr(target - eye);
  glm::vec3 right = glm::cross(forward, up);
  right = glm::dot(right, right) < 1e-12f ? glm::vec3(1, 0, 0) : normalizeOr(right);
  // Camera-relative rendering: what the GPU gets (view matrices, eye, model
  // and joint matrices) is expressed relative to the camera, so a level far
  // from the world origin (1e5 m) keeps float precision near the viewer
  // instead of losing it in view × model. Culling stays in world space.
  // The subtraction is in double, on the double world matrices (Mat4d), so
  // nothing is rounded to float at world scale; eye offsets (stereo) are added
  // to the relative eye, never to a world coordinate.
  views.origin = origin;
  // Zero for the CPU path, whose origin is the eye: the sums below are then exactly the offsets.
  const glm::vec3 eyeBase(glm::dvec3(eye) - origin);
  glm::vec3 eyes[2];
  for (uint32_t v = 0; v < 2; ++v) {
    const float offset = layers == 2 ? (v == 0 ? -0.5f : 0.5f) * options.ipd : 0.0f;
    const glm::vec3 eyeRel = eyeBase + right * offset;
    eyes[v] = eye + right * offset;
    const glm::mat4 vp = product(proj, lookAt(eyes[v], target + right * offset, up));
    const glm::vec3 targetRel = glm::vec3(glm::dvec3(target) - views.origin) + right * offset;
    views.frame.viewProj[v] = toGpu(product(proj, lookAt(eyeRel, targetRel, up)));
    views.frame.eye[v] = {eyeRel.x, eyeRel.y, eyeRel.z, 1};
    views.planes[v] = frustumPlanes(vp);
  }
  views.centreEye = (eyes[0] + eyes[layers - 1]) / 2.0f;
  return views;
}

// The key light: the first directional light of the drawn scene (its -Z), else from above-front-left.
glm::vec3 keyLightDirection(const BakedScene& scene, const std::vector<Mat4d>& world) {
  for (size_t n = 0; n < scene.nodes.size(); ++n) {
    const int l = scene.nodes[n].light;
    if (l >= 0 && scene.lights[size_t(l)])
      return normalizeOr(glm::vec3(glm::make_vec3(&world[n][8])));  // -(-Z), the +Z column: towards the light
  }
  return normalizeOr({-0.4f, 0.8f, 0.45f});
}

// Culling: whether the node's bounds, boxed in world space, are outside every view's frustum.
bool outsideAllViews(const BakedScene& scene, int drawNode, const glm::dmat4& world, const FrameViews& views,
                     uint32_t layers) {
  Vec3 lo, hi;
  if (!nodeLocalBounds(scene, drawNode, lo, hi)) return false;
  glm::vec3 wlo(INFINITY), whi(-INFINITY);
  growByTransformedBox(world, toGlm(lo), toGlm(hi), wlo, whi);
  bool outside = true;
  for (uint32_t v = 0; v < layers; ++v) outside &= boxOutside(views.planes[v], wlo, whi);
  return outside;
}

// Draw order: opaque by pipeline, then texture set (fewest binds), then
// material; hulls by pipeline; blended back to front.
void sortDrawLists(DrawLists& lists) {
  std::stable_sort(lists.opaque.begin(), lists.opaque.end(), [](const DrawItem& a, const DrawItem& b) {
    return std::tie(a.key, a.textureSet, a.material) < std::tie(b.key, b.textureSet, b.material);
  });
  std::stable_sort(lists.hull.begin(), lists.hull.end(),
                   [](const DrawItem& a, const DrawItem& b) { return a.key < b.key; });
  std::stable_sort(lists.blend.begin(), lists.blend.end(),
                   [](const DrawItem& a, const DrawItem& b) { return a.distance > b.distance; });
}

// What one geometry or hull draw adds to the stats.
void countDraw(const DrawItem& item, FrameStats& stats) {
  ++stats.drawCalls;
  stats.trianglesSubmitted += uint64_t(item.primitive->elementCount / 3) * item.instanceCount;
  if (item.key.kind == PipelineKind::Hull) {
    ++stats.hullOutlineDraws;
  } else {
    ++stats.geometryDraws;
    if (item.key.vertexCel) ++stats.vertexCelDraws;
    if (stats.lodLevelDraws.size() <= item.lodLevel) stats.lodLevelDraws.resize(item.lodLevel + 1, 0);
    ++stats.lodLevelDraws[item.lodLevel];
  }
}

// One dynamic-rendering attachment.
VkRenderingAttachmentInfo attachment(VkImageView view, VkImageLayout layout, VkAttachmentLoadOp load,
                                     VkAttachmentStoreOp store, VkClearValue clear) {
  VkRenderingAttachmentInfo a{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
  a.imageView = view;
  a.imageLayout = layout;
  a.loadOp = load;
  a.storeOp = store;
  a.clearValue = clear;
  return a;
}

// The sky colour pass 1 clears to (pass 2 loads; it passes the same value, unused).
VkClearValue skyClear() {
  VkClearValue sky{};
  sky.color = {{0.42f, 0.5f, 0.6f, 1.0f}};
  return sky;
}

// The stages the render targets' barriers wait on and for.
constexpr VkPipelineStageFlags2 kColorStage = VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT;
constexpr VkPipelineStageFlags2 kDepthStages =
    VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT;

}  // namespace

size_t Renderer::Impl::lodLevel(int node, float distance) const {
  const Node& n = scene.nodes[size_t(node)];
  if (!n.lod) return 0;
  size_t level = 0;
  for (size_t k = 1; k < n.lod->levels.size(); ++k)
    if (distance >= n.lod->levels[k].switchDistance) level = k;
  return level;
}

RenderedImage Renderer::Impl::renderFrame(const Camera& camera, FrameStats* statsOut) {
  const auto start = Clock::now();
  FrameStats stats = setupStats();
  FrameViews views = cameraViews(camera, options, layers, gpu ? gpu->anchor : glm::dvec3(toGlm(camera.eye)));
  writeJointMatrices(views.origin);
  writeFrameData(camera, views.frame);
  // The GPU-driven path culls on the GPU; the CPU only orders the blended slots.
  const DrawLists lists = gpu ? DrawLists{} : buildDrawLists(views, stats);
  if (gpu) prepareGpuDrivenFrame(views, stats);
  recordFrame(lists, stats);
  submitAndWait(start, stats);
  readQueryResults(stats);
  if (gpu) readCullStats(stats);
  stats.validationMessages = vk.validationMessages;
  RenderedImage image = readbackImage();
  if (statsOut) *statsOut = std::move(stats);
  return image;
}

// The stats that describe the renderer rather than the frame.
FrameStats Renderer::Impl::setupStats() const {
  FrameStats stats;
  stats.views = layers;
  stats.device = vk.deviceName;
  stats.gpuVertexIndexBytes = gpu ? gpu->residentBytes() : geometry.size;
  stats.path = gpu ? "gpu-driven" : "cpu";
  if (!gpu && options.gpuDriven) stats.path += " (" + gpuDrivenRefusal + ")";
  stats.gpuTextureBytes = textureBytes;
  stats.vulkanApi = vk.apiDescription();
  for (const auto& [key, p] : pipelines) stats.pipelines.push_back(key.name());
  return stats;
}

// Skinning on the GPU: every skinned node's joint matrices (joint world × inverse bind), camera-relative.
void Renderer::Impl::writeJointMatrices(const glm::dvec3& origin) {
  auto* joints = static_cast<gpu::mat4*>(jointBuffer.mapped);
  for (const auto& [n, base] : jointBase) {
    const Skin& skin = scene.skins[size_t(scene.nodes[size_t(n)].skin)];
    for (size_t j = 0; j < skin.joints.size(); ++j) {
      const glm::dmat4 joint =
          product(toGlm(world[size_t(skin.joints[j])]), glm::dmat4(toGlm(skin.inverseBindMatrices[j])));
      joints[base + j] = toGpu(cameraRelative(joint, origin));
    }
  }
}

// The per-frame uniform block: the views, the key light, viewport and outline thresholds.
void Renderer::Impl::writeFrameData(const Camera& camera, gpu::FrameData& frame) {
  const glm::vec3 toLight = keyLightDirection(scene, world);
  frame.lightDir = {toLight.x, toLight.y, toLight.z, 0};
  frame.viewport = {float(options.width), float(options.height), 1.0f / float(options.width),
                    1.0f / float(options.height)};
  frame.clip = {camera.nearZ, camera.farZ, options.depthEdge, options.normalEdge};
  std::memcpy(frameBuffer.mapped, &frame, sizeof frame);
}

// LOD: the level node n draws at its distance from the eye centre (0 and the
// node itself without a table), and whether that level shades per vertex.
LodChoice Renderer::Impl::chooseLod(int n, const glm::dmat4& w, const glm::vec3& centreEye) const {
  const Node& node = scene.nodes[size_t(n)];
  LodChoice choice;
  choice.drawNode = n;
  if (!node.lod) return choice;
  choice.distance = glm::length(centreEye - transformToFloat(w, toGlm(node.lod->center)));
  if (node.lod->levels.size() > 1) {
    choice.level = lodLevel(n, choice.distance);
    if (choice.level > 0) choice.drawNode = node.lod->levels[choice.level].node;
  }
  const std::optional<float>& celFrom = node.lod->levels[choice.level].vertexCelDistance;
  choice.vertexCel = celFrom && choice.distance >= *celFrom;
  return choice;
}

// The draw lists: per drawn node its LOD level, culling, instance data and one
// item per primitive; then each list sorted into its draw order.
DrawLists Renderer::Impl::buildDrawLists(const FrameViews& views, FrameStats& stats) {
  DrawLists lists;
  uint32_t instanceCursor = 0;
  for (int n : drawn) {
    const glm::dmat4 w = toGlm(world[size_t(n)]);
    const LodChoice lod = chooseLod(n, w, views.centreEye);
    const bool skinned = scene.nodes[size_t(n)].skin >= 0;
    if (options.culling && !skinned && outsideAllViews(scene, lod.drawNode, w, views, layers)) {
      ++stats.nodesCulled;
      continue;
    }
    ++stats.nodesDrawn;
    const uint32_t first = instanceCursor;
    writeInstances(scene.nodes[size_t(lod.drawNode)], w, views.origin, instanceCursor);
    NodeDraw node;
    node.node = n;
    node.lod = lod;
    node.firstInstance = first;
    node.instanceCount = instanceCursor - first;
    node.mirrored = isMirrored(glm::mat4(w));
    node.distance = glm::length(transformToFloat(w, glm::vec3(0)) - views.centreEye);
    appendPrimitiveDraws(node, lists);
  }
  sortDrawLists(lists);
  return lists;
}

// Instancing: the node's world × each of its instances (level nodes carry the
// same instances), camera-relative, with normal matrices, at the cursor.
void Renderer::Impl::writeInstances(const Node& geometryNode, const glm::dmat4& w, const glm::dvec3& origin,
                                    uint32_t& cursor) {
  auto* instanceData = static_cast<gpu::InstanceData*>(instanceBuffer.mapped);
  if (geometryNode.instances.empty()) {
    instanceData[cursor++] = {toGpu(cameraRelative(w, origin)), toGpu(normalMatrix(glm::mat4(w)))};
    return;
  }
  for (const Mat4f& inst : geometryNode.instances) {
    const glm::dmat4 m = product(w, glm::dmat4(toGlm(inst)));
    instanceData[cursor++] = {toGpu(cameraRelative(m, origin)), toGpu(normalMatrix(glm::mat4(m)))};
  }
}

// One draw item per triangle primitive of the drawn level's mesh, into the
// opaque or blend list, plus its inverted-hull item where the material has one.
void Renderer::Impl::appendPrimitiveDraws(const NodeDraw& node, DrawLists& lists) const {
  const int drawNode = node.lod.drawNode;
  const Node& geometryNode = scene.nodes[size_t(drawNode)];
  const bool skinned = scene.nodes[size_t(node.node)].skin >= 0;
  const Mesh& mesh = scene.meshes[size_t(geometryNode.mesh)];
  auto morphed = morphedFirstPrimitive.find(drawNode);
  const size_t firstPrimitive =
      morphed != morphedFirstPrimitive.end() ? morphed->second : meshFirstPrimitive[size_t(geometryNode.mesh)];
  for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
    const GpuPrimitive& g = primitives[firstPrimitive + pi];
    if (!g.triangles || g.elementCount == 0) continue;
    const int m = materialIndex(mesh.primitives[pi].material);
    const gpu::MaterialData& md = materialData[size_t(m)];
    const bool doubleSided = m < int(scene.materials.size()) && scene.materials[size_t(m)].doubleSided;
    DrawItem item;
    item.material = m;
    item.textureSet = materialSetId[size_t(m)];
    item.primitive = &g;
    item.firstInstance = node.firstInstance;
    item.instanceCount = node.instanceCount;
    item.distance = node.distance;
    item.celFromAttribute = g.present(kCelNdotL) ? 1u : 0u;
    item.lodLevel = node.lod.level;
    item.key.alphaMode = uint8_t(md.flags.y);
    item.key.kind = md.flags.y == 2 ? PipelineKind::Blend : PipelineKind::Toon;
    item.key.textured = materialTextured[size_t(m)];
    item.key.vertexCel = node.lod.vertexCel;
    item.key.skinned = skinned && g.present(kJoints);
    item.cull = doubleSided ? VK_CULL_MODE_NONE : VK_CULL_MODE_BACK_BIT;
    item.front = node.mirrored ? VK_FRONT_FACE_CLOCKWISE : VK_FRONT_FACE_COUNTER_CLOCKWISE;
    if (item.key.skinned) item.jointBase = jointBase.at(node.node);
    (item.key.kind == PipelineKind::Blend ? lists.blend : lists.opaque).push_back(item);
    if ((md.flags.x == 2 || md.flags.x == 3) && md.flags.y != 2 && g.present(kOutlineNormal)) {
      DrawItem h = item;
      h.key = PipelineKey{};
      h.key.kind = PipelineKind::Hull;
      h.key.skinned = item.key.skinned;
      h.cull = VK_CULL_MODE_FRONT_BIT;  // inverted hull: only the shell's back faces show
      lists.hull.push_back(h);
    }
  }
}

// The frame's command buffer: queries around pass 1 (geometry) and pass 2
// (screen outline), then the copy of the colour target for readback.
void Renderer::Impl::recordFrame(const DrawLists& lists, FrameStats& stats) {
  vkCheck(vkResetCommandBuffer(cmd, 0), "vkResetCommandBuffer");
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  vkCheck(vkBeginCommandBuffer(cmd, &bi), "vkBeginCommandBuffer");
  vkCmdResetQueryPool(cmd, timestamps, 0, 2);
  vkCmdResetQueryPool(cmd, statistics, 0, 1);
  vk.commands.writeTimestamp2(cmd, VK_PIPELINE_STAGE_2_TOP_OF_PIPE_BIT, timestamps, 0);
  vkCmdBeginQuery(cmd, statistics, 0, 0);

  if (gpu) recordCulling();
  BindState bound;
  recordGeometryPass(lists, bound, stats);
  if (anyScreenOutline) recordScreenOutlinePass(bound, stats);

  vkCmdEndQuery(cmd, statistics, 0);
  vk.commands.writeTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, timestamps, 1);
  recordReadbackCopy();
  vkCheck(vkEndCommandBuffer(cmd), "vkEndCommandBuffer");
}

// Dynamic rendering over the full target, with the flipped viewport; multiview
// passes render one layer with a view mask, the others all layers.
void Renderer::Impl::beginRendering(const VkRenderingAttachmentInfo* colors, uint32_t colorCount,
                                    const VkRenderingAttachmentInfo* depthAttachment, bool multiview) {
  VkRenderingInfo ri{VK_STRUCTURE_TYPE_RENDERING_INFO};
  ri.renderArea = {{0, 0}, {options.width, options.height}};
  ri.layerCount = multiview ? 1 : layers;
  ri.viewMask = multiview && layers == 2 ? 0b11u : 0u;
  ri.colorAttachmentCount = colorCount;
  ri.pColorAttachments = colors;
  ri.pDepthAttachment = depthAttachment;
  vk.commands.beginRendering(cmd, &ri);
  VkViewport viewport{0, float(options.height), float(options.width), -float(options.height), 0, 1};
  VkRect2D scissor{{0, 0}, {options.width, options.height}};
  vkCmdSetViewport(cmd, 0, 1, &viewport);
  vkCmdSetScissor(cmd, 0, 1, &scissor);
}

// Pass 1: opaque, mask, hull outlines, then blended geometry back to front
// (depth tested, not written; the normal target keeps the opaque surface).
// The targets come in undefined and leave ready for the outline pass to sample.
void Renderer::Impl::recordGeometryPass(const DrawLists& lists, BindState& bound, FrameStats& stats) {
  vk.imageBarrier(cmd, color.image, VK_IMAGE_ASPECT_COLOR_BIT, layers, VK_IMAGE_LAYOUT_UNDEFINED,
                  VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_PIPELINE_STAGE_2_COPY_BIT, 0, kColorStage,
                  VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT);
  vk.imageBarrier(cmd, normal.image, VK_IMAGE_ASPECT_COLOR_BIT, layers, VK_IMAGE_LAYOUT_UNDEFINED,
                  VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, 0, kColorStage,
                  VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT);
  vk.imageBarrier(cmd, depth.image, VK_IMAGE_ASPECT_DEPTH_BIT, layers, VK_IMAGE_LAYOUT_UNDEFINED,
                  VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
                  VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT | kDepthStages, 0, kDepthStages,
                  VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT);

  VkClearValue none{}, far{};
  far.depthStencil = {1.0f, 0};
  const VkRenderingAttachmentInfo colors[2] = {
      attachment(color.view, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_ATTACHMENT_LOAD_OP_CLEAR,
                 VK_ATTACHMENT_STORE_OP_STORE, skyClear()),
      attachment(normal.view, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_ATTACHMENT_LOAD_OP_CLEAR,
                 VK_ATTACHMENT_STORE_OP_STORE, none)};
  const VkRenderingAttachmentInfo depthAttachment =
      attachment(depth.view, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL, VK_ATTACHMENT_LOAD_OP_CLEAR,
                 VK_ATTACHMENT_STORE_OP_STORE, far);
  stats.lodLevelDraws.assign(1, 0);
  beginRendering(colors, 2, &depthAttachment, !instancedStereo);
  if (gpu) {
    recordIndirectDraws(bound, stats);
  } else {
    recordDraws(lists.opaque, bound, stats);
    recordDraws(lists.hull, bound, stats);
    recordDraws(lists.blend, bound, stats);
  }
  vk.commands.endRendering(cmd);

  vk.imageBarrier(cmd, normal.image, VK_IMAGE_ASPECT_COLOR_BIT, layers, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                  VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, kColorStage, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
                  VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
  vk.imageBarrier(cmd, depth.image, VK_IMAGE_ASPECT_DEPTH_BIT, layers, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
                  VK_IMAGE_LAYOUT_DEPTH_STENCIL_READ_ONLY_OPTIMAL, kDepthStages,
                  VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
                  VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT | kDepthStages,
                  VK_ACCESS_2_SHADER_SAMPLED_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT);
}

// The draws of one list, binding only what changed, and their stats.
void Renderer::Impl::recordDraws(const std::vector<DrawItem>& items, BindState& bound, FrameStats& stats) {
  const uint32_t drawCopies = instancedStereo ? 2u : 1u;  // instances per eye
  for (const DrawItem& item : items) {
    VkPipeline p = pipelines.at(item.key);
    if (p != bound.pipeline) {
      vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, p);
      bound.pipeline = p;
      ++stats.pipelineBinds;
    }
    if (!bound.frameSet) {
      vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, geometryLayout, 0, 1, &frameSet, 0, nullptr);
      bound.frameSet = true;
      ++stats.descriptorBinds;
    }
    if (item.key.textured && bound.materialSet != item.textureSet) {
      vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, geometryLayout, 1, 1,
                              &materialSets[size_t(item.material)], 0, nullptr);
      bound.materialSet = item.textureSet;
      ++stats.descriptorBinds;
    }
    if (item.cull != bound.cull) {
      vk.commands.setCullMode(cmd, item.cull);
      bound.cull = item.cull;
    }
    if (item.front != bound.front) {
      vk.commands.setFrontFace(cmd, item.front);
      bound.front = item.front;
    }
    gpu::DrawConstants dc{{uint32_t(item.material), item.celFromAttribute, item.jointBase, 0}};
    vkCmdPushConstants(cmd, geometryLayout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof dc,
                       &dc);
    bindVertexStreams(*item.primitive);
    if (item.primitive->indexOffset != kAbsent) {
      vkCmdBindIndexBuffer(cmd, geometry.buffer, item.primitive->indexOffset, item.primitive->indexType);
      vkCmdDrawIndexed(cmd, item.primitive->elementCount, item.instanceCount * drawCopies, 0, 0, item.firstInstance);
    } else {
      vkCmdDraw(cmd, item.primitive->elementCount, item.instanceCount * drawCopies, 0, item.firstInstance);
    }
    countDraw(item, stats);
  }
}

// Every vertex binding: the primitive's stream in the geometry buffer.
void Renderer::Impl::bindVertexStreams(const GpuPrimitive& primitive) {
  bindVertexBuffer(geometry.buffer, primitive.offsets);
}

// Every vertex binding: `buffer` at offsets[b] with the scene's stride, or the
// constant buffer with stride 0 where offsets[b] is kAbsent (zeros; ones for COLOR_0).
void Renderer::Impl::bindVertexBuffer(VkBuffer buffer, const VkDeviceSize* streamOffsets) {
  VkBuffer buffers[kBindingCount];
  VkDeviceSize offsets[kBindingCount], stride[kBindingCount];
  for (uint32_t b = 0; b < kBindingCount; ++b) {
    const bool present = streamOffsets[b] != kAbsent;
    buffers[b] = present ? buffer : zeros.buffer;
    offsets[b] = present ? streamOffsets[b] : b == kColor ? (onesAreBytes(Binding(b)) ? kOnesBytesOffset : kOnesOffset) : 0;
    stride[b] = present ? streamFormats[b].stride : 0;
  }
  vk.commands.bindVertexBuffers2(cmd, 0, kBindingCount, buffers, offsets, nullptr, stride);
}

// Pass 2: screen-space outline, one full-screen triangle; in stereo one draw
// of two instances into the two layers (fullscreen.vert says why not multiview).
void Renderer::Impl::recordScreenOutlinePass(BindState& bound, FrameStats& stats) {
  const VkRenderingAttachmentInfo loadColor =
      attachment(color.view, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_ATTACHMENT_LOAD_OP_LOAD,
                 VK_ATTACHMENT_STORE_OP_STORE, skyClear());
  vk.imageBarrier(cmd, color.image, VK_IMAGE_ASPECT_COLOR_BIT, layers, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                  VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, kColorStage, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
                  kColorStage, VK_ACCESS_2_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT);
  beginRendering(&loadColor, 1, nullptr, false);
  PipelineKey k;
  k.kind = PipelineKind::ScreenOutline;
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipelines.at(k));
  bound.pipeline = pipelines.at(k);
  ++stats.pipelineBinds;
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, outlinePipelineLayout, 0, 1, &outlineSet, 0, nullptr);
  ++stats.descriptorBinds;
  bound.frameSet = false;  // a different layout was bound at set 0
  bound.materialSet = -1;
  vkCmdDraw(cmd, 3, layers, 0, 0);
  ++stats.drawCalls;
  ++stats.screenOutlineDraws;
  stats.trianglesSubmitted += 1;  // per view, as for the multiview draws
  vk.commands.endRendering(cmd);
}

// Readback: the colour target into the host-visible buffer, made visible to the host.
void Renderer::Impl::recordReadbackCopy() {
  vk.imageBarrier(cmd, color.image, VK_IMAGE_ASPECT_COLOR_BIT, layers, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                  VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, kColorStage, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
                  VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_READ_BIT);
  VkBufferImageCopy region{};
  region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, layers};
  region.imageExtent = {options.width, options.height, 1};
  vkCmdCopyImageToBuffer(cmd, color.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, readback.buffer, 1, &region);
  VkBufferMemoryBarrier2 hostRead{VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER_2};
  hostRead.srcStageMask = VK_PIPELINE_STAGE_2_COPY_BIT;
  hostRead.srcAccessMask = VK_ACCESS_2_TRANSFER_WRITE_BIT;
  hostRead.dstStageMask = VK_PIPELINE_STAGE_2_HOST_BIT;
  hostRead.dstAccessMask = VK_ACCESS_2_HOST_READ_BIT;
  hostRead.srcQueueFamilyIndex = hostRead.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  hostRead.buffer = readback.buffer;
  hostRead.size = VK_WHOLE_SIZE;
  VkDependencyInfo dep{VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
  dep.bufferMemoryBarrierCount = 1;
  dep.pBufferMemoryBarriers = &hostRead;
  vk.commands.pipelineBarrier2(cmd, &dep);
}

// Submission: the frame's commands, waited for; cpuMs is the CPU side up to the submit.
void Renderer::Impl::submitAndWait(std::chrono::steady_clock::time_point start, FrameStats& stats) {
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd;
  vkCheck(vkResetFences(vk.device, 1, &fence), "vkResetFences");
  vkCheck(vkQueueSubmit(vk.queue, 1, &si, fence), "vkQueueSubmit");
  stats.cpuMs = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  vkCheck(vkWaitForFences(vk.device, 1, &fence, VK_TRUE, UINT64_MAX), "vkWaitForFences");
}

// GPU time from the two timestamps and the pipeline statistics of the frame.
void Renderer::Impl::readQueryResults(FrameStats& stats) {
  uint64_t ts[2] = {0, 0};
  vkCheck(vkGetQueryPoolResults(vk.device, timestamps, 0, 2, sizeof ts, ts, 8,
                                VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
          "vkGetQueryPoolResults");
  stats.gpuMs = double(ts[1] - ts[0]) * double(vk.properties.limits.timestampPeriod) / 1e6;
  uint64_t ps[4] = {0, 0, 0, 0};
  vkCheck(vkGetQueryPoolResults(vk.device, statistics, 0, 1, sizeof ps, ps, sizeof ps,
                                VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
          "vkGetQueryPoolResults");
  // Results come in bit order: input assembly primitives, vertex invocations, clipping invocations, fragment
  // invocations.
  stats.statistics = {ps[0], ps[1], ps[2], ps[3]};
}

// The read-back colour target as the caller's image, alpha forced opaque.
RenderedImage Renderer::Impl::readbackImage() const {
  RenderedImage image;
  image.width = options.width;
  image.height = options.height;
  image.layers = layers;
  image.rgba.resize(size_t(options.width) * options.height * 4 * layers);
  std::memcpy(image.rgba.data(), readback.mapped, image.rgba.size());
  for (size_t i = 3; i < image.rgba.size(); i += 4) image.rgba[i] = 255;
  return image;
}

}  // namespace toonbake::rt
