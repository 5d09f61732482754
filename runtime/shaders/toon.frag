#version 450
// Toon shading, exactly the material model (README "Toon materials"):
//   color = mix(shade, lit, max(cel, ambientFloor)) + rim + emissive
//   cel   = floor(saturate(N·L + bandShift) · bands) / bands, edges widened by bandSoftness
//   rim   = rimColor · strength · pow(saturate(1 − N·V + lift), power)
// COLOR_0 multiplies lit, shade and alpha; with rim.vertexAttribute the rim's
// colour × strength and power come from _TOON_RIM, with rim.paletteTexture from the
// base colour texture at uv + rim.paletteOffset (material families' palettes).
// VERTEX_CEL quantizes the interpolated per-vertex N·L instead of the fragment's.
// BLEND_PASS (compile-time) drops the normal target: the blend pass has none.
// Compiled four times: TEXTURED 0/1 × BLEND_PASS or not, and again with
// GPU_DRIVEN (material from the vertex stage, textures from one array).
#include "common.glsl"

layout(constant_id = 0) const bool VERTEX_CEL = false;
layout(constant_id = 3) const uint ALPHA_MODE = 0;  // 0 opaque, 1 mask, 2 blend

// TEXTURED is a compile-time define (0/1), not a specialization constant: an
// untextured pipeline must not declare set 1 at all, so it needs no material set.
#ifdef GPU_DRIVEN
layout(location = 7) flat in uint inMaterial;
layout(location = 8) flat in uint inDrawFlags;
#define MATERIAL inMaterial
#define DRAW_FLAGS inDrawFlags
#else
#define MATERIAL draw.ids.x
#define DRAW_FLAGS draw.ids.y
#endif
#if TEXTURED && defined(GPU_DRIVEN)
// One array for the whole scene; MaterialData.textures holds entry + 1 per slot.
#include "gpu_textures.glsl"
#define SAMPLE(slot, entry, uv) sampleTexture(entry - 1u, uv)
#elif TEXTURED
layout(set = 1, binding = 0) uniform sampler2D baseTexture;
layout(set = 1, binding = 1) uniform sampler2D shadeTexture;
layout(set = 1, binding = 2) uniform sampler2D occlusionTexture;
layout(set = 1, binding = 3) uniform sampler2D emissiveTexture;
#define SAMPLE(slot, entry, uv) texture(slot, uv)
#endif

layout(location = 0) in vec3 inWorld;
layout(location = 1) in vec3 inNormal;
layout(location = 2) in vec2 inUv;
layout(location = 3) in float inNdotL;
layout(location = 4) flat in int inView;
layout(location = 5) in vec4 inColor;    // COLOR_0: multiplies lit, shade and alpha
layout(location = 6) in vec4 inToonRim;  // _TOON_RIM: rim colour × strength, power

layout(location = 0) out vec4 outColor;
#ifndef BLEND_PASS
layout(location = 1) out vec4 outNormal;  // xyz: world normal, w: screen-outline material + 1 (0: none)
#endif

// TEXCOORD_0 through texture k's KHR_texture_transform, from the vertex stage
// (toon.vert says why there).
layout(location = 9) in vec4 inSlotUv01;
layout(location = 10) in vec4 inSlotUv23;
vec2 slotUv(int k) { return k == 0 ? inSlotUv01.xy : k == 1 ? inSlotUv01.zw : k == 2 ? inSlotUv23.xy : inSlotUv23.zw; }

float celSteps(float x, float bands, float softness) {
  float t = x * bands;
  float s = floor(t);
  if (softness > 0.0) {
    float k = floor(t + 0.5);  // the nearest step edge
    s = (k - 1.0) + smoothstep(k - 0.5 * softness, k + 0.5 * softness, t);
  }
  return s / bands;
}

