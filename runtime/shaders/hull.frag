#version 450
#include "common.glsl"

layout(location = 0) out vec4 outColor;
layout(location = 1) out vec4 outNormal;

void main() {
  // Inverted hull: only the shell's back faces show (front faces culled here, pipelines.cpp says why).
  bool front = gl_FrontFacing != ((draw.ids.w & kMirrored) != 0u);
  if (front) discard;
  outColor = vec4(materials[draw.ids.x].outlineColor.rgb, 1.0);
  outNormal = vec4(0.0);
}
