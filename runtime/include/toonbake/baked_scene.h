// toonbake runtime: the baked file as a game would load it.
//
// loadBakedFile() opens a .glb (or .gltf + its .bin) written by `toonbake bake`
// and hands out GPU-ready data: float vertex streams and 16/32-bit index
// streams that point straight into the file's binary chunk when the stored
// layout is already tight little-endian float / uint (what the toonbake writer
// emits), converted copies only where it is not; toon materials
// (TOONBAKE_materials_toon), decoded RGBA8 textures, LOD tables
// (MSFT_lod + TOONBAKE_lod), instance transforms (EXT_mesh_gpu_instancing),
// cluster bounds (TOONBAKE_cluster), skins, morph targets, animations and the
// key light.
//
// Everything read is validated (accessor and bufferView ranges, counts, index
// values, finite numbers, graph shape). A hostile file is one LoadError naming
// the file and the JSON pointer, never a crash. Plain data, no Vulkan here.
#pragma once

#include <array>
#include <cstdint>
#include <cstring>
#include <deque>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace toonbake::rt {

using Vec3 = std::array<float, 3>;
using Mat4f = std::array<float, 16>;  // column-major
// Node transforms are double: a cluster 1e5 m from the origin is placed to
// the nanometre instead of to float's 8 mm there; the renderer subtracts the
// camera in double before anything becomes float (camera-relative rendering).
using Mat4d = std::array<double, 16>;  // column-major

class LoadError : public std::runtime_error {
 public:
  LoadError(const std::string& file, const std::string& pointer, const std::string& message)
      : std::runtime_error(file + ": " + (pointer.empty() ? "" : pointer + ": ") + message) {}
};

// `count` elements of `components` tightly packed 32-bit floats.
struct FloatStream {
  const uint8_t* bytes = nullptr;  // nullptr: absent
  uint32_t count = 0;
  uint32_t components = 0;
  // The stream as the file stores it when that is a normalized integer type
  // (KHR_mesh_quantization): the renderer may upload these bytes instead of
  // the floats and let the vertex fetch normalize them. storedType 0: float.
  const uint8_t* stored = nullptr;
  uint32_t storedStride = 0;
  uint16_t storedType = 0;  // glTF componentType

  bool present() const { return bytes != nullptr; }
  size_t byteSize() const { return size_t(count) * components * 4; }
  float at(size_t element, size_t component) const {
    float v;
    std::memcpy(&v, bytes + (element * components + component) * 4, 4);
    return v;
  }
};

// Triangle-list indices, 16 or 32 bits each. Absent (bytes == nullptr) means
// the primitive is drawn non-indexed.
struct IndexStream {
  const uint8_t* bytes = nullptr;
  uint32_t count = 0;
  uint32_t bytesPerIndex = 4;  // 2 or 4

  bool present() const { return bytes != nullptr; }
  size_t byteSize() const { return size_t(count) * bytesPerIndex; }
  uint32_t at(size_t i) const {
    if (bytesPerIndex == 2) {
      uint16_t v;
      std::memcpy(&v, bytes + i * 2, 2);
      return v;
    }
    uint32_t v;
    std::memcpy(&v, bytes + i * 4, 4);
    return v;
  }
};

struct MorphTargetStreams {
  FloatStream position, normal;  // displacements
};

struct Primitive {
  bool triangles = true;  // false: points/lines, loaded but not drawn
  uint32_t vertexCount = 0;
  FloatStream position, normal, texcoord0, outlineNormal, celNdotL, joints0, weights0;
  FloatStream color0;   // COLOR_0 as VEC4 (VEC3 gets alpha 1): multiplies lit, shade and alpha
  FloatStream toonRim;  // _TOON_RIM (VEC4: rim colour × strength, power) of material families
  IndexStream indices;
  int material = -1;
  std::vector<MorphTargetStreams> targets;
  Vec3 boundsMin{}, boundsMax{};  // POSITION min/max, measured

