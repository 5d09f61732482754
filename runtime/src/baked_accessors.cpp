// See baked_accessors.h.
#include "baked_accessors.h"

#include <cmath>
#include <cstring>

#include <meshoptimizer.h>

namespace toonbake::rt {
namespace {

size_t componentSize(int type) {
  switch (type) {
    case 5120:
    case 5121: return 1;
    case 5122:
    case 5123: return 2;
    case 5125:
    case 5126: return 4;
    default: return 0;
  }
}

unsigned componentsOf(const std::string& type) {
  if (type == "SCALAR") return 1;
  if (type == "VEC2") return 2;
  if (type == "VEC3") return 3;
  if (type == "VEC4") return 4;
  if (type == "MAT2") return 4;
  if (type == "MAT3") return 9;
  if (type == "MAT4") return 16;
  return 0;
}

// One little-endian value of type T at p (any alignment).
template <class T>
T loadAs(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

float readComponent(const uint8_t* p, int type, bool normalized) {
  switch (type) {
    case 5126: return loadAs<float>(p);
    case 5121: return normalized ? float(p[0]) / 255.0f : float(p[0]);
    case 5120: {
      const int8_t v = loadAs<int8_t>(p);
      return normalized ? std::fmax(float(v) / 127.0f, -1.0f) : float(v);
    }
    case 5123: {
      const uint16_t v = loadAs<uint16_t>(p);
      return normalized ? float(v) / 65535.0f : float(v);
    }
    case 5122: {
      const int16_t v = loadAs<int16_t>(p);
      return normalized ? std::fmax(float(v) / 32767.0f, -1.0f) : float(v);
    }
    case 5125: {
      const uint32_t v = loadAs<uint32_t>(p);
      return normalized ? float(double(v) / 4294967295.0) : float(v);
    }
    default: return 0;
  }
}

}  // namespace

// EXT_meshopt_compression: decodes the compressed range into the view's own
// bytes (in the fallback buffer), so every reader below sees plain data.
void AccessorReader::decodeMeshopt(const Json& m, const std::string& p, const View& view) {
  reader_.object(m, p);
  const int source = reader_.index(m, "buffer", p, scene_.buffers.size(), "buffer");
  if (source < 0) reader_.fail(p, "missing required 'buffer'");
  if (source == view.buffer) reader_.fail(p + "/buffer", "decodes into the buffer it reads from");
  const size_t offset = size_t(reader_.integer(m, "byteOffset", p, 0, 0, int64_t(1) << 32));
  const size_t length = size_t(reader_.requiredInteger(m, "byteLength", p, 1, int64_t(1) << 32));
  const size_t stride = size_t(reader_.requiredInteger(m, "byteStride", p, 1, 256));
  const size_t count = size_t(reader_.requiredInteger(m, "count", p, 1, int64_t(1) << 31));
  const std::string mode = reader_.string(m, "mode", p, "");
  const std::string filter = reader_.string(m, "filter", p, "NONE");
  if (filter != "NONE") reader_.fail(p + "/filter", "meshopt filter " + filter + " is not read by the runtime");
  const std::vector<uint8_t>& in = scene_.buffers[size_t(source)];
  if (offset > in.size() || length > in.size() - offset) reader_.fail(p, "compressed range lies outside its buffer");
  if (count * stride > view.length) reader_.fail(p, "decodes to more bytes than the bufferView holds");
  uint8_t* out = scene_.buffers[size_t(view.buffer)].data() + view.offset;
  int rc = -1;
  if (mode == "ATTRIBUTES") {
    if (stride % 4 != 0) reader_.fail(p + "/byteStride", "must be a multiple of 4 for ATTRIBUTES");
    rc = meshopt_decodeVertexBuffer(out, count, stride, in.data() + offset, length);
  } else if (mode == "TRIANGLES" || mode == "INDICES") {
    if (stride != 2 && stride != 4) reader_.fail(p + "/byteStride", "must be 2 or 4 for indices");
    if (mode == "TRIANGLES" && count % 3 != 0) reader_.fail(p + "/count", "TRIANGLES needs a multiple of 3");
    rc = mode == "TRIANGLES" ? meshopt_decodeIndexBuffer(out, count, stride, in.data() + offset, length)
                             : meshopt_decodeIndexSequence(out, count, stride, in.data() + offset, length);
  } else {
    reader_.fail(p + "/mode", "expected ATTRIBUTES, TRIANGLES or INDICES, got \"" + mode + "\"");
  }
  if (rc != 0) reader_.fail(p, "meshopt data does not decode (code " + std::to_string(rc) + ")");
}

AccessorReader::AccessorReader(const JsonReader& reader, const Json& document, BakedScene& scene)
    : reader_(reader), scene_(scene) {
  const Json& views = reader.optionalArray(document, "bufferViews", "");
  for (size_t i = 0; i < views.size(); ++i) {
    const std::string p = JsonReader::child("/bufferViews", i);
    const Json& v = reader.object(views[i], p);
    View view;
    view.buffer = reader.index(v, "buffer", p, scene.buffers.size(), "buffer");
    if (view.buffer < 0) reader.fail(p, "missing required 'buffer'");
    view.offset = size_t(reader.integer(v, "byteOffset", p, 0, 0, int64_t(1) << 32));
    view.length = size_t(reader.requiredInteger(v, "byteLength", p, 1, int64_t(1) << 32));
    view.stride = size_t(reader.integer(v, "byteStride", p, 0, 4, 252));
    const size_t bufferSize = scene.buffers[size_t(view.buffer)].size();
    if (view.offset > bufferSize || view.length > bufferSize - view.offset)
      reader.fail(p, "range [" + std::to_string(view.offset) + ", " + std::to_string(view.offset + view.length) +
                         ") lies outside buffer " + std::to_string(view.buffer) + " (" + std::to_string(bufferSize) +
                         " bytes)");
    if (view.stride % 4 != 0) reader.fail(p + "/byteStride", "must be a multiple of 4");
    if (const Json* ext = reader.member(v, "extensions"))
      if (const Json* m = reader.member(reader.object(*ext, p + "/extensions"), "EXT_meshopt_compression"))
        decodeMeshopt(*m, p + "/extensions/EXT_meshopt_compression", view);
    views_.push_back(view);
  }
  const Json& accessors = reader.optionalArray(document, "accessors", "");
  for (size_t i = 0; i < accessors.size(); ++i) {
    const std::string p = JsonReader::child("/accessors", i);
    const Json& j = reader.object(accessors[i], p);
    Accessor a;
    if (reader.member(j, "sparse"))
      reader.fail(p + "/sparse", "sparse accessors are not read by the runtime (bake the file first)");
    a.view = reader.index(j, "bufferView", p, views_.size(), "bufferView");
    a.offset = size_t(reader.integer(j, "byteOffset", p, 0, 0, int64_t(1) << 32));
    a.count = size_t(reader.requiredInteger(j, "count", p, 1, int64_t(1) << 31));
    a.componentType = int(reader.requiredInteger(j, "componentType", p, 0, 1 << 16));
    if (componentSize(a.componentType) == 0)
      reader.fail(p + "/componentType", "unknown component type " + std::to_string(a.componentType));
    a.components = componentsOf(reader.string(j, "type", p, ""));
    if (a.components == 0) reader.fail(p + "/type", "missing or unknown accessor type");
    a.normalized = reader.boolean(j, "normalized", p, false);
    if (a.normalized && (a.componentType == 5126 || a.componentType == 5125))
      reader.fail(p + "/normalized", "only BYTE, UNSIGNED_BYTE, SHORT and UNSIGNED_SHORT can be normalized");
    if (a.view < 0 && reader.member(j, "byteOffset"))
      reader.fail(p + "/byteOffset", "an accessor without a bufferView has no byteOffset");
    if (a.view < 0) {  // no bufferView: all zeros (our writer emits all-zero data this way)
      accessors_.push_back(a);
      continue;
    }
    const View& v = views_[size_t(a.view)];
    const size_t elem = componentSize(a.componentType) * a.components;
    const size_t stride = v.stride ? v.stride : elem;
    if (a.offset % componentSize(a.componentType) != 0)
      reader.fail(p + "/byteOffset", "not a multiple of the component size");
    // offset + stride * (count - 1) + elem <= view length, without overflow.
    if (a.offset > v.length || elem > v.length - a.offset || (a.count - 1) > (v.length - a.offset - elem) / stride)
      reader.fail(p, std::to_string(a.count) + " elements of " + std::to_string(elem) + " bytes from offset " +
                         std::to_string(a.offset) + " read past the end of bufferView " + std::to_string(a.view) +
                         " (" + std::to_string(v.length) + " bytes)");
    accessors_.push_back(a);
  }
}

const AccessorReader::Accessor& AccessorReader::accessor(int index, const std::string& usePointer) const {
  if (index < 0 || size_t(index) >= accessors_.size())
    reader_.fail(usePointer, "accessor " + std::to_string(index) + " does not exist (" +
                                 std::to_string(accessors_.size()) + " present)");
  return accessors_[size_t(index)];
}

const uint8_t* AccessorReader::elementBase(const Accessor& a, size_t& stride) {
  if (a.view < 0) {
    // Zeros, as glTF defines an accessor without a bufferView: a zeroed block, stride 0.
    const size_t elem = componentSize(a.componentType) * a.components;
    stride = 0;
    return scene_.converted.emplace_back(elem, 0).data();
  }
  const View& v = views_[size_t(a.view)];
  const size_t elem = componentSize(a.componentType) * a.components;
  stride = v.stride ? v.stride : elem;
  return scene_.buffers[size_t(v.buffer)].data() + v.offset + a.offset;
}

FloatStream AccessorReader::floats(int index, unsigned componentMask, const std::string& usePointer) {
  const Accessor& a = accessor(index, usePointer);
  const std::string p = JsonReader::child("/accessors", size_t(index));
  if (!(componentMask & (1u << a.components)))
    reader_.fail(p + "/type", "has " + std::to_string(a.components) + " components, not what " + usePointer + " needs");
  if (a.componentType != 5126 && !a.normalized)
    reader_.fail(p + "/componentType", "must be FLOAT or normalized for " + usePointer);
  size_t stride = 0;
  const uint8_t* base = elementBase(a, stride);
  if (auto cached = floatsOf_.find(index); cached != floatsOf_.end()) return cached->second;
  FloatStream s;
  s.count = uint32_t(a.count);
  s.components = a.components;
  const size_t elem = a.components * 4;
  const bool inPlace = a.componentType == 5126 && stride == elem &&
                       (reinterpret_cast<uintptr_t>(base) % 4) == 0;  // stride 0 (zeros) converts
  if (inPlace) {
    s.bytes = base;
  } else {
    std::vector<uint8_t>& out = scene_.converted.emplace_back(a.count * elem);
    const size_t cs = componentSize(a.componentType);
    for (size_t i = 0; i < a.count; ++i)
      for (unsigned c = 0; c < a.components; ++c) {
        const float f = readComponent(base + i * stride + c * cs, a.componentType, a.normalized);
        std::memcpy(&out[(i * a.components + c) * 4], &f, 4);
      }
    s.bytes = out.data();
    if (a.normalized && stride != 0) {
      s.stored = base;
      s.storedStride = uint32_t(stride);
      s.storedType = uint16_t(a.componentType);
    }
  }
  for (size_t i = 0; i < size_t(s.count) * s.components; ++i) {
    float f;
    std::memcpy(&f, s.bytes + i * 4, 4);
    if (!std::isfinite(f)) reader_.fail(p, "element " + std::to_string(i / s.components) + " is not finite");
  }
  floatsOf_[index] = s;  // the same accessor used again is the same bytes (uploaded once)
  return s;
}

FloatStream AccessorReader::integersAsFloats(int index, unsigned componentMask, const std::string& usePointer) {
  const Accessor& a = accessor(index, usePointer);
  const std::string p = JsonReader::child("/accessors", size_t(index));
  if (a.components > 4 || !(componentMask & (1u << a.components)))
    reader_.fail(p + "/type", "has " + std::to_string(a.components) + " components, not what " + usePointer + " needs");
  if (a.componentType != 5121 && a.componentType != 5123)
    reader_.fail(p + "/componentType", "must be UNSIGNED_BYTE or UNSIGNED_SHORT for " + usePointer);
  size_t stride = 0;
  const uint8_t* base = elementBase(a, stride);
  std::vector<uint8_t>& out = scene_.converted.emplace_back(a.count * a.components * 4);
  const size_t cs = componentSize(a.componentType);
  for (size_t i = 0; i < a.count; ++i)
    for (unsigned c = 0; c < a.components; ++c) {
      const float f = readComponent(base + i * stride + c * cs, a.componentType, false);
      std::memcpy(&out[(i * a.components + c) * 4], &f, 4);
    }
  FloatStream s;
  s.bytes = out.data();
  s.count = uint32_t(a.count);
  s.components = a.components;
  return s;
}

FloatStream AccessorReader::colors(int index, const std::string& usePointer) {
  const FloatStream f = floats(index, (1u << 3) | (1u << 4), usePointer);
  if (f.components == 4) return f;
  std::vector<uint8_t>& out = scene_.converted.emplace_back(size_t(f.count) * 16);
  for (size_t i = 0; i < f.count; ++i) {
    const float v[4] = {f.at(i, 0), f.at(i, 1), f.at(i, 2), 1.0f};
    std::memcpy(&out[i * 16], v, 16);
  }
  return FloatStream{out.data(), f.count, 4};
}

IndexStream AccessorReader::indices(int index, const std::string& usePointer) {
  const Accessor& a = accessor(index, usePointer);
  const std::string p = JsonReader::child("/accessors", size_t(index));
  if (a.components != 1) reader_.fail(p + "/type", "indices must be SCALAR");
  if (a.componentType != 5121 && a.componentType != 5123 && a.componentType != 5125)
    reader_.fail(p + "/componentType", "indices must be UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
  if (a.normalized) reader_.fail(p + "/normalized", "indices must not be normalized");
  size_t stride = 0;
  const uint8_t* base = elementBase(a, stride);
  const size_t cs = componentSize(a.componentType);
  IndexStream s;
  s.count = uint32_t(a.count);
  if (cs >= 2 && stride == cs && (reinterpret_cast<uintptr_t>(base) % cs) == 0) {  // stride 0 (zeros) converts
    s.bytes = base;
    s.bytesPerIndex = uint32_t(cs);
    const uint32_t restart = cs == 2 ? 0xFFFFu : 0xFFFFFFFFu;
    for (size_t i = 0; i < a.count; ++i)
      if (s.at(i) == restart)
        reader_.fail(p, "index " + std::to_string(restart) + " at element " + std::to_string(i) +
                            " is the primitive restart value");
  } else {
    // 8-bit or strided: widened to 16/32 bits once (Vulkan core has no 8-bit indices).
    const uint32_t width = cs == 4 ? 4 : 2;
    std::vector<uint8_t>& out = scene_.converted.emplace_back(a.count * width);
    for (size_t i = 0; i < a.count; ++i) {
      uint32_t v = 0;  // little-endian: the low cs bytes
      std::memcpy(&v, base + i * stride, cs);
      if (v == (cs == 1 ? 0xFFu : cs == 2 ? 0xFFFFu : 0xFFFFFFFFu))
        reader_.fail(
            p, "index " + std::to_string(v) + " at element " + std::to_string(i) + " is the primitive restart value");
      if (width == 2) {
        const uint16_t w = uint16_t(v);
        std::memcpy(&out[i * 2], &w, 2);
      } else std::memcpy(&out[i * 4], &v, 4);
    }
    s.bytes = out.data();
    s.bytesPerIndex = width;
  }
  return s;
}

}  // namespace toonbake::rt
