#include "scene/draco_encode.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <draco/attributes/geometry_attribute.h>
#include <draco/compression/config/compression_shared.h>
#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/core/decoder_buffer.h>
#include <draco/core/draco_types.h>
#include <draco/core/encoder_buffer.h>
#include <draco/mesh/mesh.h>

#include "scene/error.h"

namespace toonbake {

namespace {

bool startsWith(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

draco::DataType dracoDataType(ComponentType type) {
  switch (type) {
    case ComponentType::UnsignedByte: return draco::DT_UINT8;
    case ComponentType::UnsignedShort: return draco::DT_UINT16;
    case ComponentType::Float: return draco::DT_FLOAT32;
    default: return draco::DT_INVALID;
  }
}

template <typename T>
void setIntegerValues(draco::PointAttribute& pa, const Attribute& a, size_t count) {
  const size_t comps = size_t(a.components);
  std::vector<T> value(comps);
  for (size_t i = 0; i < count; ++i) {
    for (size_t c = 0; c < comps; ++c) {
      float v = std::round(a.data[i * comps + c]);
      v = std::clamp(v, 0.0f, float(std::numeric_limits<T>::max()));
      value[c] = T(v);
    }
    pa.SetAttributeValue(draco::AttributeValueIndex(uint32_t(i)), value.data());
  }
}

}  // namespace

int dracoAttributeType(const std::string& semantic) {
  if (semantic == "POSITION") return draco::GeometryAttribute::POSITION;
  if (semantic == "NORMAL") return draco::GeometryAttribute::NORMAL;
  if (startsWith(semantic, "TEXCOORD_")) return draco::GeometryAttribute::TEX_COORD;
  if (startsWith(semantic, "COLOR_")) return draco::GeometryAttribute::COLOR;
  // TANGENT, JOINTS_n, WEIGHTS_n and custom attributes: Draco's own TANGENT /
  // JOINTS / WEIGHTS types exist only in transcoder builds and are not part of
  // the bitstream KHR_draco_mesh_compression readers decode.
  return draco::GeometryAttribute::GENERIC;
}

DracoEncodedMesh encodeDracoMesh(const std::vector<DracoInputAttribute>& attributes, size_t vertexCount,
                                 const std::vector<uint32_t>* indices, const DracoSettings& settings,
                                 const std::string& pointer) {
  auto fail = [&](const std::string& message) { return AssetError("", pointer, "Draco: " + message); };

  if (vertexCount == 0 || vertexCount > std::numeric_limits<uint32_t>::max())
    throw fail("unsupported vertex count " + std::to_string(vertexCount));

  draco::Mesh mesh;
  mesh.set_num_points(uint32_t(vertexCount));

  if (indices) {
    if (indices->size() % 3 != 0) throw fail("index count is not a multiple of 3");
    mesh.SetNumFaces(indices->size() / 3);
    for (size_t f = 0; f < indices->size() / 3; ++f) {
      draco::Mesh::Face face;
      for (size_t k = 0; k < 3; ++k) {
        uint32_t index = (*indices)[f * 3 + k];
        if (index >= vertexCount) throw fail("index " + std::to_string(index) + " out of range");
        face[k] = draco::PointIndex(index);
      }
      mesh.SetFace(draco::FaceIndex(uint32_t(f)), face);
    }
  } else {
    mesh.SetNumFaces(vertexCount / 3);
    for (size_t f = 0; f < vertexCount / 3; ++f) {
      draco::Mesh::Face face;
      for (size_t k = 0; k < 3; ++k) face[k] = draco::PointIndex(uint32_t(f * 3 + k));
      mesh.SetFace(draco::FaceIndex(uint32_t(f)), face);
    }
  }
  if (mesh.num_faces() == 0) throw fail("no triangles");

  DracoEncodedMesh result;
  for (const DracoInputAttribute& input : attributes) {
    const Attribute& a = *input.attribute;
    if (a.components < 1 || a.components > 16) throw fail(a.semantic + ": unsupported component count");
    if (a.count() != vertexCount) throw fail(a.semantic + ": attribute count differs from the vertex count");
    const draco::DataType dataType = dracoDataType(input.componentType);
    if (dataType == draco::DT_INVALID) throw fail(a.semantic + ": unsupported component type");

    draco::GeometryAttribute geometry;
    geometry.Init(draco::GeometryAttribute::Type(dracoAttributeType(a.semantic)), nullptr, uint8_t(a.components),
                  dataType, false, int64_t(draco::DataTypeLength(dataType) * a.components), 0);
    const int id = mesh.AddAttribute(geometry, true, uint32_t(vertexCount));
    if (id < 0) throw fail(a.semantic + ": cannot add the attribute");
    draco::PointAttribute& pa = *mesh.attribute(id);
    switch (input.componentType) {
      case ComponentType::UnsignedByte: setIntegerValues<uint8_t>(pa, a, vertexCount); break;
      case ComponentType::UnsignedShort: setIntegerValues<uint16_t>(pa, a, vertexCount); break;
      default:
        for (size_t i = 0; i < vertexCount; ++i)
          pa.SetAttributeValue(draco::AttributeValueIndex(uint32_t(i)), &a.data[i * size_t(a.components)]);
        break;
    }
    result.uniqueIds.push_back(pa.unique_id());
  }

  draco::Encoder encoder;
  const int speed = std::clamp(settings.speed, 0, 10);
  encoder.SetSpeedOptions(speed, speed);
  auto quantize = [&](draco::GeometryAttribute::Type type, int bits) {
    if (bits > 0) encoder.SetAttributeQuantization(type, bits);
  };
  quantize(draco::GeometryAttribute::POSITION, settings.positionBits);
  quantize(draco::GeometryAttribute::NORMAL, settings.normalBits);
  quantize(draco::GeometryAttribute::TEX_COORD, settings.texcoordBits);
  quantize(draco::GeometryAttribute::COLOR, settings.colorBits);
  quantize(draco::GeometryAttribute::GENERIC, settings.genericBits);
  encoder.SetEncodingMethod(indices ? draco::MESH_EDGEBREAKER_ENCODING : draco::MESH_SEQUENTIAL_ENCODING);

  draco::EncoderBuffer encoded;
  const draco::Status status = encoder.EncodeMeshToBuffer(mesh, &encoded);
  if (!status.ok()) throw fail(status.error_msg_string());
  result.bytes.assign(reinterpret_cast<const uint8_t*>(encoded.data()),
                      reinterpret_cast<const uint8_t*>(encoded.data()) + encoded.size());

  // Decode what we wrote: the accessors must describe the decoded mesh.
  draco::DecoderBuffer decoderBuffer;
  decoderBuffer.Init(encoded.data(), encoded.size());
  draco::Decoder decoder;
  auto decodedOr = decoder.DecodeMeshFromBuffer(&decoderBuffer);
  if (!decodedOr.ok()) throw fail("cannot decode the encoded mesh: " + decodedOr.status().error_msg_string());
  const std::unique_ptr<draco::Mesh> decoded = std::move(decodedOr).value();
  result.pointCount = decoded->num_points();
  result.faceCount = decoded->num_faces();
  if (result.pointCount == 0 || result.faceCount == 0) throw fail("the encoded mesh decodes to nothing");

  for (size_t i = 0; i < attributes.size(); ++i) {
    const int id = decoded->GetAttributeIdByUniqueId(result.uniqueIds[i]);
    if (id < 0) throw fail(attributes[i].attribute->semantic + ": missing from the decoded mesh");
    if (attributes[i].attribute->semantic != "POSITION") continue;
    const draco::PointAttribute& pa = *decoded->attribute(id);
    const int8_t comps = int8_t(std::min(attributes[i].attribute->components, 3));
    result.positionMin.fill(std::numeric_limits<float>::infinity());
    result.positionMax.fill(-std::numeric_limits<float>::infinity());
    for (uint32_t p = 0; p < decoded->num_points(); ++p) {
      std::array<float, 3> v{};
      if (!pa.ConvertValue<float>(pa.mapped_index(draco::PointIndex(p)), comps, v.data()))
        throw fail("cannot read decoded positions");
      for (int c = 0; c < comps; ++c) {
        result.positionMin[size_t(c)] = std::min(result.positionMin[size_t(c)], v[size_t(c)]);
        result.positionMax[size_t(c)] = std::max(result.positionMax[size_t(c)], v[size_t(c)]);
      }
    }
    result.hasPositionBounds = true;
  }
  return result;
}

}  // namespace toonbake
