#include "scene/accessors.h"

#include "scene/huge_pages.h"

#include <cmath>
#include <cstring>
#include <functional>

namespace toonbake {

int componentSize(int componentType) {
  switch (componentType) {
    case 5120:
    case 5121: return 1;
    case 5122:
    case 5123: return 2;
    case 5125:
    case 5126: return 4;
    default: return 0;
  }
}

ComponentType toComponentType(int componentType) { return static_cast<ComponentType>(componentType); }

namespace {

int componentsOf(const std::string& type) {
  if (type == "SCALAR") return 1;
  if (type == "VEC2") return 2;
  if (type == "VEC3") return 3;
  if (type == "VEC4") return 4;
  if (type == "MAT2") return 4;
  if (type == "MAT3") return 9;
  if (type == "MAT4") return 16;
  return 0;
}

int matrixRows(const std::string& type) {
  if (type == "MAT2") return 2;
  if (type == "MAT3") return 3;
  if (type == "MAT4") return 4;
  return 0;
}

float decodeComponent(const uint8_t* p, int componentType, bool normalized) {
  switch (componentType) {
    case 5120: {
      int8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? std::max(float(v) / 127.0f, -1.0f) : float(v);
    }
    case 5121: return normalized ? float(*p) / 255.0f : float(*p);
    case 5122: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(float(v) / 32767.0f, -1.0f) : float(v);
    }
    case 5123: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? float(v) / 65535.0f : float(v);
    }
    case 5125: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return float(v);
    }
    default: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

uint32_t decodeIndex(const uint8_t* p, int componentType) {
  if (componentType == 5121) return *p;
  if (componentType == 5123) {
    uint16_t v;
    std::memcpy(&v, p, 2);
    return v;
  }
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

// Hostile documents may claim billions of elements; no real asset accessor
// comes near this, and every allocation is bounded by it.
constexpr uint64_t kMaxAccessorCount = uint64_t(1) << 28;

}  // namespace

Accessors::Accessors(const JsonContext& c, const Json& doc, const BinaryData& data) : c_(c), doc_(doc), data_(data) {
  const Json& list = readArray(c, doc, "", "accessors");
  infos_.reserve(list.size());
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string p = pointer(int(i));
    const Json& a = list[i];
    requireObject(c, a, p);
    AccessorInfo info;
    info.componentType = readEnum(c, a, p, "componentType", 0, {5120, 5121, 5122, 5123, 5125, 5126}, true);
    info.type = readString(c, a, p, "type", "", true);
    info.components = componentsOf(info.type);
    if (!info.components) {
      info.invalid = "unknown accessor type '" + info.type + "'";
      infos_.push_back(info);
      continue;
    }
    info.normalized = readBool(c, a, p, "normalized", false);
    if (info.normalized && (info.componentType == 5126 || info.componentType == 5125))
      c.fail(childPointer(p, "normalized"), "only 8- and 16-bit integer components can be normalized");
    info.count = readUnsigned(c, a, p, "count", 0, true);
    if (info.count == 0) c.fail(childPointer(p, "count"), "must be at least 1");
    if (info.count > kMaxAccessorCount)
      c.fail(childPointer(p, "count"),
             "count " + std::to_string(info.count) + " is larger than toonbake accepts (2^28)");
    info.bufferView = readIndex(c, a, p, "bufferView", data.views.size(), "bufferView");
    info.byteOffset = readUnsigned(c, a, p, "byteOffset", 0);
    const int cs = componentSize(info.componentType);
    const int rows = matrixRows(info.type);
    if (rows && cs < 4) {
      // Matrix columns start on 4-byte boundaries.
      const uint32_t column = (uint32_t(rows * cs) + 3u) & ~3u;
      info.elementSize = column * uint32_t(rows);
      info.lastElementSize = column * uint32_t(rows - 1) + uint32_t(rows * cs);
    } else {
      info.elementSize = uint32_t(info.components * cs);
      info.lastElementSize = info.elementSize;
    }
    // Without a bufferView the accessor is zeros (or sparse over zeros): its
    // size is not backed by any bytes of the file, so bound it explicitly.
    if (info.bufferView < 0 && info.count * info.elementSize > (uint64_t(256) << 20))
      c.fail(childPointer(p, "count"), "an accessor without a bufferView would decode to " +
                                           std::to_string(info.count * info.elementSize) + " bytes (limit 256 MiB)");
    if (info.bufferView < 0 && findMember(a, "byteOffset"))
      c.fail(childPointer(p, "byteOffset"), "byteOffset without a bufferView");
    if (info.bufferView >= 0) {
      const BufferViewData& view = data.views[size_t(info.bufferView)];
      if (info.byteOffset % uint64_t(cs) != 0)
        c.fail(childPointer(p, "byteOffset"), "is not a multiple of the component size " + std::to_string(cs));
      if ((view.byteOffset + info.byteOffset) % uint64_t(cs) != 0)
        c.fail(p, "data start (bufferView offset + byteOffset) is not aligned to the component size " +
                      std::to_string(cs));
      const uint64_t stride = view.byteStride ? view.byteStride : info.elementSize;
      if (view.byteStride && view.byteStride < info.elementSize)
        c.fail(p, "bufferView " + std::to_string(info.bufferView) + " byteStride " + std::to_string(view.byteStride) +
                      " is smaller than the element size " + std::to_string(info.elementSize));
      const uint64_t viewLength = view.byteLength;
      const uint64_t needed = info.byteOffset + stride * (info.count - 1) + info.lastElementSize;
      if (needed > viewLength)
        c.fail(p, "reads " + std::to_string(needed - viewLength) + " bytes past the end of bufferView " +
                      std::to_string(info.bufferView));
    }
    if (const Json* s = findMember(a, "sparse")) {
      const std::string sp = childPointer(p, "sparse");
      requireObject(c, *s, sp);
      info.sparse = true;
      const uint64_t sparseCount = readUnsigned(c, *s, sp, "count", 0, true);
      if (sparseCount == 0 || sparseCount > info.count)
        c.fail(childPointer(sp, "count"), "must be in 1.." + std::to_string(info.count));
      const Json* idx = findMember(*s, "indices");
      const Json* val = findMember(*s, "values");
      if (!idx || !val) c.fail(sp, "sparse needs 'indices' and 'values'");
      const std::string ip = childPointer(sp, "indices"), vp = childPointer(sp, "values");
      requireObject(c, *idx, ip);
      requireObject(c, *val, vp);
      const int ibv = readIndex(c, *idx, ip, "bufferView", data.views.size(), "bufferView", true);
      const int ict = readEnum(c, *idx, ip, "componentType", 0, {5121, 5123, 5125}, true);
      const uint64_t ioff = readUnsigned(c, *idx, ip, "byteOffset", 0);
      const int vbv = readIndex(c, *val, vp, "bufferView", data.views.size(), "bufferView", true);
      const uint64_t voff = readUnsigned(c, *val, vp, "byteOffset", 0);
      if (ioff + sparseCount * uint64_t(componentSize(ict)) > data.views[size_t(ibv)].bytes.size() &&
          data.views[size_t(ibv)].hasData)
        c.fail(ip, "sparse indices run past the end of bufferView " + std::to_string(ibv));
      if (voff + sparseCount * info.elementSize > data.views[size_t(vbv)].bytes.size() &&
          data.views[size_t(vbv)].hasData)
        c.fail(vp, "sparse values run past the end of bufferView " + std::to_string(vbv));
      if (!data.views[size_t(ibv)].hasData || !data.views[size_t(vbv)].hasData) {
        info.invalid = "sparse data is in a buffer that has no data (no uri)";
        infos_.push_back(info);
        continue;
      }
      // Indices must be strictly increasing and inside the accessor.
      const uint8_t* ib = data.views[size_t(ibv)].bytes.data() + ioff;
      int64_t previous = -1;
      for (uint64_t k = 0; k < sparseCount; ++k) {
        const uint32_t v = decodeIndex(ib + k * uint64_t(componentSize(ict)), ict);
        if (v >= info.count)
          c.fail(ip, "sparse index " + std::to_string(v) + " is not below the accessor count " +
                         std::to_string(info.count));
        if (int64_t(v) <= previous) c.fail(ip, "sparse indices are not strictly increasing");
        previous = v;
      }
    }
    infos_.push_back(info);
    // NaN and infinity are never valid glTF floats; check every float
    // accessor, used or not, so no pass ever meets one.
    if (info.componentType == 5126 && info.bufferView >= 0 && data.views[size_t(info.bufferView)].hasData) {
      const BufferViewData& view = data.views[size_t(info.bufferView)];
      const size_t stride = view.byteStride ? view.byteStride : info.elementSize;
      const uint8_t* base = view.bytes.data() + info.byteOffset;
      for (size_t e = 0; e < info.count; ++e)
        for (int k = 0; k < info.components; ++k) {
          float f;
          std::memcpy(&f, base + e * stride + size_t(k) * 4, 4);
          if (!std::isfinite(f)) c.fail(p, "element " + std::to_string(e) + " holds a NaN or infinite value");
        }
    }
  }
}

