// Structs shared by the C++ renderer and the GLSL shaders (niagara style): one
// definition, so the buffer layouts cannot drift. Only vec4/mat4/uint4
// members, so std140 (uniform) and std430 (storage) agree with C++ packing.
#ifndef TOONBAKE_SHARED_H
#define TOONBAKE_SHARED_H

#ifdef __cplusplus
#include <cstdint>
namespace toonbake::rt::gpu {
struct vec4 { float x, y, z, w; };
struct uvec4 { uint32_t x, y, z, w; };
struct mat4 { float m[16]; };
#endif

// Set 0 binding 0: one per frame.
struct FrameData {
  mat4 viewProj[2];  // per view (multiview: gl_ViewIndex)
  vec4 eye[2];       // xyz: eye position per view
  vec4 lightDir;     // xyz: unit direction towards the key light
  vec4 viewport;     // width, height, 1/width, 1/height
  vec4 clip;         // near, far, depth edge threshold (relative), normal edge threshold
};

// Set 0 binding 1: one per material.
struct MaterialData {
  vec4 baseColor;     // linear rgba
  vec4 shadeColor;    // rgb, a: ambient floor
  vec4 bands;         // x: bands, y: softness (in bands), z: N·L shift, w: 1 = unlit
  vec4 rimColor;      // rgb, a: strength
  vec4 rimParams;     // x: power, y: lift, z: lighting mix, w: alpha cutoff
  vec4 outlineColor;  // rgb, a: width (hull: metres; hull mode 3: NDC units; screen: fraction of screen height)
  vec4 emissive;      // rgb: factor × strength, a: shade occlusion strength
  uvec4 textures;     // 1 where present: base, shade, shade occlusion, emissive
  uvec4 flags;        // x: outline mode (0 none, 1 screen, 2 hull, 3 hull with a width in screen height),
                      // y: alpha mode (0 opaque, 1 mask, 2 blend),
                      // z: 1 = rim colour × strength and power from _TOON_RIM,
                      // w: bit k = texture k has a KHR_texture_transform (uvTransform)
  vec4 rimVertexScale;  // multiplies _TOON_RIM (rim.vertexAttributeScale: normalized integer storage)
  vec4 uvTransform[8];  // per texture (base, shade, shade occlusion, emissive): two rows of KHR_texture_transform
};

// Set 0 binding 2: one per drawn instance (gl_InstanceIndex, firstInstance = the draw's base).
struct InstanceData {
  mat4 model;
  mat4 normalMatrix;  // inverse transpose of model's upper 3x3 (w column unused)
};

// Push constants of the geometry pipelines.
struct DrawConstants {
  uvec4 ids;  // x: material, y: 1 = _CEL_NDOTL present, z: first joint matrix (skinned), w: unused
};

#ifdef __cplusplus
}  // namespace toonbake::rt::gpu
#endif

#endif
