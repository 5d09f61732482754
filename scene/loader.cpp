#include "scene/loader.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <set>

#include "scene/accessors.h"
#include "scene/binary_data.h"
#include "scene/draco_decode.h"
#include "scene/file_access.h"
#include "scene/glb_container.h"
#include "scene/image_type.h"
#include "scene/json_fields.h"
#include "scene/parallel_for.h"
#include "scene/parse_json_document.h"
#include "scene/primitive_topology.h"
#include "scene/scene_ops.h"

namespace toonbake {

namespace fs = std::filesystem;

bool isSupportedRequiredExtension(const std::string& name) {
  // Decoded by the loader, or modelled in the Scene, or kept verbatim with a
  // meaning the bake does not change (materials, textures, images).
  static const std::set<std::string> kSupported = {"KHR_draco_mesh_compression",
                                                   "EXT_meshopt_compression",
                                                   "KHR_meshopt_compression",
                                                   "KHR_mesh_quantization",
                                                   "KHR_lights_punctual",
                                                   "EXT_mesh_gpu_instancing",
                                                   "KHR_texture_transform",
                                                   "KHR_texture_basisu",
                                                   "EXT_texture_webp",
                                                   "EXT_texture_avif",
                                                   "KHR_materials_unlit",
                                                   "KHR_materials_emissive_strength",
                                                   "KHR_materials_ior",
                                                   "KHR_materials_specular",
                                                   "KHR_materials_transmission",
                                                   "KHR_materials_volume",
                                                   "KHR_materials_clearcoat",
                                                   "KHR_materials_sheen",
                                                   "KHR_materials_iridescence",
                                                   "KHR_materials_anisotropy",
                                                   "KHR_materials_dispersion",
                                                   "KHR_materials_variants",
                                                   "KHR_materials_pbrSpecularGlossiness",
                                                   "MSFT_lod",
                                                   "MSFT_texture_dds"};
  return kSupported.count(name) != 0;
}

namespace {

// Extensions the loader consumes; the writer re-emits what still applies.
bool isConsumedExtension(const std::string& name) {
  return name == "KHR_draco_mesh_compression" || name == "EXT_meshopt_compression" ||
         name == "KHR_meshopt_compression" || name == "KHR_mesh_quantization";
}

// Unknown extensions are kept verbatim, but one that points into buffer views
// or accessors would dangle after the writer re-lays out the binary data.
bool referencesBinaryLayout(const Json& v) {
  if (v.is_object()) {
    for (auto it = v.begin(); it != v.end(); ++it) {
      if (it.key() == "bufferView" || it.key() == "accessor" || it.key() == "accessors") return true;
      if (referencesBinaryLayout(it.value())) return true;
    }
  } else if (v.is_array()) {
    for (const Json& e : v)
      if (referencesBinaryLayout(e)) return true;
  }
  return false;
}

// JSON nesting depth bound, checked on the raw text before parsing so that a
// hostile document cannot exhaust the stack in later recursive walks.
void checkNesting(const JsonContext& c, std::string_view text) {
  int depth = 0;
  bool inString = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    if (inString) {
      if (ch == '\\') ++i;
      else if (ch == '"') inString = false;
    } else if (ch == '"') {
      inString = true;
    } else if (ch == '{' || ch == '[') {
      if (++depth > 128) c.fail("", "JSON nesting deeper than 128 levels");
    } else if (ch == '}' || ch == ']') {
      --depth;
    }
  }
}

class Loader {
 public:
  Loader(const JsonContext& c, const Json& doc, const fs::path& assetDir, const BinaryData& data,
         const Accessors& accessors, LoadReport& report, const LoadOptions& options)
      : c_(c), doc_(doc), assetDir_(assetDir), data_(data), acc_(accessors), report_(report), options_(options) {}

  Scene run();

 private:
  Json keptExtensions(const Json& object, const std::string& pointer, std::initializer_list<const char*> modelled = {});
  TextureRef readTextureRef(const Json& object, const std::string& pointer, const char* key, const char* scaleKey);
  void readAsset(Scene& s);
  void readSamplers(Scene& s);
  void readImages(Scene& s);
  void readTextures(Scene& s);
  void readMaterials(Scene& s);
  void readMeshes(Scene& s);
  Mesh readMesh(const Json& j, const std::string& p);
  Primitive readPrimitive(const Json& pj, const std::string& p);
  void checkAttributeFormat(const std::string& semantic, int accessor, const std::string& p);
  void readSkins(Scene& s);
  void readCameras(Scene& s);
  void readLights(Scene& s);
  void readNodes(Scene& s);
  void readScenes(Scene& s);
  void readAnimations(Scene& s);
  size_t count(const char* key) const { return readArray(c_, doc_, "", key).size(); }
  // A morph weight: a number a float can hold.
  float readWeight(const Json& array, const std::string& pointer, size_t k) const {
    const Json& v = array[k];
    if (!v.is_number() || !std::isfinite(v.get<double>()) || std::fabs(v.get<double>()) > 3.4e38)
      c_.fail(childPointer(pointer, k), "must be a finite number");
    return v.get<float>();
  }

