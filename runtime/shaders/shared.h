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
  uvec4 textures;     // non-zero where present: base, shade, shade occlusion, emissive (GPU-driven: entry + 1 in the scene's texture array)
  uvec4 flags;        // x: outline mode (0 none, 1 screen, 2 hull, 3 hull with a width in screen height),
                      // y: alpha mode (0 opaque, 1 mask, 2 blend),
                      // z: 1 = rim colour × strength and power from _TOON_RIM,
                      //    2 = from the base colour texture at uv + rimTexture.xy (rim.paletteTexture),
                      // w: bit k = texture k has a KHR_texture_transform (uvTransform)
  vec4 rimVertexScale;  // multiplies _TOON_RIM or the rim texel (rim.vertexAttributeScale / rim.paletteScale)
  vec4 rimTexture;      // xy: offset from TEXCOORD_0 to the rim texel (rim.paletteOffset), zw: unused
  vec4 uvTransform[8];  // per texture (base, shade, shade occlusion, emissive): two rows of KHR_texture_transform
};

// Set 0 binding 2: one per drawn instance (gl_InstanceIndex, firstInstance = the draw's base).
struct InstanceData {
  mat4 model;
  mat4 normalMatrix;  // inverse transpose of model's upper 3x3 (w column unused)
};

// Push constants of the geometry pipelines (GPU-driven: the same ids per slot, w the object).
struct DrawConstants {
  uvec4 ids;  // x: material, y: DRAW_* bits, z: first joint matrix (skinned), w: unused (GPU-driven: object)
};
#define DRAW_CEL_NDOTL 1u   // the level carries _CEL_NDOTL
#define DRAW_VERTEX_CEL 2u  // cel-shade per vertex (GPU-driven blended draws; others: the VERTEX_CEL variant)
#define DRAW_CULL_BACK 4u   // drop back faces in the fragment stage (GPU-driven blended draws, culling off)

// ---- GPU-driven path (gpu_driven.cpp, cull.comp) ----
// Textures one GPU-driven textured pipeline can sample: every distinct image
// and sampler pair of the scene in one array. lavapipe has no dynamic
// indexing of sampler arrays and 32 samplers per stage, so the shader picks
// the entry with a switch over constant indices (gpu_textures.glsl).
#define GPU_MAX_TEXTURES 24
#define CULL_GROUP_SIZE 64

// One indirect draw slot: an object (node instance) drawn at one LOD distance
// band with one primitive. The culling pass turns it on (instanceCount = the
// stereo copies) when the object's box is in a view and its distance from the
// eye centre is in [band.x, band.y).
struct CullSlot {
  vec4 boundsMin;  // xyz: world box (anchor-relative), w: band start distance
  vec4 boundsMax;  // xyz, w: band end distance
  vec4 lodCentre;  // xyz: where LOD distance is measured from (anchor-relative), w: unused
  uvec4 draw;      // x: triangles, y: flags (CULL_SLOT_*), z, w: unused
};
#define CULL_SLOT_FIRST_OF_OBJECT 1u  // counts the object as tested
#define CULL_SLOT_FIRST_OF_BAND 2u    // counts the object as drawn when on
#define CULL_SLOT_NEVER_CULLED 4u     // skinned: the rest-pose box does not bound it
#define CULL_SLOT_HULL 8u             // an inverted-hull outline draw

// The culling pass's uniform block, one per frame.
struct CullFrame {
  vec4 planes[12];  // per view 6 planes (a, b, c, d: inside where ax+by+cz+d >= 0), anchor-relative
  vec4 centreEye;   // xyz: between the eyes, anchor-relative
  uvec4 counts;     // x: slots, y: views, z: instances per drawn slot (2: instanced stereo), w: unused
};

// What the culling pass counted, read back after the frame.
struct CullStats {
  uvec4 counts;  // x: objects tested, y: objects drawn, z: slots drawn, w: hull slots drawn
  uvec4 triangles;  // x: triangles drawn (geometry + hulls, per slot, once per multiview draw), y..w unused
};

#ifdef __cplusplus
}  // namespace toonbake::rt::gpu
#endif

#endif