void main() {
  MaterialData m = materials[MATERIAL];
  vec4 base = m.baseColor;
  vec3 shade = m.shadeColor.rgb;
  vec3 emissive = m.emissive.rgb;
  vec4 rimTexel = vec4(0.0);
#if TEXTURED
  // A texture without a transform samples TEXCOORD_0 itself (its slot UV is
  // the same value; the branch costs less than reading the varying).
  vec4 baseSample = vec4(1.0);
  if (m.textures.x != 0u) {
    baseSample = (m.flags.w & 1u) != 0u ? SAMPLE(baseTexture, m.textures.x, slotUv(0)) : SAMPLE(baseTexture, m.textures.x, inUv);
    base *= baseSample;
    if (m.flags.z == 2u) rimTexel = SAMPLE(baseTexture, m.textures.x, inUv + m.rimTexture.xy);
  }
#ifdef GPU_DRIVEN
  // The toon conversion's shade texture is mostly the base texture: the same
  // array entry read without a transform is the same sample (each sample is a
  // switch over the array on lavapipe, see gpu_textures.glsl).
  bool shadeIsBase = m.textures.y == m.textures.x && (m.flags.w & 3u) == 0u;
#else
  bool shadeIsBase = false;
#endif
  if (m.textures.y != 0u)
    shade *= (shadeIsBase ? baseSample
              : (m.flags.w & 2u) != 0u ? SAMPLE(shadeTexture, m.textures.y, slotUv(1)) : SAMPLE(shadeTexture, m.textures.y, inUv)).rgb;
  if (m.textures.z != 0u)
    shade *= mix(1.0,
                 ((m.flags.w & 4u) != 0u ? SAMPLE(occlusionTexture, m.textures.z, slotUv(2)) : SAMPLE(occlusionTexture, m.textures.z, inUv)).r,
                 m.emissive.a);
  if (m.textures.w != 0u)
    emissive *= ((m.flags.w & 8u) != 0u ? SAMPLE(emissiveTexture, m.textures.w, slotUv(3)) : SAMPLE(emissiveTexture, m.textures.w, inUv)).rgb;
#endif
  base *= inColor;
  shade *= inColor.rgb;
  if (ALPHA_MODE == 1u && base.a < m.rimParams.w) discard;
  // GPU-driven blended draws share one pipeline without face culling: a
  // single-sided material's back faces are dropped here instead.
  if ((DRAW_FLAGS & DRAW_CULL_BACK) != 0u && !gl_FrontFacing) discard;

  vec3 n = inNormal;
  if (dot(n, n) < 1e-12) n = cross(dFdx(inWorld), dFdy(inWorld));  // no NORMAL: the face normal
  n = normalize(n);
  if (!gl_FrontFacing) n = -n;  // double-sided back faces; mirrored nodes flip the front face state
  vec3 v = normalize(frame.eye[inView].xyz - inWorld);

  vec3 color;
  if (m.bands.w != 0.0) {
    color = base.rgb + emissive;
  } else {
    float ndotl = VERTEX_CEL || (DRAW_FLAGS & DRAW_VERTEX_CEL) != 0u ? inNdotL : dot(n, frame.lightDir.xyz);
    float cel = celSteps(clamp(ndotl + m.bands.z, 0.0, 1.0), m.bands.x, m.bands.y);
    float lit = max(cel, m.shadeColor.a);
    vec3 rimColor = m.rimColor.rgb * m.rimColor.a;
    float rimPower = m.rimParams.x;
    if (m.flags.z != 0u) {  // material family: per-member rim
      vec4 r = m.flags.z == 2u ? rimTexel : inToonRim;
      rimColor = r.rgb * m.rimVertexScale.rgb;
      rimPower = r.w * m.rimVertexScale.w;
    }
    // pow(0, 0) is undefined in GLSL; a power of 0 means a constant 1.
    float rimTerm = rimPower > 0.0 ? pow(clamp(1.0 - dot(n, v) + m.rimParams.y, 0.0, 1.0), rimPower) : 1.0;
    vec3 rim = rimColor * rimTerm * mix(1.0, lit, m.rimParams.z);
    color = mix(shade, base.rgb, lit) + rim + emissive;
  }
  outColor = vec4(color, ALPHA_MODE == 2u ? base.a : 1.0);
#ifndef BLEND_PASS
  outNormal = vec4(n, m.flags.x == 1u ? float(MATERIAL + 1u) : 0.0);
#endif
}