  const JsonContext& c_;
  const Json& doc_;
  const fs::path& assetDir_;
  const BinaryData& data_;
  const Accessors& acc_;
  LoadReport& report_;
  const LoadOptions& options_;
  bool quantized_ = false;
};

Json Loader::keptExtensions(const Json& object, const std::string& pointer,
                            std::initializer_list<const char*> modelled) {
  Json ext = readExtensions(c_, object, pointer);
  if (ext.is_null()) return ext;
  Json kept = Json::object();
  for (auto it = ext.begin(); it != ext.end(); ++it) {
    const std::string& name = it.key();
    bool skip = isConsumedExtension(name);
    for (const char* m : modelled)
      if (name == m) skip = true;
    if (skip) continue;
    if (referencesBinaryLayout(it.value())) {
      const auto& req = doc_.contains("extensionsRequired") ? doc_["extensionsRequired"] : Json::array();
      if (std::find(req.begin(), req.end(), Json(name)) != req.end())
        c_.fail(childPointer(childPointer(pointer, "extensions"), name),
                "required extension references buffer data toonbake cannot carry over");
      report_.warnings.push_back(childPointer(childPointer(pointer, "extensions"), name) +
                                 ": dropped (it references accessors or buffer views)");
      continue;
    }
    kept[name] = it.value();
  }
  return kept.empty() ? Json() : kept;
}

TextureRef Loader::readTextureRef(const Json& object, const std::string& pointer, const char* key,
                                  const char* scaleKey) {
  TextureRef ref;
  const Json* t = findMember(object, key);
  if (!t) return ref;
  const std::string p = childPointer(pointer, key);
  requireObject(c_, *t, p);
  ref.texture = readIndex(c_, *t, p, "index", count("textures"), "texture", true);
  ref.texCoord = int(readUnsigned(c_, *t, p, "texCoord", 0));
  if (ref.texCoord > 31) c_.fail(childPointer(p, "texCoord"), "texCoord set out of range");
  if (scaleKey) ref.scale = float(readNumber(c_, *t, p, scaleKey, 1.0, -1e30, 1e30));
  ref.extensions = keptExtensions(*t, p);
  ref.extras = readExtras(*t);
  return ref;
}

void Loader::readAsset(Scene& s) {
  const Json* a = findMember(doc_, "asset");
  if (!a) c_.fail("", "missing required property 'asset'");
  requireObject(c_, *a, "/asset");
  s.asset.version = readString(c_, *a, "/asset", "version", "", true);
  auto major = [](const std::string& v) -> int {
    const size_t dot = v.find('.');
    if (dot == std::string::npos || dot == 0 || dot + 1 >= v.size()) return -1;
    for (size_t i = 0; i < v.size(); ++i)
      if (i != dot && !std::isdigit(static_cast<unsigned char>(v[i]))) return -1;
    return std::atoi(v.substr(0, dot).c_str());
  };
  if (major(s.asset.version) < 0) c_.fail("/asset/version", "'" + s.asset.version + "' is not a MAJOR.MINOR version");
  if (major(s.asset.version) != 2)
    c_.fail("/asset/version", "glTF " + s.asset.version + " is not supported (only 2.x)");
  s.asset.minVersion = readString(c_, *a, "/asset", "minVersion");
  if (!s.asset.minVersion.empty()) {
    if (major(s.asset.minVersion) < 0) c_.fail("/asset/minVersion", "is not a MAJOR.MINOR version");
    if (major(s.asset.minVersion) != 2)
      c_.fail("/asset/minVersion", "requires glTF " + s.asset.minVersion + "; toonbake reads 2.x");
    if (s.asset.minVersion > s.asset.version && s.asset.minVersion.size() >= s.asset.version.size())
      c_.fail("/asset/minVersion", "minVersion " + s.asset.minVersion + " is greater than version " + s.asset.version);
  }
  s.asset.generator = readString(c_, *a, "/asset", "generator");
  s.asset.copyright = readString(c_, *a, "/asset", "copyright");
  s.asset.extensions = keptExtensions(*a, "/asset");
  s.asset.extras = readExtras(*a);

  auto readNames = [&](const char* key, std::vector<std::string>& out) {
    const Json& list = readArray(c_, doc_, "", key);
    for (size_t i = 0; i < list.size(); ++i) {
      if (!list[i].is_string()) c_.fail(childPointer(std::string("/") + key, i), "must be a string");
      out.push_back(list[i].get<std::string>());
    }
  };
  readNames("extensionsUsed", s.extensionsUsed);
  readNames("extensionsRequired", s.extensionsRequired);
  for (size_t i = 0; i < s.extensionsRequired.size(); ++i)
    if (!isSupportedRequiredExtension(s.extensionsRequired[i]))
      c_.fail(childPointer("/extensionsRequired", i),
              "required extension " + s.extensionsRequired[i] + " is not supported");
  quantized_ =
      std::find(s.extensionsUsed.begin(), s.extensionsUsed.end(), "KHR_mesh_quantization") != s.extensionsUsed.end();
  report_.usedQuantization = quantized_;
  s.extensions = keptExtensions(doc_, "", {"KHR_lights_punctual"});
  s.extras = readExtras(doc_);
}

void Loader::readSamplers(Scene& s) {
  const Json& list = readArray(c_, doc_, "", "samplers");
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string p = childPointer("/samplers", i);
    requireObject(c_, list[i], p);
    Sampler out;
    out.name = readString(c_, list[i], p, "name");
    out.magFilter = readEnum(c_, list[i], p, "magFilter", -1, {9728, 9729});
    out.minFilter = readEnum(c_, list[i], p, "minFilter", -1, {9728, 9729, 9984, 9985, 9986, 9987});
    out.wrapS = readEnum(c_, list[i], p, "wrapS", 10497, {33071, 33648, 10497});
    out.wrapT = readEnum(c_, list[i], p, "wrapT", 10497, {33071, 33648, 10497});
    out.extensions = keptExtensions(list[i], p);
    out.extras = readExtras(list[i]);
    s.samplers.push_back(std::move(out));
  }
}