  uint32_t elementCount() const { return indices.present() ? indices.count : vertexCount; }
};

struct Mesh {
  std::string name;
  std::vector<Primitive> primitives;
  std::vector<float> weights;
};

// TOONBAKE_lod level (see the baked-file conventions in the top README).
struct LodLevel {
  int node = -1;  // levels[0] is the LOD0 node itself
  float switchDistance = 0;
  std::optional<float> vertexCelDistance;  // from this distance on: per-vertex cel
  std::string shading = "fragment";
};

struct Lod {
  Vec3 center{};  // node-local LOD0 bounding sphere
  float radius = 0;
  std::vector<LodLevel> levels;
};

struct Node {
  std::string name;
  int parent = -1;
  std::vector<int> children;
  std::array<double, 3> translation{0, 0, 0};
  std::array<float, 4> rotation{0, 0, 0, 1};
  std::array<float, 3> scale{1, 1, 1};
  bool hasMatrix = false;
  Mat4d matrix{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  int mesh = -1, skin = -1, light = -1;
  std::vector<float> weights;
  std::vector<Mat4f> instances;                      // EXT_mesh_gpu_instancing, local to the node; empty: not instanced
  std::optional<std::array<Vec3, 2>> clusterBounds;  // TOONBAKE_cluster AABB, node-local
  std::optional<Lod> lod;
  bool lodLevelOnly = false;  // referenced as a coarser level of another node
};

struct TextureSlot {
  int texture = -1;  // -1: none
  int texCoord = 0;
  float strength = 1;
  // KHR_texture_transform as two rows of the 2x3 matrix T * R * S (identity when absent).
  std::array<float, 6> uvTransform = {1, 0, 0, 0, 1, 0};
};

enum class AlphaMode : uint8_t { Opaque, Mask, Blend };
enum class OutlineMode : uint8_t { None, Screen, Hull };

// TOONBAKE_materials_toon (schema: docs/extensions/TOONBAKE_materials_toon.schema.json).
// Materials without it get the PBR conversion's defaults from their base colour.
struct ToonMaterial {
  std::string name;
  bool fromExtension = false;
  bool unlit = false;
  std::array<float, 4> baseColor{1, 1, 1, 1};
  TextureSlot baseColorTexture, shadeTexture, shadeOcclusionTexture, emissiveTexture;
  Vec3 shadeColor{0.6f, 0.55f, 0.75f};
  int bands = 3;
  float bandSoftness = 0, bandShift = 0, ambientFloor = 0.1f;
  Vec3 rimColor{1, 1, 1};
  float rimPower = 8, rimStrength = 0, rimLift = 0, rimLightingMix = 0;
  bool rimFromVertex = false;  // rim.vertexAttribute == "_TOON_RIM"
  std::array<float, 4> rimVertexScale = {1, 1, 1, 1};  // rim.vertexAttributeScale
  // rim.paletteTexture (material families' palettes): rim colour x strength (rgb) and
  // power (a) sampled from the base colour texture at TEXCOORD_0 + offset.
  bool rimFromTexture = false;
  std::array<float, 2> rimTextureOffset = {0, 0};      // rim.paletteOffset
  std::array<float, 4> rimTextureScale = {1, 1, 1, 1};  // rim.paletteScale
  OutlineMode outlineMode = OutlineMode::None;
  float outlineWidth = 0;
  bool outlineWidthInScreen = false;  // hull: width is a fraction of screen height (outline.widthSpace "screen")
  Vec3 outlineColor{0, 0, 0};
  Vec3 emissive{0, 0, 0};
  float emissiveStrength = 1;
  AlphaMode alphaMode = AlphaMode::Opaque;
  float alphaCutoff = 0.5f;
  bool doubleSided = false;
};

struct Image {
  uint32_t width = 0, height = 0;
  std::vector<uint8_t> rgba;  // decoded, 4 bytes a pixel
};

struct Sampler {
  int magFilter = -1, minFilter = -1, wrapS = 10497, wrapT = 10497;
};

struct Texture {
  int image = -1;
  int sampler = -1;
};

struct Skin {
  std::vector<int> joints;
  std::vector<Mat4f> inverseBindMatrices;  // one per joint (identity when absent)
};

struct AnimationChannel {
  int node = -1;
  enum class Path : uint8_t { Translation, Rotation, Scale, Weights } path = Path::Translation;
  std::vector<float> times;
  std::vector<float> values;  // components per key (x3 for CUBICSPLINE)
  uint32_t components = 0;
  enum class Interpolation : uint8_t { Linear, Step, CubicSpline } interpolation = Interpolation::Linear;
};

struct Animation {
  std::string name;
  std::vector<AnimationChannel> channels;
};

struct DirectionalLight {
  Vec3 color{1, 1, 1};
  float intensity = 1;
};

// TOONBAKE_gpu_driven (root): the file was baked for GPU-driven frames
// (`bake --target gpu-driven`); what that renderer will bind.
struct GpuDrawTable {
  uint32_t objects = 0;         // drawn node instances
  uint32_t textures = 0;        // distinct (image, sampler) pairs the materials sample
  uint32_t materialGroups = 0;  // pipelines by alpha mode, double-sidedness, textured
};

struct BakedScene {
  std::filesystem::path file;
  std::optional<GpuDrawTable> gpuDrawTable;
  std::vector<Node> nodes;
  std::vector<int> roots;  // the drawn scene: `scene`, else scene 0
  std::vector<Mesh> meshes;
  std::vector<ToonMaterial> materials;
  std::vector<Texture> textures;
  std::vector<Sampler> samplers;
  std::vector<Image> images;
  std::vector<Skin> skins;
  std::vector<Animation> animations;
  std::vector<std::optional<DirectionalLight>> lights;  // KHR_lights_punctual; only directional kept

