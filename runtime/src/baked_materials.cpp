// See baked_materials.h.
#include "baked_materials.h"

#include <cmath>

#include <stb_image.h>

#include "baked_container.h"

namespace toonbake::rt {
namespace {

TextureSlot readSlot(const JsonReader& r, const Json& parent, const char* key, const std::string& pointer,
                     size_t textures, const char* strengthKey) {
  TextureSlot slot;
  const Json* v = r.member(parent, key);
  if (!v) return slot;
  const std::string p = JsonReader::child(pointer, key);
  r.object(*v, p);
  slot.texture = r.index(*v, "index", p, textures, "texture");
  if (slot.texture < 0) r.fail(p, "missing required 'index'");
  slot.texCoord = int(r.integer(*v, "texCoord", p, 0, 0, 255));
  if (slot.texCoord != 0)
    r.fail(p + "/texCoord",
           "the runtime samples TEXCOORD_0 only, this texture uses TEXCOORD_" + std::to_string(slot.texCoord));
  if (strengthKey) slot.strength = r.number(*v, strengthKey, p, 1.0f);
  if (const Json* ext = r.member(*v, "extensions"))
    if (const Json* t = r.member(r.object(*ext, p + "/extensions"), "KHR_texture_transform")) {
      const std::string tp = p + "/extensions/KHR_texture_transform";
      r.object(*t, tp);
      std::vector<float> offset = {0, 0}, scale = {1, 1};
      if (r.member(*t, "offset")) offset = r.numbers((*t)["offset"], tp + "/offset", 2);
      if (r.member(*t, "scale")) scale = r.numbers((*t)["scale"], tp + "/scale", 2);
      const double rotation = r.number(*t, "rotation", tp, 0.0f);
      if (r.integer(*t, "texCoord", tp, 0, 0, 255) != 0)
        r.fail(tp + "/texCoord", "the runtime samples TEXCOORD_0 only");
      // glTF's matrix, row by row: translation * rotation * scale.
      const double c = std::cos(rotation), s = std::sin(rotation);
      slot.uvTransform = {float(c * scale[0]), float(s * scale[1]), float(offset[0]),
                          float(-s * scale[0]), float(c * scale[1]), float(offset[1])};
    }
  return slot;
}

AlphaMode alphaModeOf(const JsonReader& r, const std::string& s, const std::string& pointer) {
  if (s == "OPAQUE") return AlphaMode::Opaque;
  if (s == "MASK") return AlphaMode::Mask;
  if (s == "BLEND") return AlphaMode::Blend;
  r.fail(pointer, "expected one of \"OPAQUE\", \"MASK\", \"BLEND\", got \"" + s + "\"");
}

// A rim's 4 non-negative multipliers (rim.vertexAttributeScale, rim.paletteScale); absent: left as they are.
void readRimScale(const JsonReader& r, const Json& rim, const char* key, const std::string& rp,
                  std::array<float, 4>& out) {
  if (!r.member(rim, key)) return;
  const std::string p = rp + "/" + key;
  const auto scale = r.numbers(rim[key], p, 4);
  for (size_t c = 0; c < 4; ++c) {
    if (!(scale[c] >= 0)) r.fail(p, "must not be negative");
    out[c] = float(scale[c]);
  }
}

void readToon(const JsonReader& r, const Json& t, const std::string& p, size_t textures, ToonMaterial& m) {
  r.object(t, p);
  m.fromExtension = true;
  const std::string shading = r.string(t, "shading", p, "cel");
  if (shading != "cel" && shading != "unlit")
    r.fail(p + "/shading", "expected \"cel\" or \"unlit\", got \"" + shading + "\"");
  m.unlit = shading == "unlit";
  r.fixed(t, "baseColorFactor", p, m.baseColor);
  m.baseColorTexture = readSlot(r, t, "baseColorTexture", p, textures, nullptr);
  r.fixed(t, "shadeColorFactor", p, m.shadeColor);
  m.shadeTexture = readSlot(r, t, "shadeTexture", p, textures, nullptr);
  m.shadeOcclusionTexture = readSlot(r, t, "shadeOcclusionTexture", p, textures, "strength");
  m.bands = int(r.integer(t, "bands", p, 3, 1, 16));
  m.bandSoftness = r.number(t, "bandSoftness", p, 0);
  m.bandShift = r.number(t, "bandShift", p, 0);
  m.ambientFloor = r.number(t, "ambientFloor", p, 0);
  if (const Json* rim = r.member(t, "rim")) {
    const std::string rp = p + "/rim";
    r.object(*rim, rp);
    r.fixed(*rim, "color", rp, m.rimColor);
    m.rimPower = r.number(*rim, "power", rp, 1);
    m.rimStrength = r.number(*rim, "strength", rp, 0);
    m.rimLift = r.number(*rim, "lift", rp, 0);
    m.rimLightingMix = r.number(*rim, "lightingMix", rp, 0);
    const std::string va = r.string(*rim, "vertexAttribute", rp, "");
    if (!va.empty() && va != "_TOON_RIM") r.fail(rp + "/vertexAttribute", "expected \"_TOON_RIM\", got \"" + va + "\"");
    m.rimFromVertex = va == "_TOON_RIM";
    readRimScale(r, *rim, "vertexAttributeScale", rp, m.rimVertexScale);
    if (r.member(*rim, "paletteTexture")) {
      // This runtime reads a rim texture through the base colour slot (a
      // palette holds both), so it must be that very texture, untransformed.
      const TextureSlot rimSlot = readSlot(r, *rim, "paletteTexture", rp, textures, nullptr);
      constexpr std::array<float, 6> identity = {1, 0, 0, 0, 1, 0};
      if (rimSlot.texture != m.baseColorTexture.texture || m.baseColorTexture.uvTransform != identity ||
          rimSlot.uvTransform != identity)
        r.fail(rp + "/paletteTexture", "the runtime reads a rim texture only when it is the untransformed baseColorTexture");
      m.rimFromTexture = true;
      // Without its offset a rim palette would read the colour texels as rims.
      if (!r.member(*rim, "paletteOffset")) r.fail(rp, "paletteTexture needs paletteOffset");
      const auto offset = r.numbers((*rim)["paletteOffset"], rp + "/paletteOffset", 2);
      m.rimTextureOffset = {offset[0], offset[1]};
      readRimScale(r, *rim, "paletteScale", rp, m.rimTextureScale);
    }
  }
  if (const Json* o = r.member(t, "outline")) {
    const std::string op = p + "/outline";
    r.object(*o, op);
    const std::string mode = r.string(*o, "mode", op, "none");
    if (mode == "none") m.outlineMode = OutlineMode::None;
    else if (mode == "screen") m.outlineMode = OutlineMode::Screen;
    else if (mode == "hull") m.outlineMode = OutlineMode::Hull;
    else r.fail(op + "/mode", "expected one of \"none\", \"screen\", \"hull\", got \"" + mode + "\"");
    m.outlineWidth = r.number(*o, "width", op, 0);
    if (m.outlineWidth < 0) r.fail(op + "/width", "must not be negative");
    const std::string space = r.string(*o, "widthSpace", op, "world");
    if (space != "world" && space != "screen")
      r.fail(op + "/widthSpace", "expected one of \"world\", \"screen\", got \"" + space + "\"");
    m.outlineWidthInScreen = space == "screen";
    r.fixed(*o, "color", op, m.outlineColor);
  }
  r.fixed(t, "emissiveFactor", p, m.emissive);
  m.emissiveStrength = r.number(t, "emissiveStrength", p, 1);
  m.emissiveTexture = readSlot(r, t, "emissiveTexture", p, textures, nullptr);
  m.alphaMode = alphaModeOf(r, r.string(t, "alphaMode", p, "OPAQUE"), p + "/alphaMode");
  m.alphaCutoff = r.number(t, "alphaCutoff", p, 0.5f);
  m.doubleSided = r.boolean(t, "doubleSided", p, false);
}

}  // namespace

void readMaterials(const JsonReader& r, const Json& doc, BakedScene& scene) {
  const Json& materials = r.optionalArray(doc, "materials", "");
  for (size_t i = 0; i < materials.size(); ++i) {
    const std::string p = JsonReader::child("/materials", i);
    const Json& j = r.object(materials[i], p);
    ToonMaterial m;
    m.name = r.string(j, "name", p, "");
    const Json* ext = r.member(j, "extensions");
    const Json* toon = ext ? r.member(*ext, "TOONBAKE_materials_toon") : nullptr;
    if (toon) {
      readToon(r, *toon, p + "/extensions/TOONBAKE_materials_toon", scene.textures.size(), m);
    } else {
      // Un-baked material: base colour and alpha from the PBR fields, the rest
      // the PBR rule's defaults (shade = base × tint, 3 bands, floor 0.1, no outline).
      if (const Json* pbr = r.member(j, "pbrMetallicRoughness")) {
        r.object(*pbr, p + "/pbrMetallicRoughness");
        r.fixed(*pbr, "baseColorFactor", p + "/pbrMetallicRoughness", m.baseColor);
        m.baseColorTexture =
            readSlot(r, *pbr, "baseColorTexture", p + "/pbrMetallicRoughness", scene.textures.size(), nullptr);
        if (m.baseColorTexture.texture >= 0) m.shadeTexture = m.baseColorTexture;
      }
      m.shadeColor = {m.baseColor[0] * 0.6f, m.baseColor[1] * 0.55f, m.baseColor[2] * 0.75f};
      r.fixed(j, "emissiveFactor", p, m.emissive);
      m.alphaMode = alphaModeOf(r, r.string(j, "alphaMode", p, "OPAQUE"), p + "/alphaMode");
      m.alphaCutoff = r.number(j, "alphaCutoff", p, 0.5f);
      m.doubleSided = r.boolean(j, "doubleSided", p, false);
    }
    scene.materials.push_back(std::move(m));
  }
}

void readSamplersTexturesImages(const JsonReader& r, const Json& doc, BakedScene& scene, const LoadOptions& options) {
  const Json& samplers = r.optionalArray(doc, "samplers", "");
  for (size_t i = 0; i < samplers.size(); ++i) {
    const std::string p = JsonReader::child("/samplers", i);
    const Json& j = r.object(samplers[i], p);
    Sampler s;
    s.magFilter = int(r.integer(j, "magFilter", p, -1, 9728, 9729));
    s.minFilter = int(r.integer(j, "minFilter", p, -1, 9728, 9987));
    s.wrapS = int(r.integer(j, "wrapS", p, 10497, 0, 65535));
    s.wrapT = int(r.integer(j, "wrapT", p, 10497, 0, 65535));
    for (int w : {s.wrapS, s.wrapT})
      if (w != 10497 && w != 33071 && w != 33648)
        r.fail(p, "wrap mode " + std::to_string(w) + " is not a glTF wrap mode");
    scene.samplers.push_back(s);
  }
  const Json& images = r.optionalArray(doc, "images", "");
  const Json& views = r.optionalArray(doc, "bufferViews", "");
  for (size_t i = 0; i < images.size(); ++i) {
    const std::string p = JsonReader::child("/images", i);
    const Json& j = r.object(images[i], p);
    Image image;
    if (options.decodeImages) {
      // Embedded (bufferView), or a file inside the asset's directory (an
      // original the CLI renders beside its bake).
      const int view = r.index(j, "bufferView", p, views.size(), "bufferView");
      std::vector<uint8_t> file;
      const uint8_t* data = nullptr;
      size_t length = 0;
      if (view >= 0) {
        // The bufferView range was checked by the AccessorReader already.
        const Json& v = views[size_t(view)];
        const auto& buffer = scene.buffers[size_t(v["buffer"].get<int64_t>())];
        data = buffer.data() + (v.contains("byteOffset") ? size_t(v["byteOffset"].get<int64_t>()) : 0);
        length = size_t(v["byteLength"].get<int64_t>());
      } else {
        const std::string uri = r.string(j, "uri", p, "");
        if (uri.empty()) r.fail(p, "image has neither a bufferView nor a uri");
        file = readAssetFile(scene.file, uri, r, p + "/uri");
        data = file.data();
        length = file.size();
      }
      if (length > size_t(INT32_MAX)) r.fail(p, "image larger than 2 GiB");
      int w = 0, h = 0, n = 0;
      if (!stbi_info_from_memory(data, int(length), &w, &h, &n))
        r.fail(p, std::string("image does not decode: ") + stbi_failure_reason());
      if (w <= 0 || h <= 0 || uint64_t(w) * uint64_t(h) > options.maxImagePixels)
        r.fail(p, "image of " + std::to_string(w) + "x" + std::to_string(h) + " pixels exceeds the limit of " +
                      std::to_string(options.maxImagePixels));
      stbi_uc* pixels = stbi_load_from_memory(data, int(length), &w, &h, &n, 4);
      if (!pixels) r.fail(p, std::string("image does not decode: ") + stbi_failure_reason());
      image.width = uint32_t(w);
      image.height = uint32_t(h);
      image.rgba.assign(pixels, pixels + size_t(w) * size_t(h) * 4);
      stbi_image_free(pixels);
    }
    scene.images.push_back(std::move(image));
  }
  const Json& textures = r.optionalArray(doc, "textures", "");
  for (size_t i = 0; i < textures.size(); ++i) {
    const std::string p = JsonReader::child("/textures", i);
    const Json& j = r.object(textures[i], p);
    Texture t;
    t.sampler = r.index(j, "sampler", p, scene.samplers.size(), "sampler");
    t.image = r.index(j, "source", p, scene.images.size(), "image");
    scene.textures.push_back(t);
  }
}

}  // namespace toonbake::rt