void Loader::readImages(Scene& s) {
  const Json& list = readArray(c_, doc_, "", "images");
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string p = childPointer("/images", i);
    const Json& j = list[i];
    requireObject(c_, j, p);
    Image img;
    img.name = readString(c_, j, p, "name");
    img.mimeType = readString(c_, j, p, "mimeType");
    const int view = readIndex(c_, j, p, "bufferView", data_.views.size(), "bufferView");
    const Json* uri = findMember(j, "uri");
    if ((view >= 0) == (uri != nullptr)) c_.fail(p, "an image needs exactly one of 'uri' and 'bufferView'");
    if (view >= 0) {
      if (img.mimeType.empty()) c_.fail(p, "an image in a bufferView needs a mimeType");
      const BufferViewData& v = data_.views[size_t(view)];
      if (!v.hasData) c_.fail(childPointer(p, "bufferView"), "refers to a buffer without data");
      img.data.assign(v.bytes.begin(), v.bytes.end());
    } else {
      if (!uri->is_string()) c_.fail(childPointer(p, "uri"), "must be a string");
      const std::string u = uri->get<std::string>();
      if (isDataUri(u)) {
        DataUri d = decodeDataUri(u, c_.file, childPointer(p, "uri"));
        static const std::set<std::string> kImageTypes = {"image/png",  "image/jpeg", "image/webp",
                                                          "image/ktx2", "image/avif", "image/vnd-ms.dds"};
        if (!kImageTypes.count(d.mimeType))
          c_.fail(childPointer(p, "uri"), "data URI media type '" + d.mimeType + "' is not an image type");
        if (img.mimeType.empty()) img.mimeType = d.mimeType;
        img.data = std::move(d.bytes);
      } else {
        img.uri = u;
        const fs::path path = resolveAssetUri(assetDir_, u, c_.file, childPointer(p, "uri"));
        std::error_code ec;
        if (options_.allowMissingImages && !fs::exists(path, ec)) {
          report_.warnings.push_back(childPointer(p, "uri") + ": image file " + u + " is missing");
        } else {
          const ByteVector file = readResolvedAssetFile(path, c_.file, childPointer(p, "uri"));
          img.data.assign(file.begin(), file.end());
        }
      }
    }
    const std::string sniffed = sniffImageType(img.data);
    if (img.mimeType.empty()) img.mimeType = sniffed;
    // Unrecognised bytes without a mimeType are kept as they are (the validator only warns).
    img.extensions = keptExtensions(j, p);
    img.extras = readExtras(j);
    s.images.push_back(std::move(img));
  }
}

void Loader::readTextures(Scene& s) {
  const Json& list = readArray(c_, doc_, "", "textures");
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string p = childPointer("/textures", i);
    requireObject(c_, list[i], p);
    Texture t;
    t.name = readString(c_, list[i], p, "name");
    t.sampler = readIndex(c_, list[i], p, "sampler", s.samplers.size(), "sampler");
    t.source = readIndex(c_, list[i], p, "source", s.images.size(), "image");
    t.extensions = keptExtensions(list[i], p);
    // Image sources inside texture extensions (EXT_texture_webp, KHR_texture_basisu) must be valid too.
    if (t.extensions.is_object())
      for (auto it = t.extensions.begin(); it != t.extensions.end(); ++it)
        if (it.value().is_object() && it.value().contains("source"))
          readIndex(c_, it.value(), childPointer(childPointer(p, "extensions"), it.key()), "source", s.images.size(),
                    "image");
    t.extras = readExtras(list[i]);
    s.textures.push_back(std::move(t));
  }
}

void Loader::readMaterials(Scene& s) {
  const Json& list = readArray(c_, doc_, "", "materials");
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string p = childPointer("/materials", i);
    const Json& j = list[i];
    requireObject(c_, j, p);
    Material m;
    m.name = readString(c_, j, p, "name");
    if (const Json* pbr = findMember(j, "pbrMetallicRoughness")) {
      const std::string pp = childPointer(p, "pbrMetallicRoughness");
      requireObject(c_, *pbr, pp);
      const auto f = readNumbers<4>(c_, *pbr, pp, "baseColorFactor", {1, 1, 1, 1});
      for (int k = 0; k < 4; ++k) {
        if (f[size_t(k)] < 0 || f[size_t(k)] > 1)
          c_.fail(childPointer(childPointer(pp, "baseColorFactor"), size_t(k)), "must be in [0, 1]");
        m.baseColorFactor[size_t(k)] = float(f[size_t(k)]);
      }
      m.baseColorTexture = readTextureRef(*pbr, pp, "baseColorTexture", nullptr);
      m.metallicFactor = float(readNumber(c_, *pbr, pp, "metallicFactor", 1, 0, 1));
      m.roughnessFactor = float(readNumber(c_, *pbr, pp, "roughnessFactor", 1, 0, 1));
      m.metallicRoughnessTexture = readTextureRef(*pbr, pp, "metallicRoughnessTexture", nullptr);
      m.pbrExtensions = keptExtensions(*pbr, pp);
      m.pbrExtras = readExtras(*pbr);
    } else {
      m.hasPbr = false;
    }
    m.normalTexture = readTextureRef(j, p, "normalTexture", "scale");
    m.occlusionTexture = readTextureRef(j, p, "occlusionTexture", "strength");
    m.emissiveTexture = readTextureRef(j, p, "emissiveTexture", nullptr);
    const auto e = readNumbers<3>(c_, j, p, "emissiveFactor", {0, 0, 0});
    for (int k = 0; k < 3; ++k) {
      if (e[size_t(k)] < 0 || e[size_t(k)] > 1)
        c_.fail(childPointer(childPointer(p, "emissiveFactor"), size_t(k)), "must be in [0, 1]");
      m.emissiveFactor[size_t(k)] = float(e[size_t(k)]);
    }
    const std::string mode = readString(c_, j, p, "alphaMode", "OPAQUE");
    if (mode == "OPAQUE") m.alphaMode = AlphaMode::Opaque;
    else if (mode == "MASK") m.alphaMode = AlphaMode::Mask;
    else if (mode == "BLEND") m.alphaMode = AlphaMode::Blend;
    else c_.fail(childPointer(p, "alphaMode"), "must be OPAQUE, MASK or BLEND");
    m.alphaCutoff = float(readNumber(c_, j, p, "alphaCutoff", 0.5, 0, 1e30));
    m.doubleSided = readBool(c_, j, p, "doubleSided", false);
    m.extensions = keptExtensions(j, p);
    m.extras = readExtras(j);
    s.materials.push_back(std::move(m));
  }
}