void Accessors::readRaw(int index, const std::function<void(size_t, const uint8_t*)>& element) const {
  const AccessorInfo& info = infos_[size_t(index)];
  if (!info.invalid.empty()) c_.fail(pointer(index), info.invalid);
  if (info.bufferView >= 0) {
    const BufferViewData& view = viewWithData(index, info);
    const size_t stride = view.byteStride ? view.byteStride : info.elementSize;
    const uint8_t* base = view.bytes.data() + info.byteOffset;
    for (size_t i = 0; i < info.count; ++i) element(i, base + i * stride);
  }
  // With no bufferView the values are zeros: callers start from zero-filled output.
}

const BufferViewData& Accessors::viewWithData(int index, const AccessorInfo& info) const {
  const BufferViewData& view = data_.views[size_t(info.bufferView)];
  if (!view.hasData)
    c_.fail(pointer(index),
            "reads bufferView " + std::to_string(info.bufferView) + ", whose buffer has no data (no uri)");
  return view;
}

void Accessors::forEachSparseValue(int index, const std::function<void(uint32_t, const uint8_t*)>& visit) const {
  const AccessorInfo& info = infos_[size_t(index)];
  if (!info.sparse) return;
  // Ranges, strictly increasing indices and index < count were checked when the document was opened.
  const Json& s = readArray(c_, doc_, "", "accessors")[size_t(index)]["sparse"];
  const uint64_t count = s["count"].get<uint64_t>();
  const int ict = s["indices"]["componentType"].get<int>();
  const uint8_t* ib = data_.views[s["indices"]["bufferView"].get<size_t>()].bytes.data() +
                      readUnsigned(c_, s["indices"], "", "byteOffset", 0);
  const uint8_t* vb = data_.views[s["values"]["bufferView"].get<size_t>()].bytes.data() +
                      readUnsigned(c_, s["values"], "", "byteOffset", 0);
  for (uint64_t k = 0; k < count; ++k)
    visit(decodeIndex(ib + k * uint64_t(componentSize(ict)), ict), vb + k * info.elementSize);
}

