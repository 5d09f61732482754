// One frame (see renderer_impl.h): views, LOD choice, frustum culling, the
// sorted draw list, command recording for the three passes, submission,
// readback and stats.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>

#include "renderer_impl.h"

namespace toonbake::rt {
namespace {

using Clock = std::chrono::steady_clock;

Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 cross(const Vec3& a, const Vec3& b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
float dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 normalize(const Vec3& a) {
  const float l = std::sqrt(dot(a, a));
  return l > 0 ? Vec3{a[0] / l, a[1] / l, a[2] / l} : Vec3{0, 0, 1};
}

Mat4f lookAt(const Vec3& eye, const Vec3& target, const Vec3& upHint) {
  const Vec3 f = normalize(sub(target, eye));
  Vec3 s = cross(f, upHint);
  if (dot(s, s) < 1e-12f) s = cross(f, Vec3{0, 0, 1});
  s = normalize(s);
  const Vec3 u = cross(s, f);
  return {s[0], u[0], -f[0], 0, s[1], u[1], -f[1], 0, s[2], u[2], -f[2], 0, -dot(s, eye), -dot(u, eye), dot(f, eye), 1};
}

// Right-handed, depth 0 (near) .. 1 (far); the viewport's negative height flips y.
Mat4f perspective(float fovY, float aspect, float n, float f) {
  const float t = 1.0f / std::tan(fovY / 2);
  Mat4f m{};
  m[0] = t / aspect;
  m[5] = t;
  m[10] = f / (n - f);
  m[11] = -1;
  m[14] = n * f / (n - f);
  return m;
}

Mat4f normalMatrix(const Mat4f& m) {
  // Inverse transpose of the upper 3x3 = cofactor matrix / det.
  const float d = det3(m);
  const float k = std::fabs(d) > 1e-30f ? 1.0f / d : 0.0f;
  Mat4f r{};
  r[0] = (m[5] * m[10] - m[6] * m[9]) * k;
  r[1] = (m[6] * m[8] - m[4] * m[10]) * k;
  r[2] = (m[4] * m[9] - m[5] * m[8]) * k;
  r[4] = (m[2] * m[9] - m[1] * m[10]) * k;
  r[5] = (m[0] * m[10] - m[2] * m[8]) * k;
  r[6] = (m[1] * m[8] - m[0] * m[9]) * k;
  r[8] = (m[1] * m[6] - m[2] * m[5]) * k;
  r[9] = (m[2] * m[4] - m[0] * m[6]) * k;
  r[10] = (m[0] * m[5] - m[1] * m[4]) * k;
  r[15] = 1;
  return r;
}

// Frustum planes (a, b, c, d with ax+by+cz+d >= 0 inside) of a view-projection matrix.
std::array<std::array<float, 4>, 6> frustumPlanes(const Mat4f& vp) {
  auto row = [&](int r) { return std::array<float, 4>{vp[size_t(r)], vp[size_t(4 + r)], vp[size_t(8 + r)], vp[size_t(12 + r)]}; };
  const auto r0 = row(0), r1 = row(1), r2 = row(2), r3 = row(3);
  std::array<std::array<float, 4>, 6> p;
  for (int i = 0; i < 4; ++i) {
    p[0][size_t(i)] = r3[size_t(i)] + r0[size_t(i)];
    p[1][size_t(i)] = r3[size_t(i)] - r0[size_t(i)];
    p[2][size_t(i)] = r3[size_t(i)] + r1[size_t(i)];
    p[3][size_t(i)] = r3[size_t(i)] - r1[size_t(i)];
    p[4][size_t(i)] = r2[size_t(i)];  // depth 0..1: near is z >= 0
    p[5][size_t(i)] = r3[size_t(i)] - r2[size_t(i)];
  }
  return p;
}

bool boxOutside(const std::array<std::array<float, 4>, 6>& planes, const Vec3& lo, const Vec3& hi) {
  for (const auto& p : planes) {
    const Vec3 v{p[0] >= 0 ? hi[0] : lo[0], p[1] >= 0 ? hi[1] : lo[1], p[2] >= 0 ? hi[2] : lo[2]};
    if (p[0] * v[0] + p[1] * v[1] + p[2] * v[2] + p[3] < 0) return true;
  }
  return false;
}

struct DrawItem {
  PipelineKey key;
  int material = 0;
  const GpuPrimitive* primitive = nullptr;
  uint32_t firstInstance = 0, instanceCount = 1;
  float distance = 0;  // blend ordering
  uint32_t celFromAttribute = 0, jointBase = 0;
  VkCullModeFlags cull = VK_CULL_MODE_BACK_BIT;
  VkFrontFace front = VK_FRONT_FACE_COUNTER_CLOCKWISE;
  size_t lodLevel = 0;
};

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
  FrameStats stats;
  stats.views = layers;
  stats.device = vk.deviceName;
  stats.vulkanApi = vk.apiDescription();
  for (const auto& [key, p] : pipelines) stats.pipelines.push_back(key.name());

  // Views: mono, or two eyes ± ipd/2 along the camera's right vector.
  const float aspect = float(options.width) / float(options.height);
  const float fovY = camera.fovYDegrees * 3.14159265f / 180.0f;
  const Mat4f proj = perspective(fovY, aspect, camera.nearZ, camera.farZ);
  const Vec3 forward = normalize(sub(camera.target, camera.eye));
  Vec3 right = cross(forward, camera.up);
  right = dot(right, right) < 1e-12f ? Vec3{1, 0, 0} : normalize(right);
  gpu::FrameData frame{};
  std::array<std::array<std::array<float, 4>, 6>, 2> planes;
  Vec3 eyes[2];
  // Camera-relative rendering: what the GPU gets (view matrices, eye, model
  // and joint matrices) is expressed relative to the camera, so a level far
  // from the world origin (1e5 m) keeps float precision near the viewer
  // instead of losing it in view × model. Culling stays in world space.
  // The subtraction is in double, on the double world matrices (Mat4d), so
  // nothing is rounded to float at world scale; eye offsets (stereo) are added
  // to the relative eye, never to a world coordinate.
  const std::array<double, 3> origin{camera.eye[0], camera.eye[1], camera.eye[2]};
  auto relative = [&](const Mat4d& m) {  // T(-origin) × m for an affine m
    Mat4f r = toFloat(m);
    for (size_t c = 0; c < 3; ++c) r[12 + c] = float(m[12 + c] - origin[c]);
    return r;
  };
  for (uint32_t v = 0; v < 2; ++v) {
    const float offset = layers == 2 ? (v == 0 ? -0.5f : 0.5f) * options.ipd : 0.0f;
    eyes[v] = {camera.eye[0] + right[0] * offset, camera.eye[1] + right[1] * offset, camera.eye[2] + right[2] * offset};
    const Vec3 target{camera.target[0] + right[0] * offset, camera.target[1] + right[1] * offset, camera.target[2] + right[2] * offset};
    const Mat4f vp = multiply(proj, lookAt(eyes[v], target, camera.up));
    const Vec3 eyeRel{right[0] * offset, right[1] * offset, right[2] * offset};
    const Vec3 targetRel{float(double(camera.target[0]) - origin[0]) + eyeRel[0], float(double(camera.target[1]) - origin[1]) + eyeRel[1],
                         float(double(camera.target[2]) - origin[2]) + eyeRel[2]};
    frame.viewProj[v] = toGpu(multiply(proj, lookAt(eyeRel, targetRel, camera.up)));
    frame.eye[v] = {eyeRel[0], eyeRel[1], eyeRel[2], 1};
    planes[v] = frustumPlanes(vp);
  }
  {
    auto* joints = static_cast<gpu::mat4*>(jointBuffer.mapped);
    for (const auto& [n, base] : jointBase) {
      const Skin& skin = scene.skins[size_t(scene.nodes[size_t(n)].skin)];
      for (size_t j = 0; j < skin.joints.size(); ++j)
        joints[base + j] = toGpu(relative(multiply(world[size_t(skin.joints[j])], skin.inverseBindMatrices[j])));
    }
  }
  // The key light: the first directional light of the drawn scene (its -Z), else from above-front-left.
  Vec3 toLight = normalize({-0.4f, 0.8f, 0.45f});
  for (size_t n = 0; n < scene.nodes.size(); ++n) {
    const int l = scene.nodes[n].light;
    if (l >= 0 && scene.lights[size_t(l)]) {
      const Mat4d& w = world[n];
      toLight = normalize({float(w[8]), float(w[9]), float(w[10])});  // -(-Z): towards the light
      break;
    }
  }
  frame.lightDir = {toLight[0], toLight[1], toLight[2], 0};
  frame.viewport = {float(options.width), float(options.height), 1.0f / float(options.width), 1.0f / float(options.height)};
  frame.clip = {camera.nearZ, camera.farZ, options.depthEdge, options.normalEdge};
  std::memcpy(frameBuffer.mapped, &frame, sizeof frame);

  // Draw list.
  const Vec3 centreEye{(eyes[0][0] + eyes[layers - 1][0]) / 2, (eyes[0][1] + eyes[layers - 1][1]) / 2,
                       (eyes[0][2] + eyes[layers - 1][2]) / 2};
  auto* instanceData = static_cast<gpu::InstanceData*>(instanceBuffer.mapped);
  uint32_t instanceCursor = 0;
  std::vector<DrawItem> opaque, hull, blend;
  for (int n : drawn) {
    const Node& node = scene.nodes[size_t(n)];
    const Mat4d& w = world[size_t(n)];
    float distance = 0;
    size_t level = 0;
    int drawNode = n;
    if (node.lod && node.lod->levels.size() > 1) {
      const Vec3 c = transformPoint(w, node.lod->center);
      const Vec3 d = sub(centreEye, c);
      distance = std::sqrt(dot(d, d));
      level = lodLevel(n, distance);
      if (level > 0) drawNode = node.lod->levels[level].node;
    } else if (node.lod) {
      const Vec3 c = transformPoint(w, node.lod->center);
      const Vec3 d = sub(centreEye, c);
      distance = std::sqrt(dot(d, d));
    }
    const bool vertexCel = node.lod && node.lod->levels[level].vertexCelDistance && distance >= *node.lod->levels[level].vertexCelDistance;
    const bool skinned = node.skin >= 0;
    if (options.culling && !skinned) {
      Vec3 lo, hi;
      if (nodeLocalBounds(scene, drawNode, lo, hi)) {
        Vec3 wlo{INFINITY, INFINITY, INFINITY}, whi{-INFINITY, -INFINITY, -INFINITY};
        for (int corner = 0; corner < 8; ++corner) {
          const Vec3 p = transformPoint(w, {corner & 1 ? hi[0] : lo[0], corner & 2 ? hi[1] : lo[1], corner & 4 ? hi[2] : lo[2]});
          for (size_t c = 0; c < 3; ++c) {
            wlo[c] = std::fmin(wlo[c], p[c]);
            whi[c] = std::fmax(whi[c], p[c]);
          }
        }
        bool outside = true;
        for (uint32_t v = 0; v < layers; ++v) outside &= boxOutside(planes[v], wlo, whi);
        if (outside) {
          ++stats.nodesCulled;
          continue;
        }
      }
    }
    ++stats.nodesDrawn;
    // Instances: the node's world × each instance (level nodes carry the same instances).
    const Node& geometryNode = scene.nodes[size_t(drawNode)];
    const uint32_t first = instanceCursor;
    if (geometryNode.instances.empty()) {
      instanceData[instanceCursor++] = {toGpu(relative(w)), toGpu(normalMatrix(toFloat(w)))};
    } else {
      for (const Mat4f& inst : geometryNode.instances) {
        const Mat4d m = multiply(w, inst);
        instanceData[instanceCursor++] = {toGpu(relative(m)), toGpu(normalMatrix(toFloat(m)))};
      }
    }
    const uint32_t count = instanceCursor - first;
    const bool mirrored = isMirrored(toFloat(w));
    const Vec3 centre = transformPoint(w, {0, 0, 0});
    const Vec3 toCentre = sub(centre, centreEye);
    const Mesh& mesh = scene.meshes[size_t(geometryNode.mesh)];
    auto morphed = morphedFirstPrimitive.find(drawNode);
    const size_t firstPrimitive = morphed != morphedFirstPrimitive.end() ? morphed->second : meshFirstPrimitive[size_t(geometryNode.mesh)];
    for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
      const GpuPrimitive& g = primitives[firstPrimitive + pi];
      if (!g.triangles || g.elementCount == 0) continue;
      const int m = materialIndex(mesh.primitives[pi].material);
      const gpu::MaterialData& md = materialData[size_t(m)];
      const bool doubleSided = m < int(scene.materials.size()) && scene.materials[size_t(m)].doubleSided;
      DrawItem item;
      item.material = m;
      item.primitive = &g;
      item.firstInstance = first;
      item.instanceCount = count;
      item.distance = std::sqrt(dot(toCentre, toCentre));
      item.celFromAttribute = g.present(kCelNdotL) ? 1u : 0u;
      item.lodLevel = level;
      item.key.alphaMode = uint8_t(md.flags.y);
      item.key.kind = md.flags.y == 2 ? PipelineKind::Blend : PipelineKind::Toon;
      item.key.textured = materialTextured[size_t(m)];
      item.key.vertexCel = vertexCel;
      item.key.skinned = skinned && g.present(kJoints);
      item.cull = doubleSided ? VK_CULL_MODE_NONE : VK_CULL_MODE_BACK_BIT;
      item.front = mirrored ? VK_FRONT_FACE_CLOCKWISE : VK_FRONT_FACE_COUNTER_CLOCKWISE;
      if (item.key.skinned) item.jointBase = jointBase.at(n);
      (item.key.kind == PipelineKind::Blend ? blend : opaque).push_back(item);
      if (md.flags.x == 2 && md.flags.y != 2 && g.present(kOutlineNormal)) {
        DrawItem h = item;
        h.key = PipelineKey{};
        h.key.kind = PipelineKind::Hull;
        h.key.skinned = item.key.skinned;
        h.cull = VK_CULL_MODE_FRONT_BIT;  // inverted hull: only the shell's back faces show
        hull.push_back(h);
      }
    }
  }
  std::stable_sort(opaque.begin(), opaque.end(), [](const DrawItem& a, const DrawItem& b) {
    return std::tie(a.key, a.material) < std::tie(b.key, b.material);
  });
  std::stable_sort(hull.begin(), hull.end(), [](const DrawItem& a, const DrawItem& b) { return a.key < b.key; });
  std::stable_sort(blend.begin(), blend.end(), [](const DrawItem& a, const DrawItem& b) { return a.distance > b.distance; });