bool isIntegerType(int ct) { return ct != 5126; }

void Loader::checkAttributeFormat(const std::string& semantic, int accessor, const std::string& p) {
  const AccessorInfo& a = acc_.info(accessor);
  const int ct = a.componentType;
  const bool norm = a.normalized;
  auto bad = [&](const char* expected) {
    c_.fail(p, semantic + " accessor " + std::to_string(accessor) + " is " + a.type + " of component type " +
                   std::to_string(ct) + (norm ? " normalized" : "") + "; expected " + expected);
  };
  auto is = [&](const char* type) { return a.type == type; };
  const bool q = quantized_;
  if (semantic == "POSITION") {
    if (!is("VEC3") || (ct != 5126 && !(q && ct != 5125))) bad(q ? "VEC3 float or 8/16-bit integers" : "VEC3 float");
  } else if (semantic == "NORMAL") {
    if (!is("VEC3") || (ct != 5126 && !(q && norm && (ct == 5120 || ct == 5122)))) bad("VEC3 float");
  } else if (semantic == "TANGENT") {
    if (!is("VEC4") || (ct != 5126 && !(q && norm && (ct == 5120 || ct == 5122)))) bad("VEC4 float");
  } else if (semantic.rfind("TEXCOORD_", 0) == 0) {
    const bool ok = ct == 5126 || (norm && (ct == 5121 || ct == 5123)) || (q && ct != 5125);
    if (!is("VEC2") || !ok) bad("VEC2 float or normalized unsigned byte/short");
  } else if (semantic.rfind("COLOR_", 0) == 0) {
    const bool ok = ct == 5126 || (norm && (ct == 5121 || ct == 5123)) || (q && norm && (ct == 5120 || ct == 5122));
    if (!(is("VEC3") || is("VEC4")) || !ok) bad("VEC3/VEC4 float or normalized unsigned byte/short");
  } else if (semantic.rfind("JOINTS_", 0) == 0) {
    if (!is("VEC4") || (ct != 5121 && ct != 5123) || norm) bad("VEC4 unsigned byte/short");
  } else if (semantic.rfind("WEIGHTS_", 0) == 0) {
    const bool ok = ct == 5126 || (norm && (ct == 5121 || ct == 5123)) || (q && norm && (ct == 5120 || ct == 5122));
    if (!is("VEC4") || !ok) bad("VEC4 float or normalized unsigned byte/short");
  } else if (semantic.empty() || semantic[0] != '_') {
    c_.fail(p, "unknown attribute semantic '" + semantic + "' (application-specific ones start with '_')");
  }
  (void)isIntegerType;
}

Primitive Loader::readPrimitive(const Json& pj, const std::string& p) {
  requireObject(c_, pj, p);
  Primitive prim;
  const int mode = readEnum(c_, pj, p, "mode", 4, {0, 1, 2, 3, 4, 5, 6});
  prim.material = readIndex(c_, pj, p, "material", count("materials"), "material");
  const Json* attrs = findMember(pj, "attributes");
  if (!attrs) c_.fail(p, "missing required property 'attributes'");
  const std::string ap = childPointer(p, "attributes");
  if (!attrs->is_object() || attrs->empty()) c_.fail(ap, "must be a non-empty object");
  uint64_t vertexCount = 0;
  bool first = true;
  std::vector<std::pair<std::string, int>> checked;  // semantic, accessor: used below, never re-read
  for (auto it = attrs->begin(); it != attrs->end(); ++it) {
    if (it.key().find('\0') != std::string::npos) c_.fail(ap, "attribute name contains a NUL character");
    const int a = readIndex(c_, *attrs, ap, it.key().c_str(), acc_.size(), "accessor", true);
    checked.emplace_back(it.key(), a);
    checkAttributeFormat(it.key(), a, childPointer(ap, it.key()));
    const uint64_t n = acc_.info(a).count;
    if (!first && n != vertexCount)
      c_.fail(childPointer(ap, it.key()), "accessor count " + std::to_string(n) +
                                              " differs from the other attributes' " + std::to_string(vertexCount));
    vertexCount = n;
    first = false;
  }
  const int indices = readIndex(c_, pj, p, "indices", acc_.size(), "accessor");
  if (indices >= 0) {
    const AccessorInfo& info = acc_.info(indices);
    if (info.type != "SCALAR" ||
        (info.componentType != 5121 && info.componentType != 5123 && info.componentType != 5125) || info.normalized)
      c_.fail(childPointer(p, "indices"),
              "indices accessor " + std::to_string(indices) + " must be SCALAR unsigned byte/short/int");
    if (info.bufferView >= 0 && data_.views[size_t(info.bufferView)].byteStride != 0)
      c_.fail(childPointer(p, "indices"), "the indices' bufferView must not have a byteStride");
  }

  const Json* ext = findMember(pj, "extensions");
  const Json* draco = ext && ext->is_object() ? findMember(*ext, "KHR_draco_mesh_compression") : nullptr;
  if (draco) {
    decodeDracoPrimitive(c_, p, pj, *draco, data_, acc_, prim);
    report_.usedDraco = true;
  }
  for (const auto& [semantic, accessor] : checked) {
    if (prim.find(semantic)) continue;  // decoded by Draco
    prim.attributes.push_back(acc_.readAttribute(accessor, semantic));
  }
  // Keep the source's attribute order whatever Draco decoded first.
  std::vector<Attribute> ordered;
  for (const auto& entry : checked) ordered.push_back(std::move(*prim.find(entry.first)));
  prim.attributes = std::move(ordered);

  if (indices >= 0 && !draco) {
    prim.hasIndices = true;
    prim.indices = acc_.readIndices(indices);
  }
  const uint32_t restart = indices >= 0 ? (acc_.info(indices).componentType == 5121   ? 0xFFu
                                           : acc_.info(indices).componentType == 5123 ? 0xFFFFu
                                                                                      : 0xFFFFFFFFu)
                                        : 0;
  for (size_t i = 0; i < prim.indices.size(); ++i) {
    if (indices >= 0 && prim.indices[i] == restart)
      c_.fail(childPointer(p, "indices"),
              "index " + std::to_string(i) + " is the primitive restart value " + std::to_string(restart));
    if (prim.indices[i] >= vertexCount) {
      c_.fail(childPointer(p, "indices"), "index " + std::to_string(i) + " is " + std::to_string(prim.indices[i]) +
                                              ", past the " + std::to_string(vertexCount) + " vertices");
    }
  }

  const Json& targets = readArray(c_, pj, p, "targets");
  for (size_t t = 0; t < targets.size(); ++t) {
    const std::string tp = childPointer(childPointer(p, "targets"), t);
    if (!targets[t].is_object() || targets[t].empty()) c_.fail(tp, "must be a non-empty object");
    MorphTarget target;
    for (auto it = targets[t].begin(); it != targets[t].end(); ++it) {
      if (it.key().find('\0') != std::string::npos) c_.fail(tp, "attribute name contains a NUL character");
      const int a = readIndex(c_, targets[t], tp, it.key().c_str(), acc_.size(), "accessor", true);
      const AccessorInfo& info = acc_.info(a);
      if (info.count != vertexCount)
        c_.fail(childPointer(tp, it.key()), "accessor count " + std::to_string(info.count) + " differs from the " +
                                                std::to_string(vertexCount) + " vertices");
      if (it.key() == "POSITION" || it.key() == "NORMAL" || it.key() == "TANGENT") {
        if (info.type != "VEC3") c_.fail(childPointer(tp, it.key()), "morph target " + it.key() + " must be VEC3");
      }
      if (!prim.find(it.key()) && it.key()[0] != '_')
        c_.fail(childPointer(tp, it.key()), "morph target attribute " + it.key() + " has no base attribute");
      target.attributes.push_back(acc_.readAttribute(a, it.key()));
    }
    prim.targets.push_back(std::move(target));
  }
  prim.extensions = keptExtensions(pj, p);
  prim.extras = readExtras(pj);
  prim.mode = toListTopology(mode, prim);
  return prim;
}

