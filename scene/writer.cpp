#include "scene/writer.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <set>

#include <unistd.h>

#include <fmt/format.h>
#include <meshoptimizer.h>

#include "scene/atomic_file.h"
#include "scene/draco_encode.h"
#include "scene/error.h"
#include "scene/huge_pages.h"
#include "scene/image_type.h"
#include "scene/fnv1a.h"
#include "scene/sha256.h"
#include "scene/version.h"

namespace toonbake {

namespace fs = std::filesystem;

namespace {

static_assert(std::endian::native == std::endian::little, "binary data is stored with memcpy");

constexpr int kArrayBuffer = 34962;
constexpr int kElementArrayBuffer = 34963;
constexpr uint32_t kGlbMagic = 0x46546C67;      // "glTF"
constexpr uint32_t kGlbChunkJson = 0x4E4F534A;  // "JSON"
constexpr uint32_t kGlbChunkBin = 0x004E4942;   // "BIN\0"

size_t align4(size_t n) { return (n + 3) & ~size_t(3); }

// A float as the shortest decimal that reads back as the same float, so 0.8f
// is written as 0.8, not 0.800000011920929. Used for factors and parameters;
// accessor min/max use the exact value instead (validators compare them with
// the stored floats).
Json shortFloat(float f) {
  if (!std::isfinite(f)) return Json(double(f));
  char text[64];
  const auto end = fmt::format_to_n(text, sizeof(text), "{}", f).out;
  double d = 0;
  std::from_chars(text, end, d);
  return Json(d);
}

template <size_t N>
Json shortFloats(const std::array<float, N>& values) {
  Json a = Json::array();
  for (float v : values) a.push_back(shortFloat(v));
  return a;
}

Json shortFloats(const std::vector<float>& values) {
  Json a = Json::array();
  for (float v : values) a.push_back(shortFloat(v));
  return a;
}

template <size_t N>
Json doubles(const std::array<double, N>& values) {
  Json a = Json::array();
  for (double v : values) a.push_back(v);
  return a;
}

const char* accessorType(int components) {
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

bool startsWith(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

// Writes extensions (only a non-empty object) and extras (when present).
void putExtensionsAndExtras(Json& object, const Json& extensions, const Json& extras) {
  if (extensions.is_object() && !extensions.empty()) object["extensions"] = extensions;
  if (!extras.is_null()) object["extras"] = extras;
}

Json extensionsCopy(const Json& verbatim) { return verbatim.is_object() ? verbatim : Json::object(); }

// parent[key] as an object, replacing a non-object value.
Json& objectMember(Json& parent, const char* key) {
  Json& member = parent[key];
  if (!member.is_object()) member = Json::object();
  return member;
}

// RFC 3986: everything outside the unreserved set becomes %XX (UTF-8 bytes).
std::string percentEncode(const std::string& s) {
  std::string out;
  for (unsigned char c : s) {
    const bool unreserved = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' ||
                            c == '.' || c == '_' || c == '~';
    if (unreserved) {
      out += char(c);
    } else {
      out += fmt::format("%{:02X}", c);
    }
  }
  return out;
}

// Every key of every "extensions" object in the tree, extras excluded.
void collectExtensionNames(const Json& j, std::set<std::string>& names) {
  if (j.is_object()) {
    for (const auto& [key, value] : j.items()) {
      if (key == "extras") continue;
      if (key == "extensions" && value.is_object())
        for (const auto& [name, unused] : value.items()) names.insert(name);
      collectExtensionNames(value, names);
    }
  } else if (j.is_array()) {
    for (const Json& element : j) collectExtensionNames(element, names);
  }
}

class DocumentBuilder {
 public:
  DocumentBuilder(const Scene& scene, const WriteOptions& options) : scene_(scene), options_(options) {}

  // Builds the JSON document; binary data accumulates in bin().
  Json build();
  std::vector<uint8_t>& bin() { return bin_; }
  bool dracoWritten() const { return dracoWritten_; }
  size_t fallbackBytes() const { return fallbackBytes_; }

 private:
  // Appends a 4-byte aligned bufferView. target 0: none.
  int addView(const void* data, size_t size, int target, size_t byteStride = 0);
  int addAccessor(Json accessor);

  int writeFloatAccessor(const Attribute& a, int target, bool bounds, const std::string& pointer);
  int writeFloatAccessor(const std::vector<float>& data, int components, int target, bool bounds,
                         const std::string& pointer);
  int writeJoints(const Attribute& a, const std::string& pointer);
  int writeIndices(const std::vector<uint32_t>& indices, bool triangles, const std::string& pointer);
  // EXT_meshopt_compression: every view recorded in codecs_ is encoded into
  // a new binary chunk; the views then decode into the fallback buffer.
  void compressViews();
  // Vertex views of one element size become one view, each accessor at its
  // own byteOffset; `images` gets the new view indices.
  void packViews(Json& images);
  int writeVertexAttribute(const Attribute& a, const std::string& pointer);
  int writeEncodedAttribute(const Attribute& a, const std::string& pointer);
  // An accessor over `bytes` in a new view, or the existing one with the same
  // bytes and description (streams shared by LOD levels, duplicated meshes).
  int addSharedAccessor(const std::vector<uint8_t>& bytes, Json accessor, int target, size_t byteStride);

  Json buildPrimitive(const Primitive& p, const std::string& pointer);
  std::optional<Json> buildDracoPrimitive(const Primitive& p, const std::string& pointer);
  Json buildMaterial(const Material& m);
  Json buildNode(const Node& n, const std::string& pointer);
  Json buildAnimation(const Animation& a, const std::string& pointer);

  const Scene& scene_;
  const WriteOptions& options_;
  std::vector<uint8_t> bin_;
  Json bufferViews_ = Json::array();
  Json accessors_ = Json::array();
  std::map<std::vector<float>, int> animationInputs_;  // shared key-time accessors
  std::multimap<uint64_t, int> sharedAccessors_;       // content hash -> accessor
  bool quantizedWritten_ = false;                      // a stream KHR_mesh_quantization allows
  struct ViewCodec {
    const char* mode = nullptr;  // "ATTRIBUTES", "TRIANGLES", "INDICES"; nullptr: stored as is
    size_t count = 0, stride = 0;
  };
  std::vector<ViewCodec> codecs_;  // per bufferView
  size_t fallbackBytes_ = 0;       // length of the fallback buffer the compressed views decode into
  bool dracoWritten_ = false;
};

int DocumentBuilder::addView(const void* data, size_t size, int target, size_t byteStride) {
  bin_.resize(align4(bin_.size()), 0);
  const size_t offset = bin_.size();
  const auto* bytes = static_cast<const uint8_t*>(data);
  bin_.insert(bin_.end(), bytes, bytes + size);
  Json view;
  view["buffer"] = 0;
  if (offset != 0) view["byteOffset"] = offset;
  view["byteLength"] = size;
  if (byteStride != 0) view["byteStride"] = byteStride;
  if (target != 0) view["target"] = target;
  bufferViews_.push_back(std::move(view));
  codecs_.emplace_back();
  return int(bufferViews_.size() - 1);
}

int DocumentBuilder::addAccessor(Json accessor) {
  accessors_.push_back(std::move(accessor));
  return int(accessors_.size() - 1);
}

int DocumentBuilder::writeFloatAccessor(const std::vector<float>& data, int components, int target, bool bounds,
                                        const std::string& pointer) {
  const char* type = accessorType(components);
  if (!type) throw AssetError("", pointer, fmt::format("no accessor type has {} components", components));
  const size_t comps = size_t(components);
  if (data.size() % comps != 0)
    throw AssetError("", pointer, fmt::format("{} values are not a multiple of {} components", data.size(), comps));
  const size_t count = data.size() / comps;
  if (count == 0) throw AssetError("", pointer, "accessor has no elements");

  Json accessor;
  // glTF defines an accessor without a bufferView as all zeros: write zero
  // data that way (common for morph-target deltas), which also keeps the
  // meaning of sources that relied on it.
  const bool allZero = std::all_of(data.begin(), data.end(), [](float v) { return v == 0.0f; });
  const bool shared = target == kArrayBuffer && !allZero;
  if (!allZero && !shared) accessor["bufferView"] = addView(data.data(), data.size() * sizeof(float), target);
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
    Json max = Json::array(), min = Json::array();
    for (size_t c = 0; c < comps; ++c) {
      max.push_back(double(hi[c]));
      min.push_back(double(lo[c]));
    }
    accessor["max"] = std::move(max);
    accessor["min"] = std::move(min);
  }
  if (shared) {
    const auto* bytes = reinterpret_cast<const uint8_t*>(data.data());
    return addSharedAccessor(std::vector<uint8_t>(bytes, bytes + data.size() * sizeof(float)), std::move(accessor),
                             target, 0);
  }
  return addAccessor(std::move(accessor));
}

int DocumentBuilder::writeFloatAccessor(const Attribute& a, int target, bool bounds, const std::string& pointer) {
  return writeFloatAccessor(a.data, a.components, target, bounds, pointer);
}

// JOINTS_n: UNSIGNED_BYTE when every value fits, else UNSIGNED_SHORT.
ComponentType jointsComponentType(const Attribute& a, const std::string& pointer) {
  float maxValue = 0;
  for (float v : a.data) {
    const float r = std::round(v);
    if (!(r >= 0 && r <= 65535)) throw AssetError("", pointer, fmt::format("joint index {} out of range", v));
    maxValue = std::max(maxValue, r);
  }
  return maxValue < 256 ? ComponentType::UnsignedByte : ComponentType::UnsignedShort;
}

int DocumentBuilder::writeJoints(const Attribute& a, const std::string& pointer) {
  const char* type = accessorType(a.components);
  if (!type || a.components > 4) throw AssetError("", pointer, fmt::format("JOINTS with {} components", a.components));
  const size_t comps = size_t(a.components);
  const size_t count = a.count();
  if (count == 0 || a.data.size() % comps != 0) throw AssetError("", pointer, "accessor has no elements");
  const ComponentType componentType = jointsComponentType(a, pointer);
  const size_t componentSize = componentType == ComponentType::UnsignedByte ? 1 : 2;
  const size_t elementSize = comps * componentSize;
  // Vertex attribute elements must start on 4-byte boundaries.
  const size_t stride = align4(elementSize);

  std::vector<uint8_t> bytes(count * stride, 0);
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

  Json accessor;
  accessor["bufferView"] = addView(bytes.data(), bytes.size(), kArrayBuffer, stride != elementSize ? stride : 0);
  accessor["componentType"] = int(componentType);
  accessor["count"] = count;
  accessor["type"] = type;
  return addAccessor(std::move(accessor));
}

int DocumentBuilder::writeIndices(const std::vector<uint32_t>& indices, bool triangles, const std::string& pointer) {
  if (indices.empty()) throw AssetError("", pointer, "primitive has an empty index list");
  const uint32_t maxIndex = *std::max_element(indices.begin(), indices.end());
  Json accessor;
  if (maxIndex < 65535) {  // 65535 is the primitive restart value
    std::vector<uint16_t> shorts(indices.begin(), indices.end());
    accessor["bufferView"] = addView(shorts.data(), shorts.size() * 2, kElementArrayBuffer);
    accessor["componentType"] = int(ComponentType::UnsignedShort);
  } else {
    accessor["bufferView"] = addView(indices.data(), indices.size() * 4, kElementArrayBuffer);
    accessor["componentType"] = int(ComponentType::UnsignedInt);
  }
  accessor["count"] = indices.size();
  accessor["type"] = "SCALAR";
  const size_t view = accessor["bufferView"].get<size_t>();
  codecs_[view] = {triangles && indices.size() % 3 == 0 ? "TRIANGLES" : "INDICES", indices.size(),
                   maxIndex < 65535 ? size_t(2) : size_t(4)};
  return addAccessor(std::move(accessor));
}

int DocumentBuilder::writeVertexAttribute(const Attribute& a, const std::string& pointer) {
  if (startsWith(a.semantic, "JOINTS_")) return writeJoints(a, pointer);
  if (a.encoding != ComponentType::Float) return writeEncodedAttribute(a, pointer);
  return writeFloatAccessor(a, kArrayBuffer, a.semantic == "POSITION", pointer);
}

// FNV-1a's step over 8-byte words, then the description byte by byte: a
// byte-wise hash of every stream was 15 % of the writer's time. Only a lookup
// key: collisions are settled by comparing the bytes.
uint64_t contentHash(const std::vector<uint8_t>& bytes, const std::string& description) {
  uint64_t h = kFnv1aOffset;
  size_t i = 0;
  for (; i + 8 <= bytes.size(); i += 8) {
    uint64_t word;
    std::memcpy(&word, bytes.data() + i, 8);
    h = (h ^ word) * 0x100000001b3ull;
  }
  h = fnv1a64(bytes.data() + i, bytes.size() - i, h);
  return fnv1a64(description.data(), description.size(), h);
}

int DocumentBuilder::addSharedAccessor(const std::vector<uint8_t>& bytes, Json accessor, int target,
                                       size_t byteStride) {
  const std::string description = accessor.dump() + fmt::format("/{}/{}", target, byteStride);
  const uint64_t hash = contentHash(bytes, description);
  for (auto [it, end] = sharedAccessors_.equal_range(hash); it != end; ++it) {
    const Json& existing = accessors_[size_t(it->second)];
    const Json& view = bufferViews_[existing["bufferView"].get<size_t>()];
    const size_t offset = view.value("byteOffset", size_t(0));
    Json candidate = existing;
    candidate.erase("bufferView");
    if (candidate == accessor && view["byteLength"].get<size_t>() == bytes.size() &&
        view.value("byteStride", size_t(0)) == byteStride &&
        std::equal(bytes.begin(), bytes.end(), bin_.begin() + std::ptrdiff_t(offset)))
      return it->second;
  }
  Json withView;
  withView["bufferView"] = addView(bytes.data(), bytes.size(), target, byteStride);
  const size_t count = accessor["count"].get<size_t>();
  const size_t stride = byteStride != 0 ? byteStride : bytes.size() / count;
  // meshopt's attribute codec takes elements of 4..256 bytes, a multiple of 4.
  if (target == kArrayBuffer && stride % 4 == 0 && stride <= 256)
    codecs_.back() = {"ATTRIBUTES", count, stride};
  for (auto& [key, value] : accessor.items()) withView[key] = std::move(value);
  const int index = addAccessor(std::move(withView));
  sharedAccessors_.emplace(hash, index);
  return index;
}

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
  const bool unsignedNormalized =
      normalized && (t == ComponentType::UnsignedByte || t == ComponentType::UnsignedShort);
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

int DocumentBuilder::writeEncodedAttribute(const Attribute& a, const std::string& pointer) {
  const char* type = accessorType(a.components);
  const IntegerRange range = integerRange(a.encoding);
  if (!type || a.components > 4 || range.bytes == 0)
    throw AssetError("", pointer, fmt::format("no integer encoding of {} components as type {}", a.components,
                                              int(a.encoding)));
  const size_t comps = size_t(a.components);
  const size_t count = a.count();
  if (count == 0 || a.data.size() % comps != 0) throw AssetError("", pointer, "accessor has no elements");
  const size_t elementSize = comps * range.bytes;
  const size_t stride = align4(elementSize);  // vertex attribute elements start on 4-byte boundaries
  const double scale = a.encodingNormalized ? range.hi : 1.0;

  std::vector<uint8_t> bytes(count * stride, 0);
  std::vector<double> lo(comps, HUGE_VAL), hi(comps, -HUGE_VAL);
  for (size_t i = 0; i < count; ++i) {
    for (size_t c = 0; c < comps; ++c) {
      const double q = roundClamped(double(a.data[i * comps + c]) * scale, range.lo, range.hi);
      lo[c] = std::min(lo[c], q);
      hi[c] = std::max(hi[c], q);
      uint8_t* out = &bytes[i * stride + c * range.bytes];
      if (range.bytes == 1) {
        *out = range.lo == 0 ? uint8_t(q) : uint8_t(int8_t(q));  // (no signed cast of 128..255)
      } else {
        const uint16_t v = range.lo == 0 ? uint16_t(q) : uint16_t(int16_t(q));
        std::memcpy(out, &v, 2);
      }
    }
  }
  // count x stride bytes, the last element padded too (see above).

  Json accessor;
  accessor["componentType"] = int(a.encoding);
  if (a.encodingNormalized) accessor["normalized"] = true;
  accessor["count"] = count;
  accessor["type"] = type;
  if (a.semantic == "POSITION") {
    // Bounds in the stored integers (glTF: min/max are in the component type, also when normalized).
    Json max = Json::array(), min = Json::array();
    for (size_t c = 0; c < comps; ++c) {
      max.push_back(int64_t(hi[c]));
      min.push_back(int64_t(lo[c]));
    }
    accessor["max"] = std::move(max);
    accessor["min"] = std::move(min);
  }
  if (!coreAllowsEncoding(a.semantic, a.encoding, a.encodingNormalized)) quantizedWritten_ = true;
  return addSharedAccessor(bytes, std::move(accessor), kArrayBuffer, stride != elementSize ? stride : 0);
}

std::optional<Json> DocumentBuilder::buildDracoPrimitive(const Primitive& p, const std::string& pointer) {
  if (!options_.draco || p.mode != PrimitiveMode::Triangles || !p.targets.empty() || p.attributes.empty())
    return std::nullopt;
  // Draco refuses meshes without a single proper triangle; those stay uncompressed.
  bool anyTriangle = false;
  const size_t elements = p.elementCount() / 3 * 3;
  for (size_t t = 0; t < elements && !anyTriangle; t += 3) {
    const uint32_t a = p.hasIndices ? p.indices[t] : uint32_t(t);
    const uint32_t b = p.hasIndices ? p.indices[t + 1] : uint32_t(t + 1);
    const uint32_t c = p.hasIndices ? p.indices[t + 2] : uint32_t(t + 2);
    anyTriangle = a != b && b != c && a != c;
  }
  if (!anyTriangle) return std::nullopt;
  if (p.hasIndices ? p.indices.size() < 3 : p.vertexCount() < 3) return std::nullopt;

  std::vector<DracoInputAttribute> inputs;
  for (const Attribute& a : p.attributes) {
    const std::string attributePointer = pointer + "/attributes/" + a.semantic;
    // Draco attributes hold 1..4 components: a primitive with a matrix-shaped
    // custom attribute stays uncompressed (the plain writer handles it).
    if (!accessorType(a.components) || a.components > 4) return std::nullopt;
    DracoInputAttribute input;
    input.attribute = &a;
    if (startsWith(a.semantic, "JOINTS_")) input.componentType = jointsComponentType(a, attributePointer);
    inputs.push_back(input);
  }

  DracoSettings settings;
  settings.positionBits = options_.dracoPositionBits;
  settings.normalBits = options_.dracoNormalBits;
  settings.texcoordBits = options_.dracoTexcoordBits;
  settings.colorBits = options_.dracoColorBits;
  settings.genericBits = options_.dracoGenericBits;
  settings.speed = options_.dracoSpeed;
  // Draco is an optional size optimisation: a primitive it cannot encode and
  // decode back (e.g. every triangle collapsed to one point) stays uncompressed.
  DracoEncodedMesh encoded;
  try {
    encoded = encodeDracoMesh(inputs, p.vertexCount(), p.hasIndices ? &p.indices : nullptr, settings, pointer);
  } catch (const AssetError&) {
    return std::nullopt;
  }

  Json prim;
  Json attributes = Json::object();
  Json dracoAttributes = Json::object();
  for (size_t i = 0; i < inputs.size(); ++i) {
    const Attribute& a = *inputs[i].attribute;
    Json accessor;
    accessor["componentType"] = int(inputs[i].componentType);
    accessor["count"] = encoded.pointCount;
    accessor["type"] = accessorType(a.components);
    if (a.semantic == "POSITION" && encoded.hasPositionBounds) {
      Json max = Json::array(), min = Json::array();
      for (size_t c = 0; c < std::min<size_t>(size_t(a.components), 3); ++c) {
        max.push_back(double(encoded.positionMax[c]));
        min.push_back(double(encoded.positionMin[c]));
      }
      accessor["max"] = std::move(max);
      accessor["min"] = std::move(min);
    }
    attributes[a.semantic] = addAccessor(std::move(accessor));
    dracoAttributes[a.semantic] = encoded.uniqueIds[i];
  }
  prim["attributes"] = std::move(attributes);

  // A Draco mesh is always indexed, also when the source primitive was not.
  Json indices;
  indices["componentType"] =
      int(encoded.pointCount <= 65535 ? ComponentType::UnsignedShort : ComponentType::UnsignedInt);
  indices["count"] = encoded.faceCount * 3;
  indices["type"] = "SCALAR";
  prim["indices"] = addAccessor(std::move(indices));
  if (p.material >= 0) prim["material"] = p.material;

  Json extensions = extensionsCopy(p.extensions);
  Json draco;
  draco["bufferView"] = addView(encoded.bytes.data(), encoded.bytes.size(), 0);
  draco["attributes"] = std::move(dracoAttributes);
  extensions["KHR_draco_mesh_compression"] = std::move(draco);
  putExtensionsAndExtras(prim, extensions, p.extras);
  dracoWritten_ = true;
  return prim;
}

Json DocumentBuilder::buildPrimitive(const Primitive& p, const std::string& pointer) {
  if (std::optional<Json> draco = buildDracoPrimitive(p, pointer)) return std::move(*draco);

  Json prim;
  Json attributes = Json::object();
  for (const Attribute& a : p.attributes)
    attributes[a.semantic] = writeVertexAttribute(a, pointer + "/attributes/" + a.semantic);
  prim["attributes"] = std::move(attributes);
  if (p.hasIndices)
    prim["indices"] = writeIndices(p.indices, p.mode == PrimitiveMode::Triangles, pointer + "/indices");
  if (p.material >= 0) prim["material"] = p.material;
  if (p.mode != PrimitiveMode::Triangles) prim["mode"] = int(p.mode);
  if (!p.targets.empty()) {
    Json targets = Json::array();
    for (size_t t = 0; t < p.targets.size(); ++t) {
      Json target = Json::object();
      for (const Attribute& a : p.targets[t].attributes)
        target[a.semantic] = writeFloatAccessor(a, kArrayBuffer, a.semantic == "POSITION",
                                                fmt::format("{}/targets/{}/{}", pointer, t, a.semantic));
      targets.push_back(std::move(target));
    }
    prim["targets"] = std::move(targets);
  }
  putExtensionsAndExtras(prim, p.extensions, p.extras);
  return prim;
}

// scaleKey: "scale" (normalTexture), "strength" (occlusionTexture) or nullptr.
void putTextureInfo(Json& object, const char* key, const TextureRef& t, const char* scaleKey = nullptr) {
  if (t.texture < 0) return;
  Json info;
  info["index"] = t.texture;
  if (t.texCoord != 0) info["texCoord"] = t.texCoord;
  if (scaleKey && t.scale != 1.0f) info[scaleKey] = shortFloat(t.scale);
  putExtensionsAndExtras(info, t.extensions, t.extras);
  object[key] = std::move(info);
}

Json DocumentBuilder::buildMaterial(const Material& m) {
  Json j = Json::object();
  if (!m.name.empty()) j["name"] = m.name;

  Json pbr = Json::object();
  if (m.baseColorFactor != std::array<float, 4>{1, 1, 1, 1}) pbr["baseColorFactor"] = shortFloats(m.baseColorFactor);
  putTextureInfo(pbr, "baseColorTexture", m.baseColorTexture);
  if (m.metallicFactor != 1.0f) pbr["metallicFactor"] = shortFloat(m.metallicFactor);
  if (m.roughnessFactor != 1.0f) pbr["roughnessFactor"] = shortFloat(m.roughnessFactor);
  putTextureInfo(pbr, "metallicRoughnessTexture", m.metallicRoughnessTexture);
  putExtensionsAndExtras(pbr, m.pbrExtensions, m.pbrExtras);
  if (m.hasPbr || !pbr.empty()) j["pbrMetallicRoughness"] = std::move(pbr);

  putTextureInfo(j, "normalTexture", m.normalTexture, "scale");
  putTextureInfo(j, "occlusionTexture", m.occlusionTexture, "strength");
  putTextureInfo(j, "emissiveTexture", m.emissiveTexture);
  if (m.emissiveFactor != std::array<float, 3>{0, 0, 0}) j["emissiveFactor"] = shortFloats(m.emissiveFactor);
  if (m.alphaMode == AlphaMode::Mask) {
    j["alphaMode"] = "MASK";
    if (m.alphaCutoff != 0.5f) j["alphaCutoff"] = shortFloat(m.alphaCutoff);
  } else if (m.alphaMode == AlphaMode::Blend) {
    j["alphaMode"] = "BLEND";
  }
  if (m.doubleSided) j["doubleSided"] = true;
  putExtensionsAndExtras(j, m.extensions, m.extras);
  return j;
}

Json DocumentBuilder::buildNode(const Node& n, const std::string& pointer) {
  Json j = Json::object();
  if (!n.name.empty()) j["name"] = n.name;
  if (n.camera >= 0) j["camera"] = n.camera;
  if (!n.children.empty()) j["children"] = n.children;
  if (n.skin >= 0) j["skin"] = n.skin;
  if (n.mesh >= 0) j["mesh"] = n.mesh;
  if (n.hasMatrix) {
    if (n.matrix != kIdentity) j["matrix"] = doubles(n.matrix);
  } else {
    if (n.translation != std::array<double, 3>{0, 0, 0}) j["translation"] = doubles(n.translation);
    if (n.rotation != std::array<double, 4>{0, 0, 0, 1}) j["rotation"] = doubles(n.rotation);
    if (n.scale != std::array<double, 3>{1, 1, 1}) j["scale"] = doubles(n.scale);
  }
  if (!n.weights.empty()) j["weights"] = shortFloats(n.weights);

  Json extensions = extensionsCopy(n.extensions);
  if (n.light >= 0) objectMember(extensions, "KHR_lights_punctual")["light"] = n.light;
  if (!n.instanceAttributes.empty()) {
    Json attributes = Json::object();
    for (const Attribute& a : n.instanceAttributes)
      attributes[a.semantic] =
          writeFloatAccessor(a, 0, false, pointer + "/extensions/EXT_mesh_gpu_instancing/attributes/" + a.semantic);
    objectMember(extensions, "EXT_mesh_gpu_instancing")["attributes"] = std::move(attributes);
  }
  putExtensionsAndExtras(j, extensions, n.extras);
  return j;
}

Json DocumentBuilder::buildAnimation(const Animation& a, const std::string& pointer) {
  Json j = Json::object();
  if (!a.name.empty()) j["name"] = a.name;
  Json channels = Json::array();
  for (const AnimationChannel& c : a.channels) {
    Json channel;
    channel["sampler"] = c.sampler;
    Json target = Json::object();
    if (c.node >= 0) target["node"] = c.node;
    target["path"] = c.path;
    putExtensionsAndExtras(target, c.targetExtensions, c.targetExtras);
    channel["target"] = std::move(target);
    putExtensionsAndExtras(channel, c.extensions, c.extras);
    channels.push_back(std::move(channel));
  }
  j["channels"] = std::move(channels);

  Json samplers = Json::array();
  for (size_t i = 0; i < a.samplers.size(); ++i) {
    const AnimationSampler& s = a.samplers[i];
    const std::string samplerPointer = fmt::format("{}/samplers/{}", pointer, i);
    Json sampler;
    auto found = animationInputs_.find(s.input);
    if (found == animationInputs_.end()) {
      const int accessor = writeFloatAccessor(s.input, 1, 0, true, samplerPointer + "/input");
      found = animationInputs_.emplace(s.input, accessor).first;
    }
    sampler["input"] = found->second;
    if (!s.interpolation.empty() && s.interpolation != "LINEAR") sampler["interpolation"] = s.interpolation;
    sampler["output"] = writeFloatAccessor(s.output, 0, false, samplerPointer + "/output");
    putExtensionsAndExtras(sampler, s.extensions, s.extras);
    samplers.push_back(std::move(sampler));
  }
  j["samplers"] = std::move(samplers);
  putExtensionsAndExtras(j, a.extensions, a.extras);
  return j;
}

Json buildCamera(const Camera& c) {
  Json j = Json::object();
  if (!c.name.empty()) j["name"] = c.name;
  Json params = Json::object();
  if (c.perspective) {
    j["type"] = "perspective";
    if (c.aspectRatio > 0) params["aspectRatio"] = c.aspectRatio;
    params["yfov"] = c.yfov;
    if (c.zfar > 0) params["zfar"] = c.zfar;
    params["znear"] = c.znear;
    j["perspective"] = std::move(params);
  } else {
    j["type"] = "orthographic";
    params["xmag"] = c.xmag;
    params["ymag"] = c.ymag;
    params["zfar"] = c.zfar;
    params["znear"] = c.znear;
    j["orthographic"] = std::move(params);
  }
  putExtensionsAndExtras(j, c.extensions, c.extras);
  return j;
}

Json buildLight(const Light& l) {
  Json j = Json::object();
  if (!l.name.empty()) j["name"] = l.name;
  j["type"] = l.type;
  j["color"] = shortFloats(l.color);
  j["intensity"] = shortFloat(l.intensity);
  if (l.range > 0) j["range"] = shortFloat(l.range);
  if (l.type == "spot") {
    Json spot;
    spot["innerConeAngle"] = shortFloat(l.innerConeAngle);
    spot["outerConeAngle"] = shortFloat(l.outerConeAngle);
    j["spot"] = std::move(spot);
  }
  putExtensionsAndExtras(j, l.extensions, l.extras);
  return j;
}

// An upper estimate of the binary payload, so the buffer grows once instead
// of doubling (which would briefly hold up to twice the output in memory).
size_t estimateBinarySize(const Scene& s) {
  size_t bytes = 0;
  auto attrs = [&](const std::vector<Attribute>& list) {
    for (const Attribute& a : list) bytes += a.data.size() * 4 + 4;
  };
  for (const Mesh& m : s.meshes)
    for (const Primitive& p : m.primitives) {
      attrs(p.attributes);
      for (const MorphTarget& t : p.targets) attrs(t.attributes);
      bytes += p.indices.size() * 4 + 4;
    }
  for (const Node& n : s.nodes) attrs(n.instanceAttributes);
  for (const Image& i : s.images) bytes += i.data.size() + 4;
  for (const Skin& k : s.skins) bytes += k.inverseBindMatrices.size() * 4 + 4;
  for (const Animation& a : s.animations)
    for (const AnimationSampler& smp : a.samplers) bytes += (smp.input.size() + smp.output.data.size()) * 4 + 8;
  return bytes;
}

// Why pack: a view per accessor cost about 70 bytes of JSON each (200 with
// EXT_meshopt_compression, 407 views on the fixture) and restarted meshopt's
// attribute codec on every small stream. The vertex views the codec takes
// (addSharedAccessor records them) are laid end to end with no gap: each is
// count x stride bytes, so every accessor starts on a whole element of its
// view. Index lists, images and the rest keep a view each (meshopt's triangle
// codec predicts a list from the indices before it; Draco files are not
// packed: their views are named inside the primitives).
void DocumentBuilder::packViews(Json& images) {
  using Key = std::tuple<int, size_t, size_t>;  // target, byteStride, element size
  std::map<Key, size_t> groupOf;
  std::vector<std::vector<size_t>> members;  // per new view, the old views in order
  std::vector<size_t> newIndex(bufferViews_.size());
  for (size_t v = 0; v < bufferViews_.size(); ++v) {
    const Json& view = bufferViews_[v];
    const ViewCodec& c = codecs_[v];
    if (c.mode && std::strcmp(c.mode, "ATTRIBUTES") == 0) {
      const Key key{view.value("target", 0), view.value("byteStride", size_t(0)), c.stride};
      const auto [it, added] = groupOf.emplace(key, members.size());
      if (added) members.emplace_back();
      newIndex[v] = it->second;
      members[it->second].push_back(v);
    } else {
      newIndex[v] = members.size();
      members.push_back({v});
    }
  }
  if (members.size() == bufferViews_.size()) return;
  std::vector<uint8_t> bin;
  // Room for the views' alignment too: growing a vector of the whole binary
  // copies it once more.
  reserveOnHugePages(bin, bin_.size() + 4 * members.size() + 4);
  Json views = Json::array();
  std::vector<ViewCodec> codecs;
  std::vector<size_t> chunkOffset(bufferViews_.size());  // old view -> its offset in the new view
  for (const std::vector<size_t>& group : members) {
    bin.resize(align4(bin.size()), 0);
    const size_t start = bin.size();
    const Json& first = bufferViews_[group.front()];
    ViewCodec codec = codecs_[group.front()];
    codec.count = 0;
    for (size_t v : group) {
      chunkOffset[v] = bin.size() - start;
      const size_t offset = bufferViews_[v].value("byteOffset", size_t(0));
      const size_t length = bufferViews_[v]["byteLength"].get<size_t>();
      bin.insert(bin.end(), bin_.begin() + std::ptrdiff_t(offset), bin_.begin() + std::ptrdiff_t(offset + length));
      codec.count += codecs_[v].count;
    }
    Json view;
    view["buffer"] = 0;
    if (start != 0) view["byteOffset"] = start;
    view["byteLength"] = bin.size() - start;
    // Two accessors of one vertex view need its byteStride stated (glTF).
    if (first.contains("byteStride") || group.size() > 1) view["byteStride"] = first.value("byteStride", codec.stride);
    if (first.contains("target")) view["target"] = first["target"];
    views.push_back(std::move(view));
    codecs.push_back(codec);
  }
  for (Json& accessor : accessors_) {
    if (!accessor.contains("bufferView")) continue;
    const size_t v = accessor["bufferView"].get<size_t>();
    const size_t offset = accessor.value("byteOffset", size_t(0)) + chunkOffset[v];
    accessor["bufferView"] = newIndex[v];
    if (offset != 0) accessor["byteOffset"] = offset;
  }
  for (Json& image : images)
    if (image.contains("bufferView")) image["bufferView"] = newIndex[image["bufferView"].get<size_t>()];
  bufferViews_ = std::move(views);
  codecs_ = std::move(codecs);
  bin_ = std::move(bin);
}

void DocumentBuilder::compressViews() {
  std::vector<uint8_t> out;
  out.reserve(bin_.size() / 2);
  std::vector<unsigned char> encoded;
  std::vector<uint32_t> indices;
  for (size_t v = 0; v < bufferViews_.size(); ++v) {
    Json& view = bufferViews_[v];
    const size_t offset = view.value("byteOffset", size_t(0));
    const size_t length = view["byteLength"].get<size_t>();
    const uint8_t* bytes = bin_.data() + offset;
    const ViewCodec& codec = codecs_[v];
    out.resize(align4(out.size()), 0);
    if (!codec.mode) {
      if (out.size() != 0) view["byteOffset"] = out.size();
      else view.erase("byteOffset");
      out.insert(out.end(), bytes, bytes + length);
      continue;
    }
    const std::string mode = codec.mode;
    const size_t decodedLength = codec.count * codec.stride;  // the last padded element included
    if (mode == "ATTRIBUTES") {
      std::vector<uint8_t> padded(bytes, bytes + length);
      padded.resize(decodedLength, 0);
      encoded.resize(meshopt_encodeVertexBufferBound(codec.count, codec.stride));
      encoded.resize(meshopt_encodeVertexBuffer(encoded.data(), encoded.size(), padded.data(), codec.count,
                                                codec.stride));
    } else {
      indices.resize(codec.count);
      for (size_t i = 0; i < codec.count; ++i) {
        uint16_t shortIndex = 0;
        if (codec.stride == 2) std::memcpy(&shortIndex, bytes + 2 * i, 2);
        else std::memcpy(&indices[i], bytes + 4 * i, 4);
        if (codec.stride == 2) indices[i] = shortIndex;
      }
      const size_t vertexBound = indices.empty() ? 0 : *std::max_element(indices.begin(), indices.end()) + 1;
      if (mode == "TRIANGLES") {
        encoded.resize(meshopt_encodeIndexBufferBound(codec.count, vertexBound));
        encoded.resize(meshopt_encodeIndexBuffer(encoded.data(), encoded.size(), indices.data(), codec.count));
      } else {
        encoded.resize(meshopt_encodeIndexSequenceBound(codec.count, vertexBound));
        encoded.resize(meshopt_encodeIndexSequence(encoded.data(), encoded.size(), indices.data(), codec.count));
      }
    }
    Json ext;
    ext["buffer"] = 0;
    if (out.size() != 0) ext["byteOffset"] = out.size();
    ext["byteLength"] = encoded.size();
    ext["byteStride"] = codec.stride;
    ext["mode"] = mode;
    ext["count"] = codec.count;
    out.insert(out.end(), encoded.begin(), encoded.end());
    // The view itself now describes the decoded bytes, in the fallback buffer.
    fallbackBytes_ = align4(fallbackBytes_);
    view["buffer"] = 1;
    if (fallbackBytes_ != 0) view["byteOffset"] = fallbackBytes_;
    else view.erase("byteOffset");
    view["byteLength"] = decodedLength;
    objectMember(view, "extensions")["EXT_meshopt_compression"] = std::move(ext);
    fallbackBytes_ += decodedLength;
  }
  // Key order as everywhere: buffer, byteOffset, byteLength, byteStride, target, extensions.
  for (Json& view : bufferViews_) {
    Json ordered;
    for (const char* key : {"buffer", "byteOffset", "byteLength", "byteStride", "target", "extensions"})
      if (view.contains(key)) ordered[key] = std::move(view[key]);
    view = std::move(ordered);
  }
  bin_ = std::move(out);
}

Json DocumentBuilder::build() {
  const Scene& s = scene_;
  reserveOnHugePages(bin_, estimateBinarySize(s));

  Json asset;
  asset["version"] = s.asset.version.empty() ? "2.0" : s.asset.version;
  asset["generator"] = options_.generator.empty() ? std::string("toonbake ") + TOONBAKE_VERSION : options_.generator;
  if (!s.asset.copyright.empty()) asset["copyright"] = s.asset.copyright;
  if (!s.asset.minVersion.empty()) asset["minVersion"] = s.asset.minVersion;
  putExtensionsAndExtras(asset, s.asset.extensions, s.asset.extras);

  // Binary data order: meshes, skins, animations, instancing, images.
  Json meshes = Json::array();
  for (size_t mi = 0; mi < s.meshes.size(); ++mi) {
    const Mesh& m = s.meshes[mi];
    Json mesh = Json::object();
    if (!m.name.empty()) mesh["name"] = m.name;
    Json primitives = Json::array();
    for (size_t pi = 0; pi < m.primitives.size(); ++pi)
      primitives.push_back(buildPrimitive(m.primitives[pi], fmt::format("/meshes/{}/primitives/{}", mi, pi)));
    mesh["primitives"] = std::move(primitives);
    if (!m.weights.empty()) mesh["weights"] = shortFloats(m.weights);
    putExtensionsAndExtras(mesh, m.extensions, m.extras);
    meshes.push_back(std::move(mesh));
  }

  Json skins = Json::array();
  for (size_t si = 0; si < s.skins.size(); ++si) {
    const Skin& sk = s.skins[si];
    Json skin = Json::object();
    if (!sk.name.empty()) skin["name"] = sk.name;
    if (!sk.inverseBindMatrices.empty())
      skin["inverseBindMatrices"] =
          writeFloatAccessor(sk.inverseBindMatrices, 16, 0, false, fmt::format("/skins/{}/inverseBindMatrices", si));
    if (sk.skeleton >= 0) skin["skeleton"] = sk.skeleton;
    skin["joints"] = sk.joints;
    putExtensionsAndExtras(skin, sk.extensions, sk.extras);
    skins.push_back(std::move(skin));
  }

  Json animations = Json::array();
  for (size_t ai = 0; ai < s.animations.size(); ++ai)
    animations.push_back(buildAnimation(s.animations[ai], fmt::format("/animations/{}", ai)));

  Json nodes = Json::array();
  for (size_t ni = 0; ni < s.nodes.size(); ++ni) nodes.push_back(buildNode(s.nodes[ni], fmt::format("/nodes/{}", ni)));

  Json images = Json::array();
  for (size_t ii = 0; ii < s.images.size(); ++ii) {
    const Image& im = s.images[ii];
    const std::string pointer = fmt::format("/images/{}", ii);
    Json image = Json::object();
    if (!im.name.empty()) image["name"] = im.name;
    if (!im.data.empty()) {
      const std::string mimeType = im.mimeType.empty() ? sniffImageType(im.data) : im.mimeType;
      if (mimeType.empty()) throw AssetError("", pointer, "cannot determine the image MIME type");
      image["bufferView"] = addView(im.data.data(), im.data.size(), 0);
      image["mimeType"] = mimeType;
    } else if (!im.uri.empty()) {
      image["uri"] = im.uri;
    } else {
      throw AssetError("", pointer, "image has neither data nor uri");
    }
    putExtensionsAndExtras(image, im.extensions, im.extras);
    images.push_back(std::move(image));
  }

  // Every view is written by now (materials and what follows add none).
  if (!dracoWritten_) packViews(images);

  Json materials = Json::array();
  for (const Material& m : s.materials) materials.push_back(buildMaterial(m));

  Json textures = Json::array();
  for (const Texture& t : s.textures) {
    Json texture = Json::object();
    if (!t.name.empty()) texture["name"] = t.name;
    if (t.sampler >= 0) texture["sampler"] = t.sampler;
    if (t.source >= 0) texture["source"] = t.source;
    putExtensionsAndExtras(texture, t.extensions, t.extras);
    textures.push_back(std::move(texture));
  }

  Json samplers = Json::array();
  for (const Sampler& sa : s.samplers) {
    Json sampler = Json::object();
    if (!sa.name.empty()) sampler["name"] = sa.name;
    if (sa.magFilter >= 0) sampler["magFilter"] = sa.magFilter;
    if (sa.minFilter >= 0) sampler["minFilter"] = sa.minFilter;
    if (sa.wrapS != 10497) sampler["wrapS"] = sa.wrapS;
    if (sa.wrapT != 10497) sampler["wrapT"] = sa.wrapT;
    putExtensionsAndExtras(sampler, sa.extensions, sa.extras);
    samplers.push_back(std::move(sampler));
  }

  Json cameras = Json::array();
  for (const Camera& c : s.cameras) cameras.push_back(buildCamera(c));

  Json scenes = Json::array();
  for (const SceneRoot& sr : s.scenes) {
    Json scene = Json::object();
    if (!sr.name.empty()) scene["name"] = sr.name;
    if (!sr.nodes.empty()) scene["nodes"] = sr.nodes;
    putExtensionsAndExtras(scene, sr.extensions, sr.extras);
    scenes.push_back(std::move(scene));
  }

  Json rootExtensions = extensionsCopy(s.extensions);
  if (!s.lights.empty()) {
    Json lights = Json::array();
    for (const Light& l : s.lights) lights.push_back(buildLight(l));
    objectMember(rootExtensions, "KHR_lights_punctual")["lights"] = std::move(lights);
  }

  // Everything but asset and the extension lists, in output order.
  Json body = Json::object();
  if (s.defaultScene >= 0) body["scene"] = s.defaultScene;
  auto putArray = [&](const char* key, Json& array) {
    if (!array.empty()) body[key] = std::move(array);
  };
  putArray("scenes", scenes);
  putArray("nodes", nodes);
  putArray("cameras", cameras);
  putArray("meshes", meshes);
  putArray("materials", materials);
  putArray("textures", textures);
  putArray("images", images);
  putArray("samplers", samplers);
  putArray("skins", skins);
  putArray("animations", animations);
  if (options_.meshoptCompression) compressViews();
  putArray("accessors", accessors_);
  putArray("bufferViews", bufferViews_);
  // "buffers" is added by the caller, which knows the container format.
  putExtensionsAndExtras(body, rootExtensions, s.extras);

  std::set<std::string> used;
  collectExtensionNames(asset, used);
  collectExtensionNames(body, used);
  // Image formats that glTF only allows when their extension is declared,
  // even if no texture names the extension (the source declared it so).
  for (const Image& image : s.images) {
    const char* ext = image.mimeType == "image/webp"   ? "EXT_texture_webp"
                      : image.mimeType == "image/ktx2" ? "KHR_texture_basisu"
                      : image.mimeType == "image/avif" ? "EXT_texture_avif"
                                                       : nullptr;
    if (ext && std::find(s.extensionsUsed.begin(), s.extensionsUsed.end(), ext) != s.extensionsUsed.end())
      used.insert(ext);
  }
  std::set<std::string> required;
  for (const std::string& name : s.extensionsRequired)
    if (used.count(name)) required.insert(name);
  if (dracoWritten_) required.insert("KHR_draco_mesh_compression");
  if (quantizedWritten_) used.insert("KHR_mesh_quantization"), required.insert("KHR_mesh_quantization");
  if (fallbackBytes_ > 0) required.insert("EXT_meshopt_compression");

  Json root;
  root["asset"] = std::move(asset);
  if (!used.empty()) root["extensionsUsed"] = Json(std::vector<std::string>(used.begin(), used.end()));
  if (!required.empty()) root["extensionsRequired"] = Json(std::vector<std::string>(required.begin(), required.end()));
  for (auto& [key, value] : body.items()) root[key] = std::move(value);
  return root;
}

// Inserts "buffers" before the root extensions/extras so the key order stays
// the documented one.
void putBuffers(Json& root, Json buffers) {
  Json extensions = root.contains("extensions") ? std::move(root["extensions"]) : Json();
  Json extras = root.contains("extras") ? std::move(root["extras"]) : Json();
  root.erase("extensions");
  root.erase("extras");
  root["buffers"] = std::move(buffers);
  if (!extensions.is_null()) root["extensions"] = std::move(extensions);
  if (!extras.is_null()) root["extras"] = std::move(extras);
}

void appendU32(std::vector<uint8_t>& out, uint32_t v) {
  const uint8_t bytes[4] = {uint8_t(v), uint8_t(v >> 8), uint8_t(v >> 16), uint8_t(v >> 24)};
  out.insert(out.end(), bytes, bytes + 4);
}

}  // namespace

OutputFormat outputFormatForPath(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext == ".gltf" ? OutputFormat::Gltf : OutputFormat::Glb;
}

namespace {

// The output in the pieces it is written from: for GLB the header, JSON
// chunk and BIN chunk header in `head` and the padded payload in `bin`; for
// .gltf the JSON text in `head` and the .bin file in `bin`.
struct EncodedParts {
  std::vector<uint8_t> head;
  std::vector<uint8_t> bin;
  std::vector<std::string> extensionsUsed, extensionsRequired;
};

EncodedParts encodeParts(const Scene& scene, OutputFormat format, const std::string& binFileName,
                         const WriteOptions& options) {
  DocumentBuilder builder(scene, options);
  Json root = builder.build();
  EncodedParts out;
  out.bin = std::move(builder.bin());
  for (auto [key, list] :
       {std::pair{"extensionsUsed", &out.extensionsUsed}, {"extensionsRequired", &out.extensionsRequired}})
    if (root.contains(key)) *list = root[key].get<std::vector<std::string>>();
  std::vector<uint8_t>& bin = out.bin;

  if (!bin.empty()) {
    Json buffer;
    if (format == OutputFormat::Gltf) buffer["uri"] = percentEncode(binFileName);
    buffer["byteLength"] = bin.size();
    Json buffers = Json::array({std::move(buffer)});
    if (builder.fallbackBytes() > 0) {
      // EXT_meshopt_compression's fallback: no data, the views decode into it.
      Json fallback;
      fallback["byteLength"] = builder.fallbackBytes();
      fallback["extensions"]["EXT_meshopt_compression"]["fallback"] = true;
      buffers.push_back(std::move(fallback));
    }
    putBuffers(root, std::move(buffers));
  }

  if (format == OutputFormat::Gltf) {
    std::string text = root.dump(2, ' ', false, Json::error_handler_t::replace);
    text += '\n';
    out.head.assign(text.begin(), text.end());
    return out;
  }

  std::string json = root.dump(-1, ' ', false, Json::error_handler_t::replace);
  root = Json();
  json.resize(align4(json.size()), ' ');
  const size_t binChunk = align4(bin.size());
  const size_t total = 12 + 8 + json.size() + (bin.empty() ? 0 : 8 + binChunk);
  if (total > std::numeric_limits<uint32_t>::max())
    throw AssetError("", "", fmt::format("GLB would be {} bytes, more than the format's 4 GiB limit", total));

  std::vector<uint8_t>& head = out.head;
  head.reserve(12 + 8 + json.size() + 8);
  appendU32(head, kGlbMagic);
  appendU32(head, 2);
  appendU32(head, uint32_t(total));
  appendU32(head, uint32_t(json.size()));
  appendU32(head, kGlbChunkJson);
  head.insert(head.end(), json.begin(), json.end());
  if (!bin.empty()) {
    appendU32(head, uint32_t(binChunk));
    appendU32(head, kGlbChunkBin);
    bin.resize(binChunk, 0);
  }
  return out;
}

}  // namespace

EncodedAsset encodeAsset(const Scene& scene, OutputFormat format, const std::string& binFileName,
                         const WriteOptions& options) {
  EncodedParts parts = encodeParts(scene, format, binFileName, options);
  EncodedAsset out;
  if (format == OutputFormat::Gltf) {
    out.document = std::move(parts.head);
    out.bin = std::move(parts.bin);
  } else {
    out.document = std::move(parts.head);
    out.document.insert(out.document.end(), parts.bin.begin(), parts.bin.end());
  }
  return out;
}

namespace {
// The file at `path` before a rename replaces it, kept under a hard link
// beside it (same directory, so the link cannot fail for crossing devices)
// until the write either completes (the link is removed) or fails and
// restore() renames it back. Nothing to keep when there was no file.
class PreviousFile {
 public:
  explicit PreviousFile(const fs::path& path) : path_(path) {
    std::error_code ec;
    if (!fs::exists(path_, ec)) return;
    // Named like a StagedFile temporary, so removeStaleTemporaries() clears it after a kill.
    keep_ = path_.parent_path() / ("." + path_.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-before");
    fs::remove(keep_, ec);
    fs::create_hard_link(path_, keep_, ec);
    if (ec) keep_.clear();  // no hard links here: the old file cannot be kept
  }
  ~PreviousFile() {
    std::error_code ec;
    if (!keep_.empty()) fs::remove(keep_, ec);
  }
  PreviousFile(const PreviousFile&) = delete;
  PreviousFile& operator=(const PreviousFile&) = delete;

  // Puts the old file back (or, when there was none, removes the new one).
  void restore() const {
    std::error_code ec;
    if (keep_.empty()) {
      fs::remove(path_, ec);
      return;
    }
    fs::rename(keep_, path_, ec);
  }

 private:
  fs::path path_, keep_;
};
}  // namespace

WrittenAsset writeAsset(const Scene& scene, const fs::path& outPath, const WriteOptions& options) {
  const std::string outName = outPath.string();
  const OutputFormat format = outputFormatForPath(outPath);
  const fs::path binPath = outPath.parent_path() / (outPath.stem().string() + ".bin");

  EncodedParts encoded;
  try {
    encoded = encodeParts(scene, format, binPath.filename().string(), options);
  } catch (const AssetError& e) {
    throw AssetError(outName, e.pointer(), e.message());
  }

  WrittenAsset written;
  written.files = {outPath};
  written.extensionsUsed = std::move(encoded.extensionsUsed);
  written.extensionsRequired = std::move(encoded.extensionsRequired);
  try {
    if (format == OutputFormat::Glb || encoded.bin.empty()) {
      StagedFile file(outPath, {std::span<const uint8_t>(encoded.head), std::span<const uint8_t>(encoded.bin)});
      file.commit();
      if (options.hashFiles) {
        Sha256 hash;
        hash.update(std::span<const uint8_t>(encoded.head));
        hash.update(std::span<const uint8_t>(encoded.bin));
        written.sha256 = {hash.hexDigest()};
      }
      return written;
    }
    // Stage both files before renaming either, so an I/O failure (disk full,
    // permissions) cannot leave a new .bin beside an old .gltf. If the .gltf's
    // rename still fails after the .bin's, the old .bin is put back, so the
    // old pair stays whole (it is kept under a hard link until then).
    StagedFile bin(binPath, encoded.bin.data(), encoded.bin.size());
    StagedFile document(outPath, encoded.head.data(), encoded.head.size());
    const PreviousFile previousBin(binPath);
    bin.commit();
    try {
      document.commit();
    } catch (...) {
      previousBin.restore();
      throw;
    }
  } catch (const AssetError& e) {
    if (e.file() == outName) throw;
    throw AssetError(outName, "", e.file() + ": " + e.message());
  }
  written.files.push_back(binPath);
  if (options.hashFiles) written.sha256 = {sha256Hex(encoded.head), sha256Hex(encoded.bin)};
  return written;
}

}  // namespace toonbake
