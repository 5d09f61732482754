#version 450
#include "common.glsl"

#ifdef GPU_DRIVEN
layout(location = 7) flat in uint inMaterial;
#define MATERIAL inMaterial
#else
#define MATERIAL draw.ids.x
#endif

layout(location = 0) out vec4 outColor;
layout(location = 1) out vec4 outNormal;

void main() {
  outColor = vec4(materials[MATERIAL].outlineColor.rgb, 1.0);
  outNormal = vec4(0.0);
}