// Meshes are most of a large file's reading (the accessors' decoding), and
// each reads only the document and the binary: they are read in parallel,
// each into its own slot with its own warnings, and taken in document order,
// so the first bad mesh in the document is the one reported.
void Loader::readMeshes(Scene& s) {
  const Json& list = readArray(c_, doc_, "", "meshes");
  std::vector<Mesh> meshes(list.size());
  std::vector<LoadReport> reports(list.size());
  std::vector<std::exception_ptr> errors(list.size());
  parallelFor(list.size(), options_.threads, [&](size_t i) {
    try {
      Loader reader(c_, doc_, assetDir_, data_, acc_, reports[i], options_);
      reader.quantized_ = quantized_;
      meshes[i] = reader.readMesh(list[i], childPointer("/meshes", i));
    } catch (...) {
      errors[i] = std::current_exception();
    }
  });
  for (size_t i = 0; i < list.size(); ++i) {
    if (errors[i]) std::rethrow_exception(errors[i]);
    report_.warnings.insert(report_.warnings.end(), reports[i].warnings.begin(), reports[i].warnings.end());
    report_.usedDraco = report_.usedDraco || reports[i].usedDraco;
    s.meshes.push_back(std::move(meshes[i]));
  }
}

Mesh Loader::readMesh(const Json& j, const std::string& p) {
  requireObject(c_, j, p);
  Mesh mesh;
  mesh.name = readString(c_, j, p, "name");
  const Json& prims = readArray(c_, j, p, "primitives", true);
  if (prims.empty()) c_.fail(childPointer(p, "primitives"), "must not be empty");
  for (size_t k = 0; k < prims.size(); ++k) {
    mesh.primitives.push_back(readPrimitive(prims[k], childPointer(childPointer(p, "primitives"), k)));
    if (mesh.primitives.back().targets.size() != mesh.primitives.front().targets.size())
      c_.fail(childPointer(childPointer(p, "primitives"), k),
              "all primitives of a mesh must have the same number of morph targets");
  }
  const Json& w = readArray(c_, j, p, "weights");
  for (size_t k = 0; k < w.size(); ++k) mesh.weights.push_back(readWeight(w, childPointer(p, "weights"), k));
  if (!w.empty() && w.size() != mesh.primitives.front().targets.size())
    c_.fail(childPointer(p, "weights"), "has " + std::to_string(w.size()) + " weights for " +
                                            std::to_string(mesh.primitives.front().targets.size()) + " morph targets");
  mesh.extensions = keptExtensions(j, p);
  mesh.extras = readExtras(j);
  return mesh;
}

void Loader::readSkins(Scene& s) {
  const Json& list = readArray(c_, doc_, "", "skins");
  const size_t nodeCount = count("nodes");
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string p = childPointer("/skins", i);
    const Json& j = list[i];
    requireObject(c_, j, p);
    Skin skin;
    skin.name = readString(c_, j, p, "name");
    const Json& joints = readArray(c_, j, p, "joints", true);
    if (joints.empty()) c_.fail(childPointer(p, "joints"), "must not be empty");
    std::set<int> seen;
    for (size_t k = 0; k < joints.size(); ++k) {
      const int n = readIndexAt(c_, joints, childPointer(p, "joints"), k, nodeCount, "node");
      if (!seen.insert(n).second) c_.fail(childPointer(childPointer(p, "joints"), k), "joint node listed twice");
      skin.joints.push_back(n);
    }
    skin.skeleton = readIndex(c_, j, p, "skeleton", nodeCount, "node");
    const int ibm = readIndex(c_, j, p, "inverseBindMatrices", acc_.size(), "accessor");
    if (ibm >= 0) {
      const AccessorInfo& info = acc_.info(ibm);
      if (info.type != "MAT4" || info.componentType != 5126)
        c_.fail(childPointer(p, "inverseBindMatrices"), "accessor must be MAT4 float");
      if (info.count < joints.size())
        c_.fail(childPointer(p, "inverseBindMatrices"), "accessor has " + std::to_string(info.count) +
                                                            " matrices for " + std::to_string(joints.size()) +
                                                            " joints");
      skin.inverseBindMatrices = acc_.readFloats(ibm);
      skin.inverseBindMatrices.resize(joints.size() * 16);
    }
    skin.extensions = keptExtensions(j, p);
    skin.extras = readExtras(j);
    s.skins.push_back(std::move(skin));
  }
}

