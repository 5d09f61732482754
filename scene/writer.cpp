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
#include "scene/encoded_accessor.h"
#include "scene/equal_streams.h"
#include "scene/error.h"
#include "scene/image_type.h"
#include "scene/parallel_for.h"
#include "scene/sha256.h"
#include "scene/version.h"

namespace toonbake {

namespace fs = std::filesystem;

namespace {

static_assert(std::endian::native == std::endian::little, "binary data is stored with memcpy");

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

constexpr size_t kNoSlot = SIZE_MAX;

// What the binary's pieces point into, besides the scene.
struct BinaryStorage {
  ByteArena arena;
  std::vector<std::vector<uint8_t>> buffers;
};

// A primitive's accessors, encoded ahead of placing them (encodePrimitives).
// Not `ready` when encoding failed: placing encodes again, so the error is
// raised in document order.
struct EncodedPrimitive {
  bool ready = false;
  size_t firstSlot = 0;                     // of its first attribute, in document order over all primitives
  std::vector<EncodedAccessor> attributes;  // in Primitive::attributes order
  std::vector<size_t> sameAs;               // per attribute: an earlier slot with the same source, or kNoSlot
  std::optional<EncodedAccessor> indices;
};

class DocumentBuilder {
 public:
  DocumentBuilder(const Scene& scene, const WriteOptions& options) : scene_(scene), options_(options) {}

  // Builds the JSON document; the binary data is then binaryPieces().
  Json build();
  // The binary buffer as pieces to write one after another (alignment
  // padding included): spans into the scene and into takeStorage()'s
  // buffers, so no copy of the whole binary is made.
  std::vector<std::span<const uint8_t>> binaryPieces() const;
  size_t binarySize() const { return compressed_ ? compressed_->size() : binSize_; }
  BinaryStorage takeStorage() { return {std::move(arena_), std::move(owned_)}; }
  bool dracoWritten() const { return dracoWritten_; }
  size_t fallbackBytes() const { return fallbackBytes_; }

 private:
  // A new 4-byte aligned bufferView over `bytes`, which must stay where they
  // are until the file is written (the scene's data or owned_). target 0: none.
  int addView(std::span<const uint8_t> bytes, int target, size_t byteStride = 0);
  int addAccessor(Json accessor);
  // Places an encoded accessor: its view (or the existing one with the same
  // bytes and JSON, for shared streams: LOD levels, duplicated meshes) and
  // its JSON. Returns the accessor index.
  int place(EncodedAccessor&& e);
  int writeFloatAccessor(const std::vector<float>& data, int components, int target, bool bounds,
                         const std::string& pointer);

  // Encodes every primitive's streams on the writer's threads, a stream equal
  // to an earlier one (LOD levels, duplicated meshes) only once.
  std::vector<EncodedPrimitive> encodePrimitives();
  // EXT_meshopt_compression: every view recorded in codecs_ is encoded into
  // a new binary chunk; the views then decode into the fallback buffer.
  void compressViews();
  // Vertex views of one element size become one view, each accessor at its
  // own byteOffset; `images` gets the new view indices.
  void packViews(Json& images);

  Json buildPrimitive(const Primitive& p, EncodedPrimitive&& encoded, const std::string& pointer);
  std::optional<Json> buildDracoPrimitive(const Primitive& p, const std::string& pointer);
  Json buildMaterial(const Material& m);
  Json buildNode(const Node& n, const std::string& pointer);
  Json buildAnimation(const Animation& a, const std::string& pointer);

