// One accessor as the writer stores it, encoded before it is placed in the
// binary: its JSON (all but bufferView), its bytes (the scene's own floats, or
// integers in a ByteArena), and what placing it needs.
// These are pure functions of the scene's data, so the writer encodes every
// primitive's streams in parallel and places them one by one in document
// order: the output is the same for any thread count.
//
// Throws AssetError("", pointer, message) on what glTF cannot store:
// accessors with no elements, component counts with no accessor type, JOINTS
// values outside 0..65535.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "scene/byte_arena.h"
#include "scene/scene.h"

namespace toonbake {

inline constexpr int kArrayBuffer = 34962;
inline constexpr int kElementArrayBuffer = 34963;

// "SCALAR".."VEC4", "MAT3", "MAT4" by component count; nullptr for any other count.
const char* accessorTypeName(int components);

// How EXT_meshopt_compression encodes a bufferView.
struct ViewCodec {
  const char* mode = nullptr;  // "ATTRIBUTES", "TRIANGLES", "INDICES"; nullptr: stored as is
  size_t count = 0, stride = 0;
};

struct EncodedAccessor {
  Json accessor;                   // every member but bufferView, in output order
  std::span<const uint8_t> bytes;  // the view's bytes, in the arena or in the scene; empty: no view
  int target = 0;                  // bufferView target; 0: none
  size_t byteStride = 0;           // 0: tightly packed
  bool shared = false;             // one view for every accessor with equal bytes and JSON
  uint64_t hash = 0;               // of bytes and JSON, when shared
  ViewCodec codec;                 // the view's codec
  bool needsQuantization = false;  // an encoding only KHR_mesh_quantization allows
};

// FLOAT; all-zero data gets no view (glTF reads an accessor without one as
// zeros). Vertex streams (target ARRAY_BUFFER) are shared. `bounds`: min/max.
EncodedAccessor encodeFloatAccessor(const std::vector<float>& data, int components, int target, bool bounds,
                                    const std::string& pointer);
// JOINTS_n as UNSIGNED_BYTE when every index fits, else UNSIGNED_SHORT.
ComponentType jointsComponentType(const Attribute& a, const std::string& pointer);
EncodedAccessor encodeJoints(const Attribute& a, ByteArena& arena, const std::string& pointer);
// A stream with an integer Attribute::encoding, whose data already holds the
// integers' values exactly; POSITION gets min/max in the stored integers.
EncodedAccessor encodeIntegerAttribute(const Attribute& a, ByteArena& arena, const std::string& pointer);
// Whether encodeVertexAttribute(a) gives a shared stream: not JOINTS_n, and
// a FLOAT stream only when it is not all zeros (those get no view).
bool encodesSharedStream(const Attribute& a);
// Dispatches on the semantic and encoding (POSITION floats get min/max).
EncodedAccessor encodeVertexAttribute(const Attribute& a, ByteArena& arena, const std::string& pointer);
// An upper bound of the arena bytes encodeVertexAttribute takes (16-byte units).
size_t encodedArenaBytes(const Attribute& a);
// UNSIGNED_SHORT when every index is below 65535 (the restart value), else UNSIGNED_INT.
EncodedAccessor encodeIndices(const std::vector<uint32_t>& indices, bool triangles, ByteArena& arena,
                              const std::string& pointer);
size_t encodedArenaBytes(const std::vector<uint32_t>& indices);

}  // namespace toonbake