void Loader::readCameras(Scene& s) {
  const Json& list = readArray(c_, doc_, "", "cameras");
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string p = childPointer("/cameras", i);
    const Json& j = list[i];
    requireObject(c_, j, p);
    Camera cam;
    cam.name = readString(c_, j, p, "name");
    const std::string type = readString(c_, j, p, "type", "", true);
    if (type == "perspective") {
      const Json* q = findMember(j, "perspective");
      if (!q) c_.fail(p, "perspective camera without 'perspective'");
      const std::string qp = childPointer(p, "perspective");
      requireObject(c_, *q, qp);
      cam.perspective = true;
      cam.aspectRatio = readNumber(c_, *q, qp, "aspectRatio", 0, 0, 1e30);
      cam.yfov = readNumber(c_, *q, qp, "yfov", 0, 0, 1e30, true);
      cam.znear = readNumber(c_, *q, qp, "znear", 0, 0, 1e30, true);
      cam.zfar = readNumber(c_, *q, qp, "zfar", 0, 0, 1e30);
    } else if (type == "orthographic") {
      const Json* q = findMember(j, "orthographic");
      if (!q) c_.fail(p, "orthographic camera without 'orthographic'");
      const std::string qp = childPointer(p, "orthographic");
      requireObject(c_, *q, qp);
      cam.perspective = false;
      cam.xmag = readNumber(c_, *q, qp, "xmag", 0, -1e30, 1e30, true);
      cam.ymag = readNumber(c_, *q, qp, "ymag", 0, -1e30, 1e30, true);
      cam.znear = readNumber(c_, *q, qp, "znear", 0, 0, 1e30, true);
      cam.zfar = readNumber(c_, *q, qp, "zfar", 0, 0, 1e30, true);
    } else {
      c_.fail(childPointer(p, "type"), "must be 'perspective' or 'orthographic'");
    }
    cam.extensions = keptExtensions(j, p);
    cam.extras = readExtras(j);
    s.cameras.push_back(std::move(cam));
  }
}

void Loader::readLights(Scene& s) {
  const Json* ext = findMember(doc_, "extensions");
  const Json* lp = ext ? findMember(*ext, "KHR_lights_punctual") : nullptr;
  if (!lp) return;
  const std::string p = "/extensions/KHR_lights_punctual";
  requireObject(c_, *lp, p);
  const Json& list = readArray(c_, *lp, p, "lights");
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string lpp = childPointer(childPointer(p, "lights"), i);
    const Json& j = list[i];
    requireObject(c_, j, lpp);
    Light l;
    l.name = readString(c_, j, lpp, "name");
    l.type = readString(c_, j, lpp, "type", "", true);
    // Unknown light types are kept (a later glTF revision may add some); passes ignore them.
    const auto col = readNumbers<3>(c_, j, lpp, "color", {1, 1, 1});
    for (int k = 0; k < 3; ++k) {
      if (col[size_t(k)] < 0 || col[size_t(k)] > 1)
        c_.fail(childPointer(childPointer(lpp, "color"), size_t(k)), "must be in [0, 1]");
      l.color[size_t(k)] = float(col[size_t(k)]);
    }
    l.intensity = float(readNumber(c_, j, lpp, "intensity", 1, 0, 3.4e38));
    l.range = float(readNumber(c_, j, lpp, "range", 0, 0, 3.4e38));
    if (const Json* spot = findMember(j, "spot")) {
      const std::string sp = childPointer(lpp, "spot");
      requireObject(c_, *spot, sp);
      l.innerConeAngle = float(readNumber(c_, *spot, sp, "innerConeAngle", 0, 0, M_PI / 2));
      l.outerConeAngle = float(readNumber(c_, *spot, sp, "outerConeAngle", M_PI / 4, 0, M_PI / 2));
      if (l.innerConeAngle >= l.outerConeAngle) c_.fail(sp, "innerConeAngle must be less than outerConeAngle");
    } else if (l.type == "spot") {
      c_.fail(lpp, "spot light without 'spot'");
    }
    l.extensions = keptExtensions(j, lpp);
    l.extras = readExtras(j);
    s.lights.push_back(std::move(l));
  }
}

