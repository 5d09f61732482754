#version 450
// Toon geometry: world position, normal, UV and (vertex cel) N·L per vertex.
#include "common.glsl"
#include "stereo.glsl"

layout(constant_id = 0) const bool VERTEX_CEL = false;
layout(constant_id = 1) const bool SKINNED = false;

layout(location = 0) in vec3 inPosition;
layout(location = 1) in vec3 inNormal;
layout(location = 2) in vec2 inUv;
layout(location = 3) in float inCelNdotL;
layout(location = 4) in vec4 inJoints;
layout(location = 5) in vec4 inWeights;
layout(location = 6) in vec4 inColor;    // COLOR_0 (ones when absent)
layout(location = 7) in vec4 inToonRim;  // _TOON_RIM (zeros when absent)

layout(location = 0) out vec3 outWorld;
layout(location = 1) out vec3 outNormal;
layout(location = 2) out vec2 outUv;
layout(location = 3) out float outNdotL;
layout(location = 4) flat out int outView;  // gl_ViewIndex for the fragment stage
layout(location = 5) out vec4 outColor;
layout(location = 6) out vec4 outToonRim;

// TEXCOORD_0 through each texture slot's KHR_texture_transform (base, shade,
// shade occlusion, emissive), per vertex: the transform is affine, so the
// interpolated result is the transformed interpolated UV, and the fragment
// stage samples an interpolated input as it does without a transform
// (lavapipe takes exact derivatives of those but quad differences of a
// computed one, which moved its mip choice; three.js transforms per vertex too).
layout(location = 9) out vec4 outSlotUv01;
layout(location = 10) out vec4 outSlotUv23;
#ifdef GPU_DRIVEN
layout(location = 7) flat out uint outMaterial;
layout(location = 8) flat out uint outDrawFlags;  // ids.y: DRAW_* bits
#endif

vec2 slotUv(uint material, int k) {
  vec3 uv = vec3(inUv, 1.0);
  return vec2(dot(materials[material].uvTransform[2 * k].xyz, uv), dot(materials[material].uvTransform[2 * k + 1].xyz, uv));
}

void main() {
#ifdef GPU_DRIVEN
  uvec4 ids = drawIds[instanceIndex()];
  uint object = ids.w;
  outMaterial = ids.x;
  outDrawFlags = ids.y;
#else
  uvec4 ids = draw.ids;
  uint object = uint(instanceIndex());
#endif
  mat4 model = instances[object].model;
  mat3 normalMatrix = mat3(instances[object].normalMatrix);
  if (SKINNED) {
    uint base = ids.z;
    mat4 skin = inWeights.x * joints[base + uint(inJoints.x)] + inWeights.y * joints[base + uint(inJoints.y)] +
                inWeights.z * joints[base + uint(inJoints.z)] + inWeights.w * joints[base + uint(inJoints.w)];
    model = skin;  // glTF: the skinned mesh node's own transform is ignored
    normalMatrix = transpose(inverse(mat3(skin)));
  }
  vec4 world = model * vec4(inPosition, 1.0);
  outWorld = world.xyz;
  outNormal = normalMatrix * inNormal;
  outUv = inUv;
  outSlotUv01 = vec4(slotUv(ids.x, 0), slotUv(ids.x, 1));
  outSlotUv23 = vec4(slotUv(ids.x, 2), slotUv(ids.x, 3));
  outColor = inColor;
  outToonRim = inToonRim;
  outNdotL = 0.0;
  if (VERTEX_CEL || (ids.y & DRAW_VERTEX_CEL) != 0u) {
    // Baked N·L of the static key light when the level carries it, else per vertex now.
    float len = length(outNormal);
    outNdotL = (ids.y & DRAW_CEL_NDOTL) != 0u ? inCelNdotL : (len > 0.0 ? dot(outNormal / len, frame.lightDir.xyz) : 0.0);
  }
  gl_Position = frame.viewProj[viewIndex()] * world;
  routeToLayer();
  outView = viewIndex();
}