  // Recording.
  vkCheck(vkResetCommandBuffer(cmd, 0), "vkResetCommandBuffer");
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  vkCheck(vkBeginCommandBuffer(cmd, &bi), "vkBeginCommandBuffer");
  vkCmdResetQueryPool(cmd, timestamps, 0, 2);
  vkCmdResetQueryPool(cmd, statistics, 0, 1);
  vk.commands.writeTimestamp2(cmd, VK_PIPELINE_STAGE_2_TOP_OF_PIPE_BIT, timestamps, 0);
  vkCmdBeginQuery(cmd, statistics, 0, 0);

  const VkPipelineStageFlags2 colorStage = VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT;
  const VkPipelineStageFlags2 depthStages = VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT;
  vk.imageBarrier(cmd, color.image, VK_IMAGE_ASPECT_COLOR_BIT, layers, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
               VK_PIPELINE_STAGE_2_COPY_BIT, 0, colorStage, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT);
  vk.imageBarrier(cmd, normal.image, VK_IMAGE_ASPECT_COLOR_BIT, layers, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
               VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, 0, colorStage, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT);
  vk.imageBarrier(cmd, depth.image, VK_IMAGE_ASPECT_DEPTH_BIT, layers, VK_IMAGE_LAYOUT_UNDEFINED,
               VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT | depthStages, 0, depthStages,
               VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT);

