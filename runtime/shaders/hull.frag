#version 450
#include "common.glsl"

layout(location = 0) out vec4 outColor;
layout(location = 1) out vec4 outNormal;

void main() {
  outColor = vec4(materials[draw.ids.x].outlineColor.rgb, 1.0);
  outNormal = vec4(0.0);
}
