#include "scene/binary_data.h"

#include <meshoptimizer.h>

#include "scene/file_access.h"

namespace toonbake {

namespace {

// EXT_meshopt_compression: the view's bytes are produced by decoding a range
// of another buffer with meshoptimizer's decoders.
ByteVector decodeMeshoptView(const JsonContext& c, const Json& ext, const std::string& p, const BinaryData& data,
                             uint64_t viewLength) {
  const int buffer = readIndex(c, ext, p, "buffer", data.buffers.size(), "buffer", true);
  if (!data.bufferHasData[size_t(buffer)])
    c.fail(childPointer(p, "buffer"), "compressed data refers to a buffer without data");
  const uint64_t offset = readUnsigned(c, ext, p, "byteOffset", 0);
  const uint64_t length = readUnsigned(c, ext, p, "byteLength", 0, true);
  const uint64_t stride = readUnsigned(c, ext, p, "byteStride", 0, true);
  const uint64_t count = readUnsigned(c, ext, p, "count", 0, true);
  const std::string mode = readString(c, ext, p, "mode", "", true);
  const std::string filter = readString(c, ext, p, "filter", "NONE");
  const auto& src = data.buffers[size_t(buffer)];
  if (offset > src.size() || length > src.size() - offset)
    c.fail(p, "compressed range [" + std::to_string(offset) + ", +" + std::to_string(length) +
                  ") runs past the end of buffer " + std::to_string(buffer) + " (" + std::to_string(src.size()) +
                  " bytes)");
  if (stride == 0 || stride > 256) c.fail(childPointer(p, "byteStride"), "must be in 1..256");
  // The decoded size is count * stride; refuse sizes no real asset has before allocating.
  // The decoded size must be the view's byteLength, checked before allocating.
  if (count > (uint64_t(1) << 32) || count * stride != viewLength)
    c.fail(p, "count x byteStride = " + std::to_string(count) + " x " + std::to_string(stride) +
                  " differs from the bufferView's byteLength " + std::to_string(viewLength));
  if (count * stride > (uint64_t(1) << 34))
    c.fail(childPointer(p, "count"),
           "decoded size " + std::to_string(count) + " x " + std::to_string(stride) + " is too large");
  // Nor more than the compressed bytes can hold, so that a few bytes cannot make us allocate gigabytes.
  // Version 0 of the vertex codec (header 0xA0, the one Debian's meshoptimizer 0.18 decodes) spends at
  // least 2 header bits per 16-byte group: all zeros encode at 63.9:1 (measured). The index codecs need at
  // least one byte per index or triangle (4:1 measured). A later vertex codec version packs all-zero lanes
  // tighter; it gets 1024:1 so that the decoder, not this check, is what refuses it.
  const uint8_t header = length > 0 ? src[size_t(offset)] : 0;
  const uint64_t ratio = (mode == "ATTRIBUTES" && header != 0xA0) ? 1024 : 64;
  if (count * stride > ratio * length + 4096)
    c.fail(p, std::to_string(count * stride) + " decoded bytes (count x byteStride) cannot come from " +
                  std::to_string(length) + " compressed bytes");
  ByteVector out(size_t(count * stride));
  const unsigned char* in = src.data() + offset;
  int rc = -1;
  if (mode == "ATTRIBUTES") {
    if (stride % 4 != 0) c.fail(childPointer(p, "byteStride"), "must be a multiple of 4 for ATTRIBUTES");
    rc = meshopt_decodeVertexBuffer(out.data(), size_t(count), size_t(stride), in, size_t(length));
  } else if (mode == "TRIANGLES") {
    if (stride != 2 && stride != 4) c.fail(childPointer(p, "byteStride"), "must be 2 or 4 for TRIANGLES");
    if (count % 3 != 0) c.fail(childPointer(p, "count"), "must be a multiple of 3 for TRIANGLES");
    rc = meshopt_decodeIndexBuffer(out.data(), size_t(count), size_t(stride), in, size_t(length));
  } else if (mode == "INDICES") {
    if (stride != 2 && stride != 4) c.fail(childPointer(p, "byteStride"), "must be 2 or 4 for INDICES");
    rc = meshopt_decodeIndexSequence(out.data(), size_t(count), size_t(stride), in, size_t(length));
  } else {
    c.fail(childPointer(p, "mode"), "unknown mode '" + mode + "'");
  }
  if (rc != 0) c.fail(p, "meshopt decoding failed (code " + std::to_string(rc) + ")");
  if (filter == "OCTAHEDRAL") {
    if (stride != 4 && stride != 8) c.fail(childPointer(p, "filter"), "OCTAHEDRAL needs byteStride 4 or 8");
    meshopt_decodeFilterOct(out.data(), size_t(count), size_t(stride));
  } else if (filter == "QUATERNION") {
    if (stride != 8) c.fail(childPointer(p, "filter"), "QUATERNION needs byteStride 8");
    meshopt_decodeFilterQuat(out.data(), size_t(count), size_t(stride));
  } else if (filter == "EXPONENTIAL") {
    if (stride % 4 != 0) c.fail(childPointer(p, "filter"), "EXPONENTIAL needs a byteStride multiple of 4");
    meshopt_decodeFilterExp(out.data(), size_t(count), size_t(stride));
  } else if (filter != "NONE") {
    c.fail(childPointer(p, "filter"), "unknown filter '" + filter + "'");
  }
  return out;
}

}  // namespace

BinaryData loadBinaryData(const JsonContext& c, const Json& doc, const std::filesystem::path& assetDir,
                          const GlbChunks* glb) {
  BinaryData data;
  const Json& buffers = readArray(c, doc, "", "buffers");
  for (size_t i = 0; i < buffers.size(); ++i) {
    const std::string p = childPointer("/buffers", i);
    const Json& b = buffers[i];
    requireObject(c, b, p);
    const uint64_t byteLength = readUnsigned(c, b, p, "byteLength", 0, true);
    if (byteLength == 0) c.fail(childPointer(p, "byteLength"), "must be at least 1");
    const Json* uriField = findMember(b, "uri");
    std::span<const uint8_t> bytes;
    bool hasData = true;
    if (uriField) {
      if (!uriField->is_string()) c.fail(childPointer(p, "uri"), "must be a string");
      const std::string uri = uriField->get<std::string>();
      if (isDataUri(uri)) {
        DataUri d = decodeDataUri(uri, c.file, childPointer(p, "uri"));
        if (d.mimeType != "application/octet-stream" && d.mimeType != "application/gltf-buffer")
          c.fail(childPointer(p, "uri"), "data URI media type '" + d.mimeType + "' is not a buffer type");
        data.owned.emplace_back(d.bytes.begin(), d.bytes.end());
      } else {
        const auto path = resolveAssetUri(assetDir, uri, c.file, childPointer(p, "uri"));
        data.owned.push_back(readResolvedAssetFile(path, c.file, childPointer(p, "uri")));
      }
      bytes = data.owned.back();
    } else if (i == 0 && glb && glb->hasBin) {
      bytes = glb->bin;
    } else if (i == 0 && glb) {
      c.fail(p, "buffer 0 has no uri but the GLB has no BIN chunk");
    } else {
      // No data: legal when nothing reads it (a meshopt fallback buffer, or
      // data an extension supplies). Reading it is an error at that point.
      hasData = false;
    }
    if (hasData) {
      if (bytes.size() < byteLength)
        c.fail(childPointer(p, "byteLength"), "is " + std::to_string(byteLength) + " but the data holds only " +
                                                  std::to_string(bytes.size()) + " bytes");
      // A GLB BIN chunk may be longer than the buffer (the validator only warns); other sources must match.
      if (uriField && bytes.size() > byteLength)
        c.fail(childPointer(p, "byteLength"),
               "is " + std::to_string(byteLength) + " but the data holds " + std::to_string(bytes.size()) + " bytes");
      bytes = bytes.first(size_t(byteLength));
    }
    data.buffers.push_back(bytes);
    data.bufferHasData.push_back(hasData);
  }
  // An unreferenced BIN chunk is allowed (the validator only warns); nothing reads it.

  const Json& views = readArray(c, doc, "", "bufferViews");
  data.views.reserve(views.size());
  for (size_t i = 0; i < views.size(); ++i) {
    const std::string p = childPointer("/bufferViews", i);
    const Json& v = views[i];
    requireObject(c, v, p);
    const int buffer = readIndex(c, v, p, "buffer", data.buffers.size(), "buffer", true);
    const uint64_t offset = readUnsigned(c, v, p, "byteOffset", 0);
    const uint64_t length = readUnsigned(c, v, p, "byteLength", 0, true);
    if (length == 0) c.fail(childPointer(p, "byteLength"), "must be at least 1");
    BufferViewData view;
    view.byteOffset = offset;
    view.byteLength = length;
    view.byteStride = uint32_t(readUnsigned(c, v, p, "byteStride", 0));
    if (findMember(v, "byteStride") && (view.byteStride < 4 || view.byteStride > 252 || view.byteStride % 4 != 0))
      c.fail(childPointer(p, "byteStride"), "must be a multiple of 4 in 4..252");
    view.target = readEnum(c, v, p, "target", 0, {34962, 34963});
    if (view.byteStride && view.target == 34963)
      c.fail(childPointer(p, "byteStride"), "an index bufferView must not have a byteStride");
    if (view.byteStride > length)
      c.fail(childPointer(p, "byteStride"),
             "byteStride " + std::to_string(view.byteStride) + " is larger than byteLength " + std::to_string(length));
    const auto& buf = data.buffers[size_t(buffer)];
    const uint64_t declared = readUnsigned(c, buffers[size_t(buffer)], "", "byteLength", 0);
    if (offset > declared || length > declared - offset)
      c.fail(p, "range [" + std::to_string(offset) + ", " + std::to_string(offset + length) +
                    ") runs past the end of buffer " + std::to_string(buffer) + " (" + std::to_string(declared) +
                    " bytes)");
    const Json* ext = findMember(v, "extensions");
    const Json* meshopt = ext ? findMember(*ext, "EXT_meshopt_compression") : nullptr;
    if (!meshopt && ext) meshopt = findMember(*ext, "KHR_meshopt_compression");
    if (meshopt) {
      const std::string mp = childPointer(childPointer(p, "extensions"), "EXT_meshopt_compression");
      requireObject(c, *meshopt, mp);
      data.owned.push_back(decodeMeshoptView(c, *meshopt, mp, data, length));
      const uint64_t decodedStride = readUnsigned(c, *meshopt, mp, "byteStride", 0);
      if (data.owned.back().size() != length)
        c.fail(p, "byteLength " + std::to_string(length) + " differs from the decoded size " +
                      std::to_string(data.owned.back().size()));
      // Only vertex data carries a stride; index sequences are tightly packed.
      if (!findMember(v, "byteStride") && readString(c, *meshopt, mp, "mode", "") == "ATTRIBUTES" &&
          decodedStride % 4 == 0 && decodedStride >= 4)
        view.byteStride = uint32_t(decodedStride);
      view.bytes = data.owned.back();
      data.usedMeshopt = true;
    } else if (!data.bufferHasData[size_t(buffer)]) {
      view.hasData = false;
    } else {
      view.bytes = buf.subspan(size_t(offset), size_t(length));
    }
    data.views.push_back(view);
  }
  return data;
}

}  // namespace toonbake