  auto attachment = [](VkImageView view, VkImageLayout layout, VkAttachmentLoadOp load, VkAttachmentStoreOp store,
                       VkClearValue clear) {
    VkRenderingAttachmentInfo a{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
    a.imageView = view;
    a.imageLayout = layout;
    a.loadOp = load;
    a.storeOp = store;
    a.clearValue = clear;
    return a;
  };
  auto beginRendering = [&](const VkRenderingAttachmentInfo* colors, uint32_t colorCount, const VkRenderingAttachmentInfo* depthAttachment,
                            bool multiview) {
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
  };

  VkPipeline boundPipeline = VK_NULL_HANDLE;
  int boundMaterialSet = -1;
  bool frameSetBound = false;
  VkCullModeFlags boundCull = ~0u;
  VkFrontFace boundFront = VK_FRONT_FACE_MAX_ENUM;
  stats.lodLevelDraws.assign(1, 0);
  const uint32_t drawCopies = instancedStereo ? 2u : 1u;  // instances per eye
  auto drawItems = [&](const std::vector<DrawItem>& items) {
    for (const DrawItem& item : items) {
      VkPipeline p = pipelines.at(item.key);
      if (p != boundPipeline) {
        vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, p);
        boundPipeline = p;
        ++stats.pipelineBinds;
      }
      if (!frameSetBound) {
        vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, geometryLayout, 0, 1, &frameSet, 0, nullptr);
        frameSetBound = true;
        ++stats.descriptorBinds;
      }
      if (item.key.textured && boundMaterialSet != item.material) {
        vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, geometryLayout, 1, 1, &materialSets[size_t(item.material)], 0, nullptr);
        boundMaterialSet = item.material;
        ++stats.descriptorBinds;
      }
      if (item.cull != boundCull) {
        vk.commands.setCullMode(cmd, item.cull);
        boundCull = item.cull;
      }
      if (item.front != boundFront) {
        vk.commands.setFrontFace(cmd, item.front);
        boundFront = item.front;
      }
      gpu::DrawConstants dc{{uint32_t(item.material), item.celFromAttribute, item.jointBase, 0}};
      vkCmdPushConstants(cmd, geometryLayout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof dc, &dc);
      static const VkDeviceSize strides[kBindingCount] = {12, 12, 8, 4, 16, 16, 12, 16, 16};
      VkBuffer buffers[kBindingCount];
      VkDeviceSize offsets[kBindingCount], stride[kBindingCount];
      for (uint32_t b = 0; b < kBindingCount; ++b) {
        const bool present = item.primitive->offsets[b] != kAbsent;
        buffers[b] = present ? geometry.buffer : zeros.buffer;
        offsets[b] = present ? item.primitive->offsets[b] : b == kColor ? kOnesOffset : 0;
        stride[b] = present ? strides[b] : 0;
      }
      vk.commands.bindVertexBuffers2(cmd, 0, kBindingCount, buffers, offsets, nullptr, stride);
      if (item.primitive->indexOffset != kAbsent) {
        vkCmdBindIndexBuffer(cmd, geometry.buffer, item.primitive->indexOffset, item.primitive->indexType);
        vkCmdDrawIndexed(cmd, item.primitive->elementCount, item.instanceCount * drawCopies, 0, 0, item.firstInstance);
      } else {
        vkCmdDraw(cmd, item.primitive->elementCount, item.instanceCount * drawCopies, 0, item.firstInstance);
      }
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
  };

