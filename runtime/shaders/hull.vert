#version 450
// Inverted-hull outline: the surface pushed out along _OUTLINE_NORMAL by the
// material's width in world metres (the same width in both eyes), drawn with
// front faces culled so only the shell behind the surface shows.
#include "common.glsl"
#include "stereo.glsl"

layout(constant_id = 1) const bool SKINNED = false;

layout(location = 0) in vec3 inPosition;
layout(location = 4) in vec4 inJoints;
layout(location = 5) in vec4 inWeights;
layout(location = 6) in vec3 inOutlineNormal;

#ifdef GPU_DRIVEN
layout(location = 7) flat out uint outMaterial;
#endif

void main() {
#ifdef GPU_DRIVEN
  uvec4 ids = drawIds[instanceIndex()];
  uint object = ids.w;
  outMaterial = ids.x;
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
    model = skin;
    normalMatrix = transpose(inverse(mat3(skin)));
  }
  vec3 n = normalMatrix * inOutlineNormal;
  float len = length(n);
  vec4 world = model * vec4(inPosition, 1.0);
  MaterialData m = materials[ids.x];
  if (m.flags.x != 3u) {
    if (len > 0.0) world.xyz += n / len * m.outlineColor.a;
    gl_Position = frame.viewProj[viewIndex()] * world;
  } else {
    // Width in screen units (MToon screenCoordinates): move the projected
    // vertex by `width` in normalized device coordinates (screen height = 2),
    // along the projected normal measured in pixels so the width is the same
    // across and along the screen, scaled by w so it does not shrink with
    // distance. UniVRM's VRM 0.x MToon does the same (0.01 x _OutlineWidth)
    // within _OutlineScaledMaxDistance; three-vrm divides it by w.
    vec4 clip = frame.viewProj[viewIndex()] * world;
    vec2 dir = (frame.viewProj[viewIndex()] * vec4(n, 0.0)).xy * frame.viewport.xy;
    if (len > 0.0 && dot(dir, dir) > 0.0) {
      dir = normalize(dir);
      clip.xy += vec2(dir.x * frame.viewport.y * frame.viewport.z, dir.y) * m.outlineColor.a * clip.w;
    }
    gl_Position = clip;
  }
  routeToLayer();
}
