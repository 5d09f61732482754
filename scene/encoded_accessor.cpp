#include "scene/encoded_accessor.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "scene/error.h"
#include "scene/fnv1a.h"

namespace toonbake {

const char* accessorTypeName(int components) {
  switch (components) {
    case 1: return "SCALAR";
    case 2: return "VEC2";
    case 3: return "VEC3";
    case 4: return "VEC4";
    case 9: return "MAT3";
    case 16: return "MAT4";
    default: return nullptr;
  }
}

namespace {

size_t align4(size_t n) { return (n + 3) & ~size_t(3); }

bool startsWith(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

// Only a lookup key: collisions are settled by comparing the bytes.
uint64_t contentHash(std::span<const uint8_t> bytes, const std::string& description) {
  return fnv1a64(description.data(), description.size(), fnv1a64Words(bytes.data(), bytes.size()));
}

// Makes `e` a shared vertex stream: its hash, and meshopt's attribute codec
// where the codec takes its elements (4..256 bytes, a multiple of 4).
void shareVertexStream(EncodedAccessor& e) {
  e.shared = true;
  e.hash = contentHash(e.bytes, e.accessor.dump() + fmt::format("/{}/{}", e.target, e.byteStride));
  const size_t count = e.accessor["count"].get<size_t>();
  const size_t stride = e.byteStride != 0 ? e.byteStride : e.bytes.size() / count;
  if (e.target == kArrayBuffer && stride % 4 == 0 && stride <= 256) e.codec = {"ATTRIBUTES", count, stride};
}

size_t align16(size_t n) { return (n + 15) & ~size_t(15); }

struct IntegerRange {
  double lo, hi;  // representable values
  size_t bytes;
};

IntegerRange integerRange(ComponentType t) {
  switch (t) {
    case ComponentType::Byte: return {-127, 127, 1};  // -128 is not used: normalized -1 is -127
    case ComponentType::UnsignedByte: return {0, 255, 1};
    case ComponentType::Short: return {-32767, 32767, 2};
    case ComponentType::UnsignedShort: return {0, 65535, 2};
    default: return {0, 0, 0};
  }
}

// Whether core glTF already allows this encoding for the semantic, so only
// other combinations need KHR_mesh_quantization (application-specific
// "_" semantics have no type rules at all).
bool coreAllowsEncoding(const std::string& semantic, ComponentType t, bool normalized) {
  if (semantic.rfind('_', 0) == 0) return true;
  const bool unsignedNormalized = normalized && (t == ComponentType::UnsignedByte || t == ComponentType::UnsignedShort);
  if (startsWith(semantic, "TEXCOORD_") || startsWith(semantic, "COLOR_") || startsWith(semantic, "WEIGHTS_"))
    return unsignedNormalized;
  return false;
}

// std::clamp(std::round(v), lo, hi) for integer lo and hi, inline: std::round
// is a libm call on baseline x86-64, and this loop runs for every component
// of every vertex (3 % of a bake's time). Clamped to [lo - 1, hi + 1] first,
// which changes no result and keeps the truncating conversion defined; the
// difference from the truncated value is exact, so halves round away from
// zero as std::round does. (-0.5 < v < 0 gives +0 where std::round gives -0:
// the same integer.)
double roundClamped(double v, double lo, double hi) {
  const double x = std::clamp(v, lo - 1, hi + 1);
  const double t = double(int64_t(x));
  const double f = x - t;
  return std::clamp(f >= 0.5 ? t + 1 : f <= -0.5 ? t - 1 : t, lo, hi);
}

// min and max, per component, as JSON numbers of type Out.
template <class Out, class T>
void putBounds(Json& accessor, const std::vector<T>& lo, const std::vector<T>& hi) {
  Json max = Json::array(), min = Json::array();
  for (size_t c = 0; c < lo.size(); ++c) {
    max.push_back(Out(hi[c]));
    min.push_back(Out(lo[c]));
  }
  accessor["max"] = std::move(max);
  accessor["min"] = std::move(min);
}

bool allZero(const std::vector<float>& data) {
  return std::all_of(data.begin(), data.end(), [](float v) { return v == 0.0f; });
}

}  // namespace

bool encodesSharedStream(const Attribute& a) {
  if (startsWith(a.semantic, "JOINTS_")) return false;
  return a.encoding != ComponentType::Float || !allZero(a.data);
}

EncodedAccessor encodeFloatAccessor(const std::vector<float>& data, int components, int target, bool bounds,
                                    const std::string& pointer) {
  const char* type = accessorTypeName(components);
  if (!type) throw AssetError("", pointer, fmt::format("no accessor type has {} components", components));
  const size_t comps = size_t(components);
  if (data.size() % comps != 0)
    throw AssetError("", pointer, fmt::format("{} values are not a multiple of {} components", data.size(), comps));
  const size_t count = data.size() / comps;
  if (count == 0) throw AssetError("", pointer, "accessor has no elements");

  EncodedAccessor e;
  e.target = target;
  Json& accessor = e.accessor;
  accessor["componentType"] = int(ComponentType::Float);
  accessor["count"] = count;
  accessor["type"] = type;
  if (bounds) {
    std::vector<float> lo(data.begin(), data.begin() + std::ptrdiff_t(comps)), hi = lo;
    for (size_t i = 1; i < count; ++i) {
      for (size_t c = 0; c < comps; ++c) {
        const float v = data[i * comps + c];
        lo[c] = std::min(lo[c], v);
        hi[c] = std::max(hi[c], v);
      }
    }
    putBounds<double>(accessor, lo, hi);
  }
  // glTF defines an accessor without a bufferView as all zeros: write zero
  // data that way (common for morph-target deltas), which also keeps the
  // meaning of sources that relied on it.
  if (allZero(data)) return e;
  e.bytes = std::span(reinterpret_cast<const uint8_t*>(data.data()), data.size() * sizeof(float));
  if (target == kArrayBuffer) shareVertexStream(e);
  return e;
}

ComponentType jointsComponentType(const Attribute& a, const std::string& pointer) {
  float maxValue = 0;
  for (float v : a.data) {
    const float r = std::round(v);
    if (!(r >= 0 && r <= 65535)) throw AssetError("", pointer, fmt::format("joint index {} out of range", v));
    maxValue = std::max(maxValue, r);
  }
  return maxValue < 256 ? ComponentType::UnsignedByte : ComponentType::UnsignedShort;
}

EncodedAccessor encodeJoints(const Attribute& a, ByteArena& arena, const std::string& pointer) {
  const char* type = accessorTypeName(a.components);
  if (!type || a.components > 4) throw AssetError("", pointer, fmt::format("JOINTS with {} components", a.components));
  const size_t comps = size_t(a.components);
  const size_t count = a.count();
  if (count == 0 || a.data.size() % comps != 0) throw AssetError("", pointer, "accessor has no elements");
  const ComponentType componentType = jointsComponentType(a, pointer);
  const size_t componentSize = componentType == ComponentType::UnsignedByte ? 1 : 2;
  const size_t elementSize = comps * componentSize;
  // Vertex attribute elements must start on 4-byte boundaries.
  const size_t stride = align4(elementSize);

  const std::span<uint8_t> bytes = arena.allocate(count * stride);  // zeroed: the padding stays 0
  for (size_t i = 0; i < count; ++i) {
    for (size_t c = 0; c < comps; ++c) {
      const auto v = uint16_t(std::round(a.data[i * comps + c]));
      uint8_t* out = &bytes[i * stride + c * componentSize];
      if (componentSize == 1) {
        *out = uint8_t(v);
      } else {
        std::memcpy(out, &v, 2);
      }
    }
  }
  // The last element keeps its padding: glTF would allow the view to end at
  // the last element, but three.js r187's GLTFLoader reads a strided view as
  // count x byteStride bytes and throws on a shorter one (docs/readers.md).

  EncodedAccessor e;
  e.bytes = bytes;
  e.target = kArrayBuffer;
  e.byteStride = stride != elementSize ? stride : 0;
  e.accessor["componentType"] = int(componentType);
  e.accessor["count"] = count;
  e.accessor["type"] = type;
  return e;
}

EncodedAccessor encodeIntegerAttribute(const Attribute& a, ByteArena& arena, const std::string& pointer) {
  const char* type = accessorTypeName(a.components);
  const IntegerRange range = integerRange(a.encoding);
  if (!type || a.components > 4 || range.bytes == 0)
    throw AssetError("", pointer,
                     fmt::format("no integer encoding of {} components as type {}", a.components, int(a.encoding)));
  const size_t comps = size_t(a.components);
  const size_t count = a.count();
  if (count == 0 || a.data.size() % comps != 0) throw AssetError("", pointer, "accessor has no elements");
  const size_t elementSize = comps * range.bytes;
  const size_t stride = align4(elementSize);  // vertex attribute elements start on 4-byte boundaries
  const double scale = a.encodingNormalized ? range.hi : 1.0;

  const std::span<uint8_t> bytes = arena.allocate(count * stride);  // zeroed: the padding stays 0
  std::vector<double> lo(comps, HUGE_VAL), hi(comps, -HUGE_VAL);
  // One loop per stored type, the bounds tracked only where they are
  // written (POSITION): the per-component branches were most of the
  // writer's time on a quantized bake.
  const bool bounds = a.semantic == "POSITION";
  auto store = [&]<class Stored>(Stored) {
    for (size_t i = 0; i < count; ++i)
      for (size_t c = 0; c < comps; ++c) {
        const double q = roundClamped(double(a.data[i * comps + c]) * scale, range.lo, range.hi);
        if (bounds) lo[c] = std::min(lo[c], q), hi[c] = std::max(hi[c], q);
        const Stored v = Stored(q);  // (no signed cast of 128..255: unsigned types hold them)
        std::memcpy(&bytes[i * stride + c * sizeof(Stored)], &v, sizeof(Stored));
      }
  };
  if (range.bytes == 1) {
    if (range.lo == 0) store(uint8_t{});
    else store(int8_t{});
  } else {
    if (range.lo == 0) store(uint16_t{});
    else store(int16_t{});
  }
  // count x stride bytes, the last element padded too (see encodeJoints).

  EncodedAccessor e;
  e.bytes = bytes;
  e.target = kArrayBuffer;
  e.byteStride = stride != elementSize ? stride : 0;
  Json& accessor = e.accessor;
  accessor["componentType"] = int(a.encoding);
  if (a.encodingNormalized) accessor["normalized"] = true;
  accessor["count"] = count;
  accessor["type"] = type;
  if (a.semantic == "POSITION") {
    // Bounds in the stored integers (glTF: min/max are in the component type, also when normalized).
    putBounds<int64_t>(accessor, lo, hi);
  }
  e.needsQuantization = !coreAllowsEncoding(a.semantic, a.encoding, a.encodingNormalized);
  shareVertexStream(e);
  return e;
}

EncodedAccessor encodeVertexAttribute(const Attribute& a, ByteArena& arena, const std::string& pointer) {
  if (startsWith(a.semantic, "JOINTS_")) return encodeJoints(a, arena, pointer);
  if (a.encoding != ComponentType::Float) return encodeIntegerAttribute(a, arena, pointer);
  return encodeFloatAccessor(a.data, a.components, kArrayBuffer, a.semantic == "POSITION", pointer);
}

size_t encodedArenaBytes(const Attribute& a) {
  const size_t count = a.count();
  if (startsWith(a.semantic, "JOINTS_")) return align16(count * align4(size_t(a.components) * 2));
  const size_t bytes = integerRange(a.encoding).bytes;
  return a.encoding == ComponentType::Float ? 0 : align16(count * align4(size_t(a.components) * bytes));
}

size_t encodedArenaBytes(const std::vector<uint32_t>& indices) { return align16(indices.size() * 2); }

EncodedAccessor encodeIndices(const std::vector<uint32_t>& indices, bool triangles, ByteArena& arena,
                              const std::string& pointer) {
  if (indices.empty()) throw AssetError("", pointer, "primitive has an empty index list");
  const uint32_t maxIndex = *std::max_element(indices.begin(), indices.end());
  EncodedAccessor e;
  e.target = kElementArrayBuffer;
  const bool shorts = maxIndex < 65535;  // 65535 is the primitive restart value
  if (shorts) {
    const std::span<uint8_t> bytes = arena.allocate(indices.size() * 2);
    for (size_t i = 0; i < indices.size(); ++i) {
      const auto v = uint16_t(indices[i]);
      std::memcpy(&bytes[2 * i], &v, 2);
    }
    e.bytes = bytes;
    e.accessor["componentType"] = int(ComponentType::UnsignedShort);
  } else {
    e.bytes = std::span(reinterpret_cast<const uint8_t*>(indices.data()), indices.size() * 4);
    e.accessor["componentType"] = int(ComponentType::UnsignedInt);
  }
  e.accessor["count"] = indices.size();
  e.accessor["type"] = "SCALAR";
  e.codec = {triangles && indices.size() % 3 == 0 ? "TRIANGLES" : "INDICES", indices.size(),
             shorts ? size_t(2) : size_t(4)};
  return e;
}

}  // namespace toonbake
