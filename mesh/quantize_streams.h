// The quantize pass: vertex streams stored as small integers
// (KHR_mesh_quantization), each choice measured.
//
// Changes, per stream kind (the writer then stores exactly these values):
//   POSITION          normalized SHORT, relative to the bounds of the mesh's
//                     quantization group (a mesh and the MSFT_lod levels drawn
//                     in its place share one grid, so shared streams stay
//                     shared): p = o + s * q / 32767 with o the box centre and
//                     s its largest half extent. The dequantization (o, s) is
//                     folded into every node that draws the mesh (its
//                     children get the inverse, so nothing else moves), or
//                     into the instance transforms of an EXT_mesh_gpu_instancing
//                     node; node-local TOONBAKE_cluster bounds and TOONBAKE_lod
//                     spheres are moved with it. A uniform scale keeps normals
//                     and handedness as they were (mirrored nodes included).
//   NORMAL, _OUTLINE_NORMAL, TANGENT
//                     normalized BYTE, or SHORT where a byte would turn some
//                     vector by more than `maxNormalDegrees`; TANGENT.w (+-1)
//                     stays exact.
//   TEXCOORD_n        normalized UNSIGNED_SHORT when every value is in [0, 1];
//                     outside it, on the range of every primitive drawn with
//                     the material, with KHR_texture_transform (offset, scale)
//                     on each of its texture infos reading the set (required
//                     then), while 16 bits hold that range to maxUvTexelError.
//   COLOR_n           normalized UNSIGNED_BYTE when every value is in [0, 1].
//   WEIGHTS_n         normalized UNSIGNED_BYTE, rounded so each vertex's
//                     weights still sum to exactly 255.
//   _TOON_RIM         normalized UNSIGNED_BYTE of value / scale, with the
//                     scale (largest rim colour, largest power) per material
//                     in TOONBAKE_materials_toon rim.vertexAttributeScale.
// Left as FLOAT (reported with the reason): positions of skinned meshes, of
// meshes with morph targets, and of meshes drawn by a node whose transform
// cannot take the dequantization (camera or light on it, it or a child
// animated, KHR_animation_pointer in the file); texture coordinates or colours
// outside [0, 1]; scalar and other custom streams (a 4-byte vertex element
// is as large as its float).
//
// Returns per stream kind the streams encoded, the encoding, the largest error
// (metres and pixels at `nearMetres` on `screen` for positions, degrees for
// normals, units of the value otherwise) and the bytes before and after.
#pragma once

#include "mesh/lod_chain.h"
#include "scene/scene.h"

namespace toonbake {

struct QuantizeOptions {
  bool enabled = true;            // --no-quantize turns it off
  double maxNormalDegrees = 1.0;  // a byte per component must stay within this
  // Texture coordinates outside [0, 1] take a KHR_texture_transform grid only
  // while half a 16-bit step is at most this many texels of the largest
  // texture they sample. 1/32 puts every tiling stream of the fixture on a
  // grid (its widest, 29 units of a 128-texel texture, 0.028 texel) and moves
  // no pixel on the camera path beyond what 1/128 moved (0.023 % beyond
  // 8/255 against the original, either way), since the runtime transforms
  // UVs per vertex (runtime/shaders/toon.vert). It was 1/128 while the
  // runtime transformed them per fragment: lavapipe's mip choice from
  // computed coordinates then moved 0.45 % of the pixels at 1/64.
  double maxUvTexelError = 1.0 / 32;
  double nearMetres = 0.3;        // where a position error is turned into pixels
  ScreenModel screen;             // default display: one Quest 2 eye
  int threads = 0;                // scene/parallel_for.h; the output is the same for any count
};

Json quantizeStreams(Scene& scene, const QuantizeOptions& options);

}  // namespace toonbake