void Loader::readNodes(Scene& s) {
  const Json& list = readArray(c_, doc_, "", "nodes");
  s.nodes.resize(list.size());
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string p = childPointer("/nodes", i);
    const Json& j = list[i];
    requireObject(c_, j, p);
    Node& n = s.nodes[i];
    n.name = readString(c_, j, p, "name");
    n.mesh = readIndex(c_, j, p, "mesh", s.meshes.size(), "mesh");
    n.skin = readIndex(c_, j, p, "skin", s.skins.size(), "skin");
    n.camera = readIndex(c_, j, p, "camera", s.cameras.size(), "camera");
    if (n.skin >= 0 && n.mesh < 0) c_.fail(childPointer(p, "skin"), "a skin needs a mesh on the same node");
    if (findMember(j, "matrix")) {
      if (findMember(j, "translation") || findMember(j, "rotation") || findMember(j, "scale"))
        c_.fail(p, "a node has either 'matrix' or translation/rotation/scale, not both");
      n.hasMatrix = true;
      n.matrix = readNumbers<16>(c_, j, p, "matrix", kIdentity);
    }
    n.translation = readNumbers<3>(c_, j, p, "translation", {0, 0, 0});
    n.rotation = readNumbers<4>(c_, j, p, "rotation", {0, 0, 0, 1});
    n.scale = readNumbers<3>(c_, j, p, "scale", {1, 1, 1});
    const Json& w = readArray(c_, j, p, "weights");
    for (size_t k = 0; k < w.size(); ++k) n.weights.push_back(readWeight(w, childPointer(p, "weights"), k));
    if (!n.weights.empty() &&
        (n.mesh < 0 || n.weights.size() != s.meshes[size_t(n.mesh)].primitives.front().targets.size()))
      c_.fail(childPointer(p, "weights"), "count does not match the mesh's morph targets");
    const Json& children = readArray(c_, j, p, "children");
    for (size_t k = 0; k < children.size(); ++k) {
      const std::string cp = childPointer(p, "children");
      const int child = readIndexAt(c_, children, cp, k, list.size(), "node");
      if (size_t(child) == i) c_.fail(childPointer(cp, k), "a node cannot be its own child");
      if (s.nodes[size_t(child)].parent >= 0)
        c_.fail(childPointer(cp, k), "node " + std::to_string(child) + " already has parent " +
                                         std::to_string(s.nodes[size_t(child)].parent) +
                                         " (the node graph must be a forest)");
      s.nodes[size_t(child)].parent = int(i);
      n.children.push_back(child);
    }
    // Modelled extensions.
    const Json* ext = findMember(j, "extensions");
    if (ext && ext->is_object()) {
      if (const Json* lp = findMember(*ext, "KHR_lights_punctual")) {
        const std::string lpp = childPointer(childPointer(p, "extensions"), "KHR_lights_punctual");
        requireObject(c_, *lp, lpp);
        n.light = readIndex(c_, *lp, lpp, "light", s.lights.size(), "light", true);
      }
      if (const Json* gi = findMember(*ext, "EXT_mesh_gpu_instancing")) {
        const std::string gp = childPointer(childPointer(p, "extensions"), "EXT_mesh_gpu_instancing");
        requireObject(c_, *gi, gp);
        const Json* attrs = findMember(*gi, "attributes");
        if (!attrs || !attrs->is_object() || attrs->empty()) c_.fail(gp, "needs a non-empty 'attributes' object");
        uint64_t instances = 0;
        for (auto it = attrs->begin(); it != attrs->end(); ++it) {
          const std::string ip = childPointer(childPointer(gp, "attributes"), it.key());
          const int a =
              readIndex(c_, *attrs, childPointer(gp, "attributes"), it.key().c_str(), acc_.size(), "accessor", true);
          const AccessorInfo& info = acc_.info(a);
          if ((it.key() == "TRANSLATION" || it.key() == "SCALE") && info.type != "VEC3") c_.fail(ip, "must be VEC3");
          if (it.key() == "ROTATION" && info.type != "VEC4") c_.fail(ip, "must be VEC4");
          if (instances && info.count != instances) c_.fail(ip, "instance attributes differ in count");
          instances = info.count;
          n.instanceAttributes.push_back(acc_.readAttribute(a, it.key()));
        }
        if (n.mesh < 0) c_.fail(gp, "an instanced node needs a mesh");
      }
    }
    n.extensions = keptExtensions(j, p, {"KHR_lights_punctual", "EXT_mesh_gpu_instancing"});
    n.extras = readExtras(j);
  }
  // With one parent each, a cycle can only be a closed loop of parent links.
  for (size_t i = 0; i < s.nodes.size(); ++i) {
    size_t steps = 0;
    for (int at = s.nodes[i].parent; at >= 0; at = s.nodes[size_t(at)].parent)
      if (++steps > s.nodes.size() || size_t(at) == i)
        c_.fail(childPointer("/nodes", i), "node is part of a cycle in the node graph");
  }
  for (size_t i = 0; i < s.skins.size(); ++i) {
    (void)i;
  }
}

void Loader::readScenes(Scene& s) {
  const Json& list = readArray(c_, doc_, "", "scenes");
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string p = childPointer("/scenes", i);
    requireObject(c_, list[i], p);
    SceneRoot sc;
    sc.name = readString(c_, list[i], p, "name");
    const Json& nodes = readArray(c_, list[i], p, "nodes");
    std::set<int> seen;
    for (size_t k = 0; k < nodes.size(); ++k) {
      const std::string np = childPointer(p, "nodes");
      const int n = readIndexAt(c_, nodes, np, k, s.nodes.size(), "node");
      if (s.nodes[size_t(n)].parent >= 0)
        c_.fail(childPointer(np, k), "node " + std::to_string(n) + " is not a root node");
      if (!seen.insert(n).second) c_.fail(childPointer(np, k), "node " + std::to_string(n) + " is listed twice");
      sc.nodes.push_back(n);
    }
    sc.extensions = keptExtensions(list[i], p);
    sc.extras = readExtras(list[i]);
    s.scenes.push_back(std::move(sc));
  }
  s.defaultScene = readIndex(c_, doc_, "", "scene", s.scenes.size(), "scene");
}

