#include "scene/draco_decode.h"

#include <cmath>

#include <draco/compression/decode.h>

namespace toonbake {

namespace {
float normalizeScale(int componentType) {
  switch (componentType) {
    case 5120: return 1.0f / 127.0f;
    case 5121: return 1.0f / 255.0f;
    case 5122: return 1.0f / 32767.0f;
    case 5123: return 1.0f / 65535.0f;
    default: return 1.0f;
  }
}
}  // namespace

void decodeDracoPrimitive(const JsonContext& c, const std::string& pointer, const Json& primitiveJson,
                          const Json& extension, const BinaryData& data, const Accessors& accessors, Primitive& prim) {
  const std::string ep = childPointer(childPointer(pointer, "extensions"), "KHR_draco_mesh_compression");
  requireObject(c, extension, ep);
  const int view = readIndex(c, extension, ep, "bufferView", data.views.size(), "bufferView", true);
  const BufferViewData& bytes = data.views[size_t(view)];
  if (!bytes.hasData) c.fail(childPointer(ep, "bufferView"), "refers to a buffer without data");
  const Json* attributes = findMember(extension, "attributes");
  if (!attributes || !attributes->is_object()) c.fail(ep, "missing 'attributes' object");

  draco::DecoderBuffer buffer;
  buffer.Init(reinterpret_cast<const char*>(bytes.bytes.data()), bytes.bytes.size());
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
  if (!decoded.ok()) c.fail(ep, std::string("Draco decoding failed: ") + decoded.status().error_msg());
  const std::unique_ptr<draco::Mesh> mesh = std::move(decoded).value();
  const size_t points = mesh->num_points();

  const Json& primAttributes = primitiveJson["attributes"];
  for (auto it = attributes->begin(); it != attributes->end(); ++it) {
    const std::string ap = childPointer(childPointer(ep, "attributes"), it.key());
    if (!it.value().is_number_integer()) c.fail(ap, "must be an integer Draco attribute id");
    const Json* accessorIndex = findMember(primAttributes, it.key().c_str());
    if (!accessorIndex) c.fail(ap, "names an attribute the primitive does not have");
    const AccessorInfo& info = accessors.info(accessorIndex->get<int>());
    const int64_t id = it.value().get<int64_t>();
    const draco::PointAttribute* att =
        (id >= 0 && id <= 0xFFFFFFFF) ? mesh->GetAttributeByUniqueId(uint32_t(id)) : nullptr;
    if (!att) c.fail(ap, "Draco attribute id " + std::to_string(id) + " is not in the compressed mesh");
    if (info.count != points)
      c.fail(Accessors::pointer(accessorIndex->get<int>()), "count " + std::to_string(info.count) +
                                                                " differs from the " + std::to_string(points) +
                                                                " points Draco decoded");
    if (att->num_components() != info.components)
      c.fail(ap, "Draco attribute has " + std::to_string(att->num_components()) + " components, the accessor " +
                     std::to_string(info.components));
    Attribute a;
    a.semantic = it.key();
    a.components = info.components;
    a.sourceType = toComponentType(info.componentType);
    a.sourceNormalized = info.normalized;
    a.data.resize(points * size_t(info.components));
    const float scale = (info.normalized && !att->normalized()) ? normalizeScale(info.componentType) : 1.0f;
    for (uint32_t p = 0; p < points; ++p) {
      float* dst = a.data.data() + size_t(p) * size_t(info.components);
      if (!att->ConvertValue<float>(att->mapped_index(draco::PointIndex(p)), int8_t(info.components), dst))
        c.fail(ap, "Draco attribute values cannot be converted");
      for (int k = 0; k < info.components; ++k) {
        dst[k] *= scale;
        if (!std::isfinite(dst[k])) c.fail(ap, "decoded a NaN or infinite value");
      }
    }
    prim.attributes.push_back(std::move(a));
  }
  // Attributes not compressed by Draco (allowed by the extension) are read normally by the caller.

  if (findMember(primitiveJson, "indices")) {
    prim.hasIndices = true;
    prim.indices.resize(size_t(mesh->num_faces()) * 3);
    for (uint32_t f = 0; f < mesh->num_faces(); ++f) {
      const auto& face = mesh->face(draco::FaceIndex(f));
      for (int k = 0; k < 3; ++k) prim.indices[size_t(f) * 3 + size_t(k)] = face[k].value();
    }
  }
}

}  // namespace toonbake