  const Scene& scene_;
  const WriteOptions& options_;
  // Per bufferView, its bytes in order (one span; several once packed).
  std::vector<std::vector<std::span<const uint8_t>>> viewBytes_;
  size_t binSize_ = 0;                                  // the binary's length: end of the last view
  ByteArena arena_;                                     // encoded streams, which views point into
  std::vector<std::vector<uint8_t>> owned_;             // other bytes views point into (Draco, compressed)
  std::vector<int> slotAccessor_;                       // per attribute slot (encodePrimitives), once placed
  std::optional<std::span<const uint8_t>> compressed_;  // the whole binary (in owned_), once compressViews ran
  Json bufferViews_ = Json::array();
  Json accessors_ = Json::array();
  std::map<std::vector<float>, int> animationInputs_;  // shared key-time accessors
  std::multimap<uint64_t, int> sharedAccessors_;       // content hash -> accessor
  bool quantizedWritten_ = false;                      // a stream KHR_mesh_quantization allows
  std::vector<ViewCodec> codecs_;                      // per bufferView
  size_t fallbackBytes_ = 0;                           // length of the fallback buffer the compressed views decode into
  bool dracoWritten_ = false;
};

int DocumentBuilder::addView(std::span<const uint8_t> bytes, int target, size_t byteStride) {
  const size_t offset = align4(binSize_);
  binSize_ = offset + bytes.size();
  viewBytes_.push_back({bytes});
  Json view;
  view["buffer"] = 0;
  if (offset != 0) view["byteOffset"] = offset;
  view["byteLength"] = bytes.size();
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

int DocumentBuilder::place(EncodedAccessor&& e) {
  if (e.needsQuantization) quantizedWritten_ = true;
  if (e.bytes.empty()) return addAccessor(std::move(e.accessor));
  if (e.shared) {
    for (auto [it, end] = sharedAccessors_.equal_range(e.hash); it != end; ++it) {
      const Json& existing = accessors_[size_t(it->second)];
      const size_t view = existing["bufferView"].get<size_t>();
      const std::span<const uint8_t> bytes = viewBytes_[view].front();
      Json candidate = existing;
      candidate.erase("bufferView");
      if (candidate == e.accessor && bufferViews_[view].value("byteStride", size_t(0)) == e.byteStride &&
          std::equal(e.bytes.begin(), e.bytes.end(), bytes.begin(), bytes.end()))
        return it->second;
    }
  }
  Json withView;
  withView["bufferView"] = addView(e.bytes, e.target, e.byteStride);
  codecs_.back() = e.codec;
  for (auto& [key, value] : e.accessor.items()) withView[key] = std::move(value);
  const int index = addAccessor(std::move(withView));
  if (e.shared) sharedAccessors_.emplace(e.hash, index);
  return index;
}

int DocumentBuilder::writeFloatAccessor(const std::vector<float>& data, int components, int target, bool bounds,
                                        const std::string& pointer) {
  return place(encodeFloatAccessor(data, components, target, bounds, pointer));
}

std::vector<EncodedPrimitive> DocumentBuilder::encodePrimitives() {
  std::vector<const Primitive*> primitives;
  std::vector<std::string> pointers;
  for (size_t mi = 0; mi < scene_.meshes.size(); ++mi)
    for (size_t pi = 0; pi < scene_.meshes[mi].primitives.size(); ++pi) {
      primitives.push_back(&scene_.meshes[mi].primitives[pi]);
      pointers.push_back(fmt::format("/meshes/{}/primitives/{}", mi, pi));
    }
  std::vector<EncodedPrimitive> encoded(primitives.size());
  size_t slots = 0;
  for (size_t k = 0; k < primitives.size(); ++k) {
    encoded[k].firstSlot = slots;
    encoded[k].sameAs.assign(primitives[k]->attributes.size(), kNoSlot);
    slots += primitives[k]->attributes.size();
  }
  slotAccessor_.assign(slots, -1);
  // Draco primitives are encoded by buildDracoPrimitive (its fallback encodes in place).
  if (options_.draco) return encoded;

  // Which streams repeat an earlier one (for certain: placing still compares
  // the bytes, so a stream this misses is shared all the same).
  std::vector<const Attribute*> streams(slots, nullptr);
  for (size_t k = 0; k < primitives.size(); ++k)
    for (size_t i = 0; i < primitives[k]->attributes.size(); ++i)
      if (encodesSharedStream(primitives[k]->attributes[i]))
        streams[encoded[k].firstSlot + i] = &primitives[k]->attributes[i];
  const std::vector<size_t> earlier = earlierEqualStreams(streams, {}, options_.threads);
  size_t arenaBytes = 0;
  for (size_t k = 0; k < primitives.size(); ++k) {
    const Primitive& p = *primitives[k];
    for (size_t i = 0; i < p.attributes.size(); ++i) {
      const size_t slot = encoded[k].firstSlot + i;
      if (earlier[slot] != kNoEarlierStream) {
        encoded[k].sameAs[i] = earlier[slot];
        continue;
      }
      arenaBytes += encodedArenaBytes(p.attributes[i]);
    }
    if (p.hasIndices) arenaBytes += encodedArenaBytes(p.indices);
  }
  arena_.reserve(arenaBytes);

  parallelFor(primitives.size(), options_.threads, [&](size_t k) {
    const Primitive& p = *primitives[k];
    EncodedPrimitive& out = encoded[k];
    try {
      out.attributes.resize(p.attributes.size());
      for (size_t i = 0; i < p.attributes.size(); ++i) {
        if (out.sameAs[i] != kNoSlot) continue;
        const Attribute& a = p.attributes[i];
        out.attributes[i] = encodeVertexAttribute(a, arena_, pointers[k] + "/attributes/" + a.semantic);
      }
      if (p.hasIndices)
        out.indices = encodeIndices(p.indices, p.mode == PrimitiveMode::Triangles, arena_, pointers[k] + "/indices");
      out.ready = true;
    } catch (...) {
      out.attributes.clear();
      out.indices.reset();
    }
  });
  return encoded;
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
    if (!accessorTypeName(a.components) || a.components > 4) return std::nullopt;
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
    accessor["type"] = accessorTypeName(a.components);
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
  owned_.push_back(std::move(encoded.bytes));
  draco["bufferView"] = addView(owned_.back(), 0);
  draco["attributes"] = std::move(dracoAttributes);
  extensions["KHR_draco_mesh_compression"] = std::move(draco);
  putExtensionsAndExtras(prim, extensions, p.extras);
  dracoWritten_ = true;
  return prim;
}

Json DocumentBuilder::buildPrimitive(const Primitive& p, EncodedPrimitive&& encoded, const std::string& pointer) {
  if (std::optional<Json> draco = buildDracoPrimitive(p, pointer)) return std::move(*draco);

  Json prim;
  Json attributes = Json::object();
  for (size_t i = 0; i < p.attributes.size(); ++i) {
    const Attribute& a = p.attributes[i];
    const size_t sameAs = encoded.ready ? encoded.sameAs[i] : kNoSlot;
    int& accessor = slotAccessor_[encoded.firstSlot + i];
    if (sameAs != kNoSlot && slotAccessor_[sameAs] >= 0) {
      accessor = slotAccessor_[sameAs];  // what placing the same bytes again would find
    } else if (encoded.ready && sameAs == kNoSlot) {
      accessor = place(std::move(encoded.attributes[i]));
    } else {
      accessor = place(encodeVertexAttribute(a, arena_, pointer + "/attributes/" + a.semantic));
    }
    attributes[a.semantic] = accessor;
  }
  prim["attributes"] = std::move(attributes);
  if (p.hasIndices)
    prim["indices"] = place(
        encoded.ready ? std::move(*encoded.indices)
                      : encodeIndices(p.indices, p.mode == PrimitiveMode::Triangles, arena_, pointer + "/indices"));
  if (p.material >= 0) prim["material"] = p.material;
  if (p.mode != PrimitiveMode::Triangles) prim["mode"] = int(p.mode);
  if (!p.targets.empty()) {
    Json targets = Json::array();
    for (size_t t = 0; t < p.targets.size(); ++t) {
      Json target = Json::object();
      for (const Attribute& a : p.targets[t].attributes)
        target[a.semantic] = writeFloatAccessor(a.data, a.components, kArrayBuffer, a.semantic == "POSITION",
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
      attributes[a.semantic] = writeFloatAccessor(
          a.data, a.components, 0, false, pointer + "/extensions/EXT_mesh_gpu_instancing/attributes/" + a.semantic);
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
    sampler["output"] = writeFloatAccessor(s.output.data, s.output.components, 0, false, samplerPointer + "/output");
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

// Why pack: a view per accessor cost about 70 bytes of JSON each (200 with
// EXT_meshopt_compression, 407 views on the fixture) and restarted meshopt's
// attribute codec on every small stream. The vertex views the codec takes
// (place() records them) are laid end to end with no gap: each is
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
  // Only the layout changes: the bytes stay where they are (binaryPieces).
  size_t binSize = 0;
  std::vector<std::vector<std::span<const uint8_t>>> viewBytes;
  Json views = Json::array();
  std::vector<ViewCodec> codecs;
  std::vector<size_t> chunkOffset(bufferViews_.size());  // old view -> its offset in the new view
  for (const std::vector<size_t>& group : members) {
    const size_t start = align4(binSize);
    size_t length = 0;
    const Json& first = bufferViews_[group.front()];
    ViewCodec codec = codecs_[group.front()];
    codec.count = 0;
    std::vector<std::span<const uint8_t>>& bytes = viewBytes.emplace_back();
    for (size_t v : group) {
      chunkOffset[v] = length;
      for (std::span<const uint8_t> piece : viewBytes_[v]) {
        bytes.push_back(piece);
        length += piece.size();
      }
      codec.count += codecs_[v].count;
    }
    binSize = start + length;
    Json view;
    view["buffer"] = 0;
    if (start != 0) view["byteOffset"] = start;
    view["byteLength"] = length;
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
  viewBytes_ = std::move(viewBytes);
  binSize_ = binSize;
}

std::vector<std::span<const uint8_t>> DocumentBuilder::binaryPieces() const {
  if (compressed_) return {*compressed_};
  static constexpr uint8_t kZeros[4] = {};
  std::vector<std::span<const uint8_t>> pieces;
  size_t size = 0;
  for (const std::vector<std::span<const uint8_t>>& view : viewBytes_) {
    if (size % 4 != 0) {
      pieces.emplace_back(kZeros, 4 - size % 4);
      size = align4(size);
    }
    for (std::span<const uint8_t> piece : view) {
      if (piece.empty()) continue;
      pieces.push_back(piece);
      size += piece.size();
    }
  }
  return pieces;
}

void DocumentBuilder::compressViews() {
  std::vector<uint8_t> out;
  out.reserve(binSize_ / 2);
  std::vector<unsigned char> encoded;
  std::vector<uint32_t> indices;
  std::vector<uint8_t> gathered;  // a packed view's pieces, end to end
  for (size_t v = 0; v < bufferViews_.size(); ++v) {
    Json& view = bufferViews_[v];
    const size_t length = view["byteLength"].get<size_t>();
    const uint8_t* bytes = nullptr;
    if (viewBytes_[v].size() == 1) {
      bytes = viewBytes_[v].front().data();
    } else {
      gathered.clear();
      for (std::span<const uint8_t> piece : viewBytes_[v]) gathered.insert(gathered.end(), piece.begin(), piece.end());
      bytes = gathered.data();
    }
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
      encoded.resize(
          meshopt_encodeVertexBuffer(encoded.data(), encoded.size(), padded.data(), codec.count, codec.stride));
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
  owned_.push_back(std::move(out));
  compressed_ = owned_.back();
}

Json DocumentBuilder::build() {
  const Scene& s = scene_;
  std::vector<EncodedPrimitive> encoded = encodePrimitives();

  Json asset;
  asset["version"] = s.asset.version.empty() ? "2.0" : s.asset.version;
  asset["generator"] = options_.generator.empty() ? std::string("toonbake ") + TOONBAKE_VERSION : options_.generator;
  if (!s.asset.copyright.empty()) asset["copyright"] = s.asset.copyright;
  if (!s.asset.minVersion.empty()) asset["minVersion"] = s.asset.minVersion;
  putExtensionsAndExtras(asset, s.asset.extensions, s.asset.extras);

  // Binary data order: meshes, skins, animations, instancing, images.
  Json meshes = Json::array();
  size_t next = 0;  // into `encoded`
  for (size_t mi = 0; mi < s.meshes.size(); ++mi) {
    const Mesh& m = s.meshes[mi];
    Json mesh = Json::object();
    if (!m.name.empty()) mesh["name"] = m.name;
    Json primitives = Json::array();
    for (size_t pi = 0; pi < m.primitives.size(); ++pi)
      primitives.push_back(buildPrimitive(m.primitives[pi], std::move(encoded[next++]),
                                          fmt::format("/meshes/{}/primitives/{}", mi, pi)));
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
      image["bufferView"] = addView(im.data, 0);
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

  // Everything but asset and the extension lists, in output order, with
  // room for every member first (objectWithRoomFor).
  constexpr size_t kRootMembers = 24;
  Json body = objectWithRoomFor(kRootMembers);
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

  Json root = objectWithRoomFor(kRootMembers);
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
// .gltf the JSON text in `head` and the .bin file in `bin`. `bin` points into
// the scene and into `storage`.
struct EncodedParts {
  std::vector<uint8_t> head;
  std::vector<std::span<const uint8_t>> bin;
  BinaryStorage storage;
  std::vector<std::string> extensionsUsed, extensionsRequired;
};

std::vector<uint8_t> concatenate(const std::vector<std::span<const uint8_t>>& pieces) {
  size_t size = 0;
  for (std::span<const uint8_t> piece : pieces) size += piece.size();
  std::vector<uint8_t> out;
  out.reserve(size);
  for (std::span<const uint8_t> piece : pieces) out.insert(out.end(), piece.begin(), piece.end());
  return out;
}

EncodedParts encodeParts(const Scene& scene, OutputFormat format, const std::string& binFileName,
                         const WriteOptions& options) {
  DocumentBuilder builder(scene, options);
  Json root = builder.build();
  EncodedParts out;
  out.bin = builder.binaryPieces();
  out.storage = builder.takeStorage();
  const size_t binSize = builder.binarySize();
  for (auto [key, list] :
       {std::pair{"extensionsUsed", &out.extensionsUsed}, {"extensionsRequired", &out.extensionsRequired}})
    if (root.contains(key)) *list = root[key].get<std::vector<std::string>>();

  if (binSize != 0) {
    Json buffer;
    if (format == OutputFormat::Gltf) buffer["uri"] = percentEncode(binFileName);
    buffer["byteLength"] = binSize;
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
  const size_t binChunk = align4(binSize);
  const size_t total = 12 + 8 + json.size() + (binSize == 0 ? 0 : 8 + binChunk);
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
  if (binSize != 0) {
    appendU32(head, uint32_t(binChunk));
    appendU32(head, kGlbChunkBin);
    static constexpr uint8_t kZeros[4] = {};
    if (binChunk != binSize) out.bin.emplace_back(kZeros, binChunk - binSize);
  }
  return out;
}

}  // namespace

EncodedAsset encodeAsset(const Scene& scene, OutputFormat format, const std::string& binFileName,
                         const WriteOptions& options) {
  EncodedParts parts = encodeParts(scene, format, binFileName, options);
  EncodedAsset out;
  out.document = std::move(parts.head);
  if (format == OutputFormat::Gltf) {
    out.bin = concatenate(parts.bin);
  } else {
    const std::vector<uint8_t> bin = concatenate(parts.bin);
    out.document.insert(out.document.end(), bin.begin(), bin.end());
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
      std::vector<std::span<const uint8_t>> pieces{std::span<const uint8_t>(encoded.head)};
      pieces.insert(pieces.end(), encoded.bin.begin(), encoded.bin.end());
      StagedFile file(outPath, pieces);
      file.commit();
      if (options.hashFiles) {
        Sha256 hash;
        for (std::span<const uint8_t> piece : pieces) hash.update(piece);
        written.sha256 = {hash.hexDigest()};
      }
      return written;
    }
    // Stage both files before renaming either, so an I/O failure (disk full,
    // permissions) cannot leave a new .bin beside an old .gltf. If the .gltf's
    // rename still fails after the .bin's, the old .bin is put back, so the
    // old pair stays whole (it is kept under a hard link until then).
    StagedFile bin(binPath, encoded.bin);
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
  if (options.hashFiles) {
    Sha256 binHash;
    for (std::span<const uint8_t> piece : encoded.bin) binHash.update(piece);
    written.sha256 = {sha256Hex(encoded.head), binHash.hexDigest()};
  }
  return written;
}

}  // namespace toonbake
