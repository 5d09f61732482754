// Storing baked outline normals on a primitive.
//
// Object space (default): `_OUTLINE_NORMAL`, FLOAT VEC3, unit length (or zero
// where nothing could be computed), in the mesh's own (bind) space: a runtime
// transforms and skins it exactly like NORMAL. Replaces an existing one.
//
// Tangent space: for engines that only skin NORMAL and TANGENT. The outline
// normal o is expressed in the vertex's frame (T, B, N) with N = NORMAL,
// T = TANGENT.xyz made orthogonal to N, B = cross(N, T) * TANGENT.w, and
// octahedrally encoded into a new TEXCOORD_n (n = the first free set), values
// in [-1, 1]. Decode: f = (x, y, 1 - |x| - |y|); if f.z < 0, f.xy =
// (1 - |f.yx|) * sign(f.xy); o = normalize(f.x T + f.y B + f.z N).
// Refuses (AssetError) a primitive without NORMAL or TANGENT.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>

#include "scene/error.h"

#include "scene/scene.h"

namespace toonbake {

inline constexpr const char* kOutlineNormalSemantic = "_OUTLINE_NORMAL";

// normals: 3 floats per vertex of the primitive.
void storeObjectSpace(Primitive& primitive, const float* normals);

// Throws AssetError unless the primitive has NORMAL (VEC3) and TANGENT (VEC4).
void requireTangentFrame(const Primitive& primitive, const std::string& where);

// Returns the TEXCOORD set index written. `where` names the primitive in errors
// (e.g. "/meshes/2/primitives/0"). invalidFrames counts vertices whose NORMAL
// or TANGENT is zero/parallel (they store (0, 0): their own normal).
int storeTangentSpace(Primitive& primitive, const float* normals, const std::string& where, size_t& invalidFrames);

// Octahedral encoding of a unit vector to [-1, 1]^2 and back.
void octEncode(const double v[3], float out[2]);
void octDecode(const float in[2], double v[3]);

}  // namespace toonbake