  // Storage the streams point into: the binary buffers, then converted copies.
  std::vector<std::vector<uint8_t>> buffers;
  std::deque<std::vector<uint8_t>> converted;
};

struct LoadOptions {
  bool decodeImages = true;
  uint64_t maxImagePixels = 1ull << 26;  // refuse larger textures (64 Mpixel)
};

// Throws LoadError (file: /json/pointer: message) for anything it cannot use.
BakedScene loadBakedFile(const std::filesystem::path& file, const LoadOptions& options = {});

// --- transforms (scene_math.cpp)
Mat4f multiply(const Mat4f& a, const Mat4f& b);
Mat4d multiply(const Mat4d& a, const Mat4d& b);
Mat4d multiply(const Mat4d& a, const Mat4f& b);
Mat4f toFloat(const Mat4d& m);
Mat4d localMatrix(const Node& node);
Mat4d trsMatrix(const std::array<double, 3>& t, const std::array<float, 4>& r, const std::array<float, 3>& s);
// World matrices for every node (parents first); level-only nodes get the world
// matrix of their LOD0 node's parent chain, as the LOD convention says.
std::vector<Mat4d> worldMatrices(const BakedScene& scene);
Vec3 transformPoint(const Mat4f& m, const Vec3& p);
Vec3 transformPoint(const Mat4d& m, const Vec3& p);  // in double, rounded once

// Local-space AABB of what a node draws: TOONBAKE_cluster bounds when present,
// else the union of its primitives' POSITION bounds, grown by its instances.
// False when the node draws nothing.
bool nodeLocalBounds(const BakedScene& scene, int node, Vec3& min, Vec3& max);

// The nodes the renderer draws, parents before children: reachable from the
// roots, with a mesh; MSFT_lod coarser levels are not listed (they are chosen
// per frame through Node::lod).
std::vector<int> drawnNodes(const BakedScene& scene);

// Animates the node TRS and weights of `scene` to time t (seconds) with
// animation `index`: linear / step / cubic spline, times clamped.
void applyAnimation(BakedScene& scene, int index, float t);

}  // namespace toonbake::rt
