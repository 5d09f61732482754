// Draco compression of one triangle primitive for KHR_draco_mesh_compression,
// through Draco's core draco::Mesh / draco::Encoder API only (never Draco's
// glTF transcoder, see docs/design-notes.md).
//
// One Draco point per vertex, no deduplication. The encoded bytes are decoded
// again right away: Draco may drop unreferenced points, split non-manifold
// ones or reorder both points and faces, so the counts (and the POSITION
// bounds) the writer puts into the accessors come from the decoded mesh,
// which is exactly what a reader will see.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "scene/scene.h"

namespace toonbake {

struct DracoSettings {
  int positionBits = 14;  // <= 0: no quantization (lossless float)
  int normalBits = 10;
  int texcoordBits = 12;
  int colorBits = 8;
  int genericBits = 12;
  int speed = 3;  // 0 slowest/best .. 10 fastest, for encoding and decoding
};

struct DracoInputAttribute {
  const Attribute* attribute = nullptr;
  // How the glTF accessor stores it: Float, or UnsignedByte / UnsignedShort
  // (JOINTS_n). Integer values are rounded.
  ComponentType componentType = ComponentType::Float;
};

struct DracoEncodedMesh {
  std::vector<uint8_t> bytes;
  size_t pointCount = 0;            // decoded points: the count of every attribute accessor
  size_t faceCount = 0;             // decoded triangles: indices accessor count is 3x this
  std::vector<uint32_t> uniqueIds;  // per input attribute, same order
  // Bounds of the decoded (dequantized) positions when there is a POSITION.
  bool hasPositionBounds = false;
  std::array<float, 3> positionMin{}, positionMax{};
};

// Draco attribute type for a glTF semantic: POSITION, NORMAL, TEX_COORD,
// COLOR, or GENERIC (JOINTS, WEIGHTS, TANGENT, custom).
int dracoAttributeType(const std::string& semantic);

// indices: the triangle list, or nullptr for 0..vertexCount-1 (the trailing
// vertexCount % 3 vertices are then not part of a face). Edgebreaker when
// indexed, sequential otherwise. Throws AssetError("", pointer, message).
DracoEncodedMesh encodeDracoMesh(const std::vector<DracoInputAttribute>& attributes, size_t vertexCount,
                                 const std::vector<uint32_t>* indices, const DracoSettings& settings,
                                 const std::string& pointer);

}  // namespace toonbake
