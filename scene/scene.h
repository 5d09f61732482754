// The one in-memory model every toonbake pass reads and writes.
//
// Plain structs, no behaviour beyond small lookups (in the spirit of gltfpack's
// gltfpack.h). The loader fills it from glTF, the writer turns it back into
// glTF; no tinygltf type appears here. Geometry is always dequantized float so
// passes never care how the source stored it; `sourceType`/`sourceNormalized`
// remember the original encoding (informational). How the writer stores a
// stream is `encoding`, which only the quantize pass (mesh/quantize_streams.h)
// sets, after snapping `data` to that encoding's grid.
//
// Index fields use -1 for "absent". JSON values (`extensions`, `extras`) are
// kept verbatim, in source key order; a null Json means "absent".
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace toonbake {

using Json = nlohmann::ordered_json;

// An empty JSON object with room for `members`. An ordered_json object grows
// as a vector of (const key, value) pairs, which the vector copies, not
// moves, when it grows: every member added so far, deep. Objects that take
// large members (a document's root) reserve first.
inline Json objectWithRoomFor(size_t members) {
  Json object = Json::object();
  object.get_ref<Json::object_t&>().reserve(members);
  return object;
}
using Mat4 = std::array<double, 16>;  // column-major, as glTF stores it

inline constexpr Mat4 kIdentity = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

enum class ComponentType : uint16_t {
  Byte = 5120,
  UnsignedByte = 5121,
  Short = 5122,
  UnsignedShort = 5123,
  UnsignedInt = 5125,
  Float = 5126,
};

// One named stream of per-vertex (or per-key, per-instance) values.
struct Attribute {
  std::string semantic;     // "POSITION", "TEXCOORD_0", "_OUTLINE_NORMAL", ...
  int components = 0;       // 1..4 for SCALAR..VEC4; 4/9/16 for MAT2/3/4
  std::vector<float> data;  // count * components values, dequantized
  ComponentType sourceType = ComponentType::Float;
  bool sourceNormalized = false;
  // What the writer stores: Float, or an integer type whose values `data`
  // already holds exactly (q / max for normalized, q otherwise), so writing
  // loses nothing more. JOINTS_n are written as integers whatever this says.
  ComponentType encoding = ComponentType::Float;
  bool encodingNormalized = false;

  size_t count() const { return components > 0 ? data.size() / size_t(components) : 0; }
};

// Triangle strips and fans are turned into lists by the loader, so they never
// appear here. Points and lines are kept as they are.
enum class PrimitiveMode : int {
  Points = 0,
  Lines = 1,
  LineLoop = 2,
  LineStrip = 3,
  Triangles = 4,
};

struct MorphTarget {
  std::vector<Attribute> attributes;  // displacements: POSITION, NORMAL, TANGENT, ...
};

struct Primitive {
  PrimitiveMode mode = PrimitiveMode::Triangles;
  std::vector<Attribute> attributes;  // source order
  bool hasIndices = false;
  std::vector<uint32_t> indices;
  int material = -1;
  std::vector<MorphTarget> targets;
  Json extensions;  // verbatim (e.g. KHR_materials_variants); decoded ones removed
  Json extras;

  const Attribute* find(std::string_view semantic) const {
    for (const Attribute& a : attributes)
      if (a.semantic == semantic) return &a;
    return nullptr;
  }
  Attribute* find(std::string_view semantic) {
    for (Attribute& a : attributes)
      if (a.semantic == semantic) return &a;
    return nullptr;
  }
  size_t vertexCount() const { return attributes.empty() ? 0 : attributes.front().count(); }
  // Elements drawn: indices if indexed, vertices otherwise.
  size_t elementCount() const { return hasIndices ? indices.size() : vertexCount(); }
};

struct Mesh {
  std::string name;
  std::vector<Primitive> primitives;
  std::vector<float> weights;  // default morph weights
  Json extensions;
  Json extras;
};

struct Node {
  std::string name;
  int parent = -1;
  std::vector<int> children;

  // Local transform: a matrix when the source gave one, TRS otherwise.
  bool hasMatrix = false;
  Mat4 matrix = kIdentity;
  std::array<double, 3> translation = {0, 0, 0};
  std::array<double, 4> rotation = {0, 0, 0, 1};  // x, y, z, w
  std::array<double, 3> scale = {1, 1, 1};

  Mat4 world = kIdentity;  // filled by computeWorldTransforms()

  int mesh = -1;
  int skin = -1;
  int camera = -1;
  int light = -1;  // KHR_lights_punctual, modelled because passes use it
  std::vector<float> weights;

  // EXT_mesh_gpu_instancing: per-instance TRANSLATION / ROTATION / SCALE / _*.
  // Empty when the node is not instanced.
  std::vector<Attribute> instanceAttributes;

  Json extensions;  // verbatim, minus the modelled ones above
  Json extras;
};

struct TextureRef {
  int texture = -1;  // -1: no texture
  int texCoord = 0;
  float scale = 1.0f;  // normalTexture.scale or occlusionTexture.strength
  Json extensions;     // e.g. KHR_texture_transform
  Json extras;
};

enum class AlphaMode { Opaque, Mask, Blend };

struct Material {
  std::string name;
  std::array<float, 4> baseColorFactor = {1, 1, 1, 1};
  TextureRef baseColorTexture;
  float metallicFactor = 1.0f;
  float roughnessFactor = 1.0f;
  TextureRef metallicRoughnessTexture;
  Json pbrExtensions;  // extensions / extras of pbrMetallicRoughness itself
  Json pbrExtras;
  bool hasPbr = true;  // false when the source had no pbrMetallicRoughness object
  TextureRef normalTexture;
  TextureRef occlusionTexture;
  TextureRef emissiveTexture;
  std::array<float, 3> emissiveFactor = {0, 0, 0};
  AlphaMode alphaMode = AlphaMode::Opaque;
  float alphaCutoff = 0.5f;
  bool doubleSided = false;
  Json extensions;  // KHR_materials_*, VRMC_materials_mtoon, ... verbatim
  Json extras;

  // The five core texture slots, for code that treats them alike.
  std::array<TextureRef*, 5> textureRefs() {
    return {&baseColorTexture, &metallicRoughnessTexture, &normalTexture, &occlusionTexture, &emissiveTexture};
  }
  std::array<const TextureRef*, 5> textureRefs() const {
    return {&baseColorTexture, &metallicRoughnessTexture, &normalTexture, &occlusionTexture, &emissiveTexture};
  }
};

struct Sampler {
  std::string name;
  int magFilter = -1;  // -1: absent
  int minFilter = -1;
  int wrapS = 10497;  // REPEAT
  int wrapT = 10497;
  Json extensions;
  Json extras;
};

struct Image {
  std::string name;
  std::string mimeType;       // "image/png", ... (sniffed when the source omits it)
  std::string uri;            // original relative URI, informational; empty if embedded
  std::vector<uint8_t> data;  // the encoded file bytes
  Json extensions;
  Json extras;
};

struct Texture {
  std::string name;
  int sampler = -1;
  int source = -1;
  Json extensions;  // e.g. EXT_texture_webp (its "source" is an image index)
  Json extras;
};

struct Skin {
  std::string name;
  std::vector<int> joints;
  int skeleton = -1;
  std::vector<float> inverseBindMatrices;  // 16 per joint; empty means identity
  Json extensions;
  Json extras;
};

struct AnimationSampler {
  std::vector<float> input;  // key times, seconds
  Attribute output;          // semantic unused; components per key value
  std::string interpolation = "LINEAR";
  Json extensions;
  Json extras;
};

struct AnimationChannel {
  int sampler = -1;
  int node = -1;     // -1 when absent (e.g. KHR_animation_pointer)
  std::string path;  // "translation", "rotation", "scale", "weights", "pointer"
  Json targetExtensions;
  Json targetExtras;
  Json extensions;
  Json extras;
};

struct Animation {
  std::string name;
  std::vector<AnimationChannel> channels;
  std::vector<AnimationSampler> samplers;
  Json extensions;
  Json extras;
};

struct Camera {
  std::string name;
  bool perspective = true;
  // perspective
  double aspectRatio = 0;  // 0: absent
  double yfov = 0;
  // orthographic
  double xmag = 0, ymag = 0;
  double znear = 0;
  double zfar = 0;  // 0: absent (infinite, perspective only)
  Json extensions;
  Json extras;
};

struct Light {
  std::string name;
  std::string type = "directional";  // "directional", "point", "spot"
  std::array<float, 3> color = {1, 1, 1};
  float intensity = 1.0f;
  float range = 0;  // 0: absent (infinite)
  float innerConeAngle = 0;
  float outerConeAngle = 0.7853981634f;
  Json extensions;
  Json extras;
};

struct SceneRoot {
  std::string name;
  std::vector<int> nodes;
  Json extensions;
  Json extras;
};

struct Asset {
  std::string version = "2.0";
  std::string minVersion;
  std::string generator;
  std::string copyright;
  Json extensions;
  Json extras;
};

struct Scene {
  Asset asset;
  std::vector<Node> nodes;
  std::vector<Mesh> meshes;
  std::vector<Material> materials;
  std::vector<Texture> textures;
  std::vector<Image> images;
  std::vector<Sampler> samplers;
  std::vector<Skin> skins;
  std::vector<Animation> animations;
  std::vector<Camera> cameras;
  std::vector<Light> lights;
  std::vector<SceneRoot> scenes;
  int defaultScene = -1;  // the root "scene" property; -1 when absent

  // As declared by the source, for reporting. The writer recomputes both from
  // what it actually emits.
  std::vector<std::string> extensionsUsed;
  std::vector<std::string> extensionsRequired;

  Json extensions;  // root-level, verbatim, minus modelled ones (KHR_lights_punctual)
  Json extras;
};

}  // namespace toonbake