  // Pass 1: opaque, mask, hull outlines, then blended geometry back to front
  // (depth tested, not written; the normal target keeps the opaque surface).
  VkClearValue sky{}, none{}, far{};
  sky.color = {{0.42f, 0.5f, 0.6f, 1.0f}};
  far.depthStencil = {1.0f, 0};
  const VkRenderingAttachmentInfo pass1Colors[2] = {
      attachment(color.view, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_ATTACHMENT_LOAD_OP_CLEAR, VK_ATTACHMENT_STORE_OP_STORE, sky),
      attachment(normal.view, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_ATTACHMENT_LOAD_OP_CLEAR, VK_ATTACHMENT_STORE_OP_STORE, none)};
  const VkRenderingAttachmentInfo pass1Depth = attachment(depth.view, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
                                                          VK_ATTACHMENT_LOAD_OP_CLEAR, VK_ATTACHMENT_STORE_OP_STORE, far);
  beginRendering(pass1Colors, 2, &pass1Depth, !instancedStereo);
  drawItems(opaque);
  drawItems(hull);
  drawItems(blend);
  vk.commands.endRendering(cmd);

  vk.imageBarrier(cmd, normal.image, VK_IMAGE_ASPECT_COLOR_BIT, layers, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
               VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, colorStage, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
               VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
  vk.imageBarrier(cmd, depth.image, VK_IMAGE_ASPECT_DEPTH_BIT, layers, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
               VK_IMAGE_LAYOUT_DEPTH_STENCIL_READ_ONLY_OPTIMAL, depthStages, VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
               VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT | depthStages,
               VK_ACCESS_2_SHADER_SAMPLED_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT);
  auto colorToColor = [&] {
    vk.imageBarrier(cmd, color.image, VK_IMAGE_ASPECT_COLOR_BIT, layers, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                 VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, colorStage, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT, colorStage,
                 VK_ACCESS_2_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT);
  };

  // Pass 2: screen-space outline, one full-screen triangle; in stereo one draw
  // of two instances into the two layers (fullscreen.vert says why not multiview).
  const VkRenderingAttachmentInfo loadColor =
      attachment(color.view, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_ATTACHMENT_LOAD_OP_LOAD, VK_ATTACHMENT_STORE_OP_STORE, sky);
  if (anyScreenOutline) {
    colorToColor();
    beginRendering(&loadColor, 1, nullptr, false);
    PipelineKey k;
    k.kind = PipelineKind::ScreenOutline;
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipelines.at(k));
    boundPipeline = pipelines.at(k);
    ++stats.pipelineBinds;
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, outlinePipelineLayout, 0, 1, &outlineSet, 0, nullptr);
    ++stats.descriptorBinds;
    frameSetBound = false;  // a different layout was bound at set 0
    boundMaterialSet = -1;
    vkCmdDraw(cmd, 3, layers, 0, 0);
    ++stats.drawCalls;
    ++stats.screenOutlineDraws;
    stats.trianglesSubmitted += 1;  // per view, as for the multiview draws
    vk.commands.endRendering(cmd);
  }

  vkCmdEndQuery(cmd, statistics, 0);
  vk.commands.writeTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, timestamps, 1);

  vk.imageBarrier(cmd, color.image, VK_IMAGE_ASPECT_COLOR_BIT, layers, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
               VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, colorStage, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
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
  vkCheck(vkEndCommandBuffer(cmd), "vkEndCommandBuffer");

  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd;
  vkCheck(vkResetFences(vk.device, 1, &fence), "vkResetFences");
  vkCheck(vkQueueSubmit(vk.queue, 1, &si, fence), "vkQueueSubmit");
  stats.cpuMs = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  vkCheck(vkWaitForFences(vk.device, 1, &fence, VK_TRUE, UINT64_MAX), "vkWaitForFences");

  uint64_t ts[2] = {0, 0};
  vkCheck(vkGetQueryPoolResults(vk.device, timestamps, 0, 2, sizeof ts, ts, 8, VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
          "vkGetQueryPoolResults");
  stats.gpuMs = double(ts[1] - ts[0]) * double(vk.properties.limits.timestampPeriod) / 1e6;
  uint64_t ps[4] = {0, 0, 0, 0};
  vkCheck(vkGetQueryPoolResults(vk.device, statistics, 0, 1, sizeof ps, ps, sizeof ps, VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
          "vkGetQueryPoolResults");
  // Results come in bit order: input assembly primitives, vertex invocations, clipping invocations, fragment invocations.
  stats.statistics = {ps[0], ps[1], ps[2], ps[3]};
  stats.validationMessages = vk.validationMessages;

  RenderedImage image;
  image.width = options.width;
  image.height = options.height;
  image.layers = layers;
  image.rgba.resize(size_t(options.width) * options.height * 4 * layers);
  std::memcpy(image.rgba.data(), readback.mapped, image.rgba.size());
  for (size_t i = 3; i < image.rgba.size(); i += 4) image.rgba[i] = 255;
  if (statsOut) *statsOut = std::move(stats);
  return image;
}

}  // namespace toonbake::rt
