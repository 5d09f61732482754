// The streams pass: vertex streams that nothing draws with are removed, so
// they are neither merged, copied into levels, nor written.
//
// Drops, per primitive:
//   TEXCOORD_n  when no texture of the primitive's material reads set n (core
//               texture infos and every texture info in its extensions, a
//               KHR_texture_transform texCoord override included);
//   TANGENT     when the material has no normal, clearcoat-normal or
//               anisotropy texture and no KHR_materials_anisotropy (the runtime never reads tangents, glTF
//               readers need them only for those maps);
//   COLOR_0     when every value is exactly 1 (it multiplies by one).
// And, as a reader workaround (docs/readers.md): TANGENT where the material
// has VRMC_materials_mtoon and a normal map. three.js r187 + three-vrm 3.5.5
// fail to link MToon's program with a TANGENT attribute and a normal map
// ("varying vTangent does not match"), so the mesh draws nothing; without it
// three.js derives tangents in the shader, and glTF asks every reader to
// compute MikkTSpace tangents when a file has none.
// Sets stay continuous, as glTF requires: a TEXCOORD_n below a set that is
// read is kept, and COLOR_0 stays when there is a COLOR_1.
// Keeps everything (counted under `kept`) where something outside the
// material may read a stream: tangent-space outline normals (they live in a
// TEXCOORD set and need TANGENT), VRM or other root extensions (VRM 0.x keeps
// its textures there), KHR_animation_pointer, KHR_materials_variants mappings,
// and streams that a morph target displaces.
// Returns {"dropped": [{semantic, reason, streams, bytes}], "bytesDropped", "kept"}.
#pragma once

#include "scene/scene.h"

namespace toonbake {

inline constexpr const char* kMToonTangentDefect =
    "three-vrm 3.5.5 MToon with a normal map fails to link when TANGENT is present";

struct DropStreamOptions {
  bool enabled = true;
  bool readerWorkarounds = true;  // drop what a known reader defect trips on (above)
  bool tangentOutlineNormals = false;  // outline normals stored in tangent space: keep TEXCOORD_n and TANGENT
};

Json dropUnreadStreams(Scene& scene, const DropStreamOptions& options);

}  // namespace toonbake
