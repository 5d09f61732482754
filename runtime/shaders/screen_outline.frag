#version 450
// Screen-space outline: Sobel on linearised depth and on normals, per view.
// A depth edge counts when the gradient exceeds a threshold relative to the
// nearest sample's distance (so far objects are not all edges); a normal edge when the
// normal gradient exceeds an absolute threshold. Only pixels whose material
// (or a neighbour's) asks for a screen outline get one, in its colour; the
// kernel radius is the material's width × screen height, at least one pixel.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(set = 0, binding = 0) uniform FrameBlock { FrameData frame; };
layout(set = 0, binding = 1) readonly buffer MaterialBlock { MaterialData materials[]; };
layout(set = 0, binding = 2) uniform sampler2DArray depthTarget;
layout(set = 0, binding = 3) uniform sampler2DArray normalTarget;

layout(location = 0) flat in int inView;  // the eye (fullscreen.vert says why it is not gl_ViewIndex)
layout(location = 0) out vec4 outColor;

float linearDepth(float d) {
  float n = frame.clip.x, f = frame.clip.y;
  return n * f / (f - d * (f - n));
}

void main() {
  ivec2 size = textureSize(depthTarget, 0).xy;
  ivec2 p = ivec2(gl_FragCoord.xy);
  int layer = inView;
  // Which outline applies: the centre's material, else the nearest neighbour's.
  int id = int(texelFetch(normalTarget, ivec3(p, layer), 0).w + 0.5);
  float centre = linearDepth(texelFetch(depthTarget, ivec3(p, layer), 0).r);
  int radius = 1;
  if (id == 0) {
    float best = 1e30;
    for (int y = -1; y <= 1; ++y)
      for (int x = -1; x <= 1; ++x) {
        ivec2 q = clamp(p + ivec2(x, y), ivec2(0), size - 1);
        int qid = int(texelFetch(normalTarget, ivec3(q, layer), 0).w + 0.5);
        float qd = linearDepth(texelFetch(depthTarget, ivec3(q, layer), 0).r);
        if (qid != 0 && qd < best) { best = qd; id = qid; }
      }
    if (id == 0) discard;
  }
  MaterialData m = materials[id - 1];
  radius = max(1, int(m.outlineColor.a * frame.viewport.y + 0.5));

  const float kx[9] = float[9](-1, 0, 1, -2, 0, 2, -1, 0, 1);
  const float ky[9] = float[9](-1, -2, -1, 0, 0, 0, 1, 2, 1);
  float gx = 0.0, gy = 0.0;
  vec3 nx = vec3(0.0), ny = vec3(0.0);
  float nearest = centre;
  for (int i = 0; i < 9; ++i) {
    ivec2 q = clamp(p + ivec2(i % 3 - 1, i / 3 - 1) * radius, ivec2(0), size - 1);
    float d = linearDepth(texelFetch(depthTarget, ivec3(q, layer), 0).r);
    vec3 n = texelFetch(normalTarget, ivec3(q, layer), 0).xyz;
    nearest = min(nearest, d);
    gx += kx[i] * d;
    gy += ky[i] * d;
    nx += kx[i] * n;
    ny += ky[i] * n;
  }
  // A plane seen at a grazing angle has a steep but even depth ramp; the
  // threshold grows with the distance and with the kernel's reach.
  bool depthEdge = length(vec2(gx, gy)) > frame.clip.z * nearest * float(radius);
  bool normalEdge = sqrt(dot(nx, nx) + dot(ny, ny)) > frame.clip.w;
  if (!depthEdge && !normalEdge) discard;
  outColor = vec4(m.outlineColor.rgb, 1.0);
}