std::vector<float> Accessors::readFloats(int index) const {
  const AccessorInfo& info = infos_[size_t(index)];
  if (!info.invalid.empty()) c_.fail(pointer(index), info.invalid);
  const int cs = componentSize(info.componentType);
  const int rows = matrixRows(info.type);
  const size_t n = size_t(info.components);
  std::vector<float> out;
  if (info.componentType == 5126 && !info.sparse && info.bufferView >= 0 && !rows) {
    // Plain floats: copy straight out of the view, without zero-filling first.
    const BufferViewData& view = viewWithData(index, info);
    const size_t stride = view.byteStride ? view.byteStride : info.elementSize;
    const uint8_t* base = view.bytes.data() + info.byteOffset;
    reserveOnHugePages(out, size_t(info.count) * n);
    if (stride == info.elementSize) {
      // Offsets are validated to be multiples of 4 and buffers start aligned,
      // so the view can be read as floats directly: one copy, no zero-fill.
      const float* first = reinterpret_cast<const float*>(base);
      out.insert(out.end(), first, first + size_t(info.count) * n);
    } else {
      for (size_t e = 0; e < info.count; ++e)
        for (size_t k = 0; k < n; ++k) {
          float f;
          std::memcpy(&f, base + e * stride + k * 4, 4);
          out.push_back(f);
        }
    }
    return out;  // finiteness was checked for every float accessor when the document was opened
  }
  out.assign(size_t(info.count) * n, 0.0f);
  auto decodeElement = [&](float* dst, const uint8_t* src) {
    if (rows && cs < 4) {
      const size_t column = (size_t(rows * cs) + 3u) & ~size_t(3);
      for (int col = 0; col < rows; ++col)
        for (int r = 0; r < rows; ++r)
          dst[col * rows + r] =
              decodeComponent(src + size_t(col) * column + size_t(r * cs), info.componentType, info.normalized);
    } else {
      for (size_t k = 0; k < n; ++k)
        dst[k] = decodeComponent(src + k * size_t(cs), info.componentType, info.normalized);
    }
  };
  readRaw(index, [&](size_t i, const uint8_t* src) { decodeElement(out.data() + i * n, src); });
  forEachSparseValue(
      index, [&](uint32_t target, const uint8_t* value) { decodeElement(out.data() + size_t(target) * n, value); });
  if (info.componentType == 5126)
    for (size_t i = 0; i < out.size(); ++i)
      if (!std::isfinite(out[i]))
        c_.fail(pointer(index), "element " + std::to_string(i / n) + " holds a NaN or infinite value");
  return out;
}

std::vector<uint32_t> Accessors::readIndices(int index) const {
  const AccessorInfo& info = infos_[size_t(index)];
  if (info.type != "SCALAR" || (info.componentType != 5121 && info.componentType != 5123 && info.componentType != 5125))
    c_.fail(pointer(index), "indices must be SCALAR unsigned byte, short or int");
  std::vector<uint32_t> out;
  reserveOnHugePages(out, size_t(info.count));
  out.resize(size_t(info.count));
  readRaw(index, [&](size_t i, const uint8_t* src) { out[i] = decodeIndex(src, info.componentType); });
  // Substituted in 32-bit integers: indices above 2^24 must not round through float.
  forEachSparseValue(
      index, [&](uint32_t target, const uint8_t* value) { out[target] = decodeIndex(value, info.componentType); });
  return out;
}

Attribute Accessors::readAttribute(int index, const std::string& semantic) const {
  const AccessorInfo& info = infos_[size_t(index)];
  Attribute a;
  a.semantic = semantic;
  a.components = info.components;
  a.sourceType = toComponentType(info.componentType);
  a.sourceNormalized = info.normalized;
  a.data = readFloats(index);
  return a;
}

}  // namespace toonbake