void Loader::readAnimations(Scene& s) {
  const Json& list = readArray(c_, doc_, "", "animations");
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string p = childPointer("/animations", i);
    const Json& j = list[i];
    requireObject(c_, j, p);
    Animation anim;
    anim.name = readString(c_, j, p, "name");
    const Json& samplers = readArray(c_, j, p, "samplers", true);
    for (size_t k = 0; k < samplers.size(); ++k) {
      const std::string sp = childPointer(childPointer(p, "samplers"), k);
      requireObject(c_, samplers[k], sp);
      AnimationSampler smp;
      const int in = readIndex(c_, samplers[k], sp, "input", acc_.size(), "accessor", true);
      const int out = readIndex(c_, samplers[k], sp, "output", acc_.size(), "accessor", true);
      smp.interpolation = readString(c_, samplers[k], sp, "interpolation", "LINEAR");
      if (smp.interpolation != "LINEAR" && smp.interpolation != "STEP" && smp.interpolation != "CUBICSPLINE")
        c_.fail(childPointer(sp, "interpolation"), "must be LINEAR, STEP or CUBICSPLINE");
      const AccessorInfo& ii = acc_.info(in);
      if (ii.type != "SCALAR" || ii.componentType != 5126)
        c_.fail(childPointer(sp, "input"), "input accessor must be SCALAR float");
      smp.input = acc_.readFloats(in);
      smp.output = acc_.readAttribute(out, "");
      const uint64_t perKey = smp.interpolation == "CUBICSPLINE" ? 3 : 1;
      const uint64_t outCount = acc_.info(out).count;
      if (outCount % (ii.count * perKey) != 0)
        c_.fail(childPointer(sp, "output"), "output count " + std::to_string(outCount) + " is not a multiple of " +
                                                std::to_string(ii.count * perKey) + " (input keys x values per key)");
      smp.extensions = keptExtensions(samplers[k], sp);
      smp.extras = readExtras(samplers[k]);
      anim.samplers.push_back(std::move(smp));
    }
    const Json& channels = readArray(c_, j, p, "channels", true);
    for (size_t k = 0; k < channels.size(); ++k) {
      const std::string cp = childPointer(childPointer(p, "channels"), k);
      requireObject(c_, channels[k], cp);
      AnimationChannel ch;
      ch.sampler = readIndex(c_, channels[k], cp, "sampler", anim.samplers.size(), "sampler", true);
      const Json* target = findMember(channels[k], "target");
      if (!target) c_.fail(cp, "missing required property 'target'");
      const std::string tp = childPointer(cp, "target");
      requireObject(c_, *target, tp);
      ch.node = readIndex(c_, *target, tp, "node", s.nodes.size(), "node");
      ch.path = readString(c_, *target, tp, "path", "", true);
      const AnimationSampler& smp = anim.samplers[size_t(ch.sampler)];
      const int comps = smp.output.components;
      auto expect = [&](bool ok, const char* what) {
        if (!ok)
          c_.fail(childPointer(cp, "sampler"), std::string("output accessor must be ") + what + " for path " + ch.path);
      };
      if (ch.path == "translation" || ch.path == "scale") expect(comps == 3, "VEC3");
      else if (ch.path == "rotation") expect(comps == 4, "VEC4");
      else if (ch.path == "weights") expect(comps == 1, "SCALAR");
      else if (ch.path != "pointer") c_.fail(childPointer(tp, "path"), "unknown path '" + ch.path + "'");
      if (ch.node >= 0 && ch.path != "pointer" && ch.path != "weights") {
        if (s.nodes[size_t(ch.node)].hasMatrix) c_.fail(tp, "animates a node that uses 'matrix'");
        const uint64_t perKey = smp.interpolation == "CUBICSPLINE" ? 3 : 1;
        if (smp.output.count() != smp.input.size() * perKey)
          c_.fail(childPointer(cp, "sampler"), "output has " + std::to_string(smp.output.count()) + " values for " +
                                                   std::to_string(smp.input.size()) + " keys");
      }
      ch.targetExtensions = keptExtensions(*target, tp);
      ch.targetExtras = readExtras(*target);
      ch.extensions = keptExtensions(channels[k], cp);
      ch.extras = readExtras(channels[k]);
      anim.channels.push_back(std::move(ch));
    }
    anim.extensions = keptExtensions(j, p);
    anim.extras = readExtras(j);
    s.animations.push_back(std::move(anim));
  }
}

Scene Loader::run() {
  Scene s;
  readAsset(s);
  readSamplers(s);
  readImages(s);
  readTextures(s);
  readMaterials(s);
  readMeshes(s);
  readSkins(s);
  readCameras(s);
  readLights(s);
  readNodes(s);
  readScenes(s);
  readAnimations(s);
  computeWorldTransforms(s);
  return s;
}

}  // namespace

Scene parseAsset(std::span<const uint8_t> bytes, const std::string& displayName, const fs::path& assetDir,
                 LoadReport* report, const LoadOptions& options) {
  LoadReport local;
  LoadReport& r = report ? *report : local;
  JsonContext c{displayName};
  std::string_view text;
  GlbChunks glb;
  std::string ext = fs::path(displayName).extension().string();
  for (char& ch : ext) ch = char(std::tolower(static_cast<unsigned char>(ch)));
  // A .glb or .vrm must be a GLB container; other names are sniffed.
  const bool isGlb = looksLikeGlb(bytes) || ext == ".glb" || ext == ".vrm";
  if (isGlb) {
    glb = parseGlb(bytes, displayName);
    text = glb.json;
  } else {
    text = std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  }
  if (text.size() >= 3 && static_cast<unsigned char>(text[0]) == 0xEF && static_cast<unsigned char>(text[1]) == 0xBB &&
      static_cast<unsigned char>(text[2]) == 0xBF)
    c.fail("", "JSON starts with a byte order mark (not allowed in glTF)");
  checkNesting(c, text);
  Json doc;
  try {
    doc = parseJsonDocument(text, options.threads);
  } catch (const Json::exception& e) {
    c.fail("", std::string("invalid JSON: ") + e.what());
  }
  if (!doc.is_object()) c.fail("", "the JSON root must be an object");
  BinaryData data = loadBinaryData(c, doc, assetDir, isGlb ? &glb : nullptr);
  r.usedMeshopt = data.usedMeshopt;
  Accessors accessors(c, doc, data);
  Loader loader(c, doc, assetDir, data, accessors, r, options);
  return loader.run();
}

Scene loadAsset(const fs::path& path, LoadReport* report, const LoadOptions& options) {
  const std::string display = path.filename().string();
  const ByteVector bytes = readWholeFile(path, display, "");
  fs::path dir = path.parent_path();
  if (dir.empty()) dir = ".";
  return parseAsset(bytes, display, dir, report, options);
}

}  // namespace toonbake
