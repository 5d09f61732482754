// Texture atlases: toon materials that differ only in their base-colour
// texture (with the shade texture the same one) share one atlas texture and
// become one material, so their objects can merge into one draw.
//
// Qualifies: a toon material whose every texture reference (core slots, toon,
// MToon and any other extension) is the base colour texture itself, without
// KHR_texture_transform or texture extensions, PNG or JPEG, whose primitives
// keep that TEXCOORD set inside [0, 1] (so no sampler wrapping is relied on)
// and have neither primitive extensions nor UV morph targets. Materials that qualify and are equal in
// everything else (same sampler filters included) form a group; a group with
// two or more images gets an atlas, at most `maxSize` square.
//
// Changes: adds one PNG atlas image and one texture per group (the group's
// sampler, wrapping CLAMP_TO_EDGE); the group's materials become its first
// member pointing at the atlas; UVs of those primitives are remapped into
// their tile. Tiles are placed on a shelf packing of a power-of-two atlas,
// each padded by `padding` pixels copied from its own edge (edge dilation),
// so bilinear filtering and the first log2(padding) mip levels never sample a
// neighbour. Textures and images nobody references afterwards are removed.
// Everything that does not qualify is left as it is; the report says why.
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <set>

#include "material/image_codec.h"
#include "material/toon_materials.h"
#include "scene/image_type.h"
#include "scene/scene_ops.h"

namespace toonbake {

namespace {

constexpr int kClampToEdge = 33071;

bool isTextureKey(const std::string& key) { return key.size() > 7 && key.compare(key.size() - 7, 7, "Texture") == 0; }

// Every textureInfo-shaped object ("...Texture": {"index": i}) inside j.
template <typename F>
void forEachTextureIndex(Json& j, F&& f) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (isTextureKey(it.key()) && it.value().is_object() && it.value().contains("index") &&
          it.value()["index"].is_number_integer())
        f(it.value()["index"]);
      forEachTextureIndex(it.value(), f);
    }
  } else if (j.is_array()) {
    for (Json& v : j) forEachTextureIndex(v, f);
  }
}

template <typename F>
void forEachMaterialTexture(Material& m, F&& f) {
  for (TextureRef* r :
       {&m.baseColorTexture, &m.metallicRoughnessTexture, &m.normalTexture, &m.occlusionTexture, &m.emissiveTexture})
    if (r->texture >= 0) {
      Json proxy = r->texture;
      f(proxy);
      r->texture = proxy.get<int>();
    }
  forEachTextureIndex(m.extensions, f);
  forEachTextureIndex(m.pbrExtensions, f);
}

struct Qualified {
  std::string groupKey;
  int texture = -1, image = -1, texCoord = 0;
};

// Why a material cannot join an atlas, or empty with `q` filled in.
std::string qualify(const Scene& s, size_t index, const std::vector<std::vector<Primitive*>>& users, Qualified& q) {
  const Material& m = s.materials[index];
  if (!m.extensions.is_object() || !m.extensions.contains(kToonExtension)) return "not a toon material";
  if (m.baseColorTexture.texture < 0) return "";  // untextured: nothing to say
  if (m.normalTexture.texture >= 0 || m.occlusionTexture.texture >= 0 || m.emissiveTexture.texture >= 0 ||
      m.metallicRoughnessTexture.texture >= 0)
    return "other textures";
  if (!m.baseColorTexture.extensions.is_null() && !m.baseColorTexture.extensions.empty()) return "texture transform";
  // Every other texture reference (toon, MToon, KHR_materials_*, ...) must be
  // the base colour texture itself, without a transform of its own: anything
  // else would be sampled with the remapped UVs.
  std::string other;
  Material copy = m;
  forEachMaterialTexture(copy, [&](Json& ref) {
    if (ref.get<int64_t>() != m.baseColorTexture.texture) other = "other textures";
  });
  if (!other.empty()) return other;
  std::function<bool(const Json&)> transformed = [&](const Json& j) {
    if (j.is_object()) {
      for (auto it = j.begin(); it != j.end(); ++it) {
        if (isTextureKey(it.key()) && it.value().is_object() && it.value().contains("extensions") &&
            !it.value()["extensions"].empty())
          return true;
        if (transformed(it.value())) return true;
      }
    } else if (j.is_array()) {
      for (const Json& v : j)
        if (transformed(v)) return true;
    }
    return false;
  };
  if (transformed(m.extensions) || transformed(m.pbrExtensions)) return "texture transform";
  const Json& toon = m.extensions[kToonExtension];
  // A family palette's rims sit at an offset from the colour texel, in the
  // palette's own texture coordinates: a tile of an atlas would move them.
  if (toon.contains("rim") && toon["rim"].is_object() && toon["rim"].contains("paletteOffset"))
    return "rim palette read at an offset";
  if (toon.contains("shadeTexture") && toon["shadeTexture"].value("texCoord", 0) != m.baseColorTexture.texCoord)
    return "shade texture differs from base";
  const Texture& t = s.textures[size_t(m.baseColorTexture.texture)];
  if (!t.extensions.is_null() && !t.extensions.empty()) return "texture extension";
  if (t.source < 0) return "texture without image";
  const Image& img = s.images[size_t(t.source)];
  if (img.mimeType != "image/png" && img.mimeType != "image/jpeg") return "not PNG or JPEG";
  const std::string uv = "TEXCOORD_" + std::to_string(m.baseColorTexture.texCoord);
  if (users[index].empty()) return "unused";
  for (const Primitive* p : users[index]) {
    if (p->extensions.is_object() && !p->extensions.empty()) return "primitive extension";
    for (const MorphTarget& target : p->targets)
      for (const Attribute& a : target.attributes)
        if (a.semantic.rfind("TEXCOORD_", 0) == 0) return "UV morph targets";
    const Attribute* a = p->find(uv);
    if (!a || a->components != 2) return "no " + uv;
    for (float v : a->data)
      if (!(v >= -1e-4f && v <= 1.0001f)) return "UVs outside [0,1] (relies on wrapping)";
  }
  // Identity without the texture choice.
  Json identity = materialIdentityJson(m);
  identity["pbr"].erase("baseColorTexture");
  Json& ext = identity["extensions"][kToonExtension];
  ext.erase("key");
  ext.erase("baseColorTexture");
  ext.erase("shadeTexture");
  if (identity["extensions"].contains(kMToonExtension))
    identity["extensions"][kMToonExtension].erase("shadeMultiplyTexture");
  Json sampler = Json::array();
  if (t.sampler >= 0) {
    const Sampler& smp = s.samplers[size_t(t.sampler)];
    sampler = {smp.magFilter, smp.minFilter};
  }
  q.groupKey = identity.dump() + "|" + sampler.dump() + "|" + std::to_string(m.baseColorTexture.texCoord);
  q.texture = m.baseColorTexture.texture;
  q.image = t.source;
  q.texCoord = m.baseColorTexture.texCoord;
  return "";
}

struct Tile {
  int image;
  int width, height;
  int x = 0, y = 0;  // of the padded tile
};

// Shelf packing, tallest first; returns false when it does not fit.
bool pack(std::vector<Tile>& tiles, int padding, int width, int height) {
  std::vector<size_t> order(tiles.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return tiles[a].height > tiles[b].height; });
  int x = 0, y = 0, shelf = 0;
  for (size_t i : order) {
    const int w = tiles[i].width + 2 * padding, h = tiles[i].height + 2 * padding;
    if (w > width) return false;
    if (x + w > width) {
      x = 0;
      y += shelf;
      shelf = 0;
    }
    if (y + h > height) return false;
    tiles[i].x = x;
    tiles[i].y = y;
    x += w;
    shelf = std::max(shelf, h);
  }
  return true;
}

// The smallest power-of-two square the tiles pack into (placing them), or 0
// when it would exceed options.maxSize.
int atlasSize(std::vector<Tile>& tiles, const AtlasOptions& options) {
  int size = 1;
  while (size <= options.maxSize && !pack(tiles, options.padding, size, size)) size *= 2;
  return size > options.maxSize ? 0 : size;
}

// Removes textures and images no material references any more, renumbering
// every reference (core slots, "...Texture" objects inside extensions,
// texture sources and texture-extension sources).
void removeUnusedTexturesAndImages(Scene& s) {
  std::vector<bool> usedTexture(s.textures.size(), false);
  for (Material& m : s.materials)
    forEachMaterialTexture(m, [&](Json& index) {
      const int64_t i = index.get<int64_t>();
      if (i >= 0 && size_t(i) < usedTexture.size()) usedTexture[size_t(i)] = true;
    });
  const std::vector<int> textureRemap = keepMarked(s.textures, usedTexture);
  for (Material& m : s.materials)
    forEachMaterialTexture(m, [&](Json& index) {
      const int64_t i = index.get<int64_t>();
      if (i >= 0 && size_t(i) < textureRemap.size()) index = textureRemap[size_t(i)];
    });

  std::vector<bool> usedImage(s.images.size(), false);
  auto markSource = [&](const Json& j) {
    if (j.is_number_integer() && j.get<int64_t>() >= 0 && size_t(j.get<int64_t>()) < usedImage.size())
      usedImage[size_t(j.get<int64_t>())] = true;
  };
  for (const Texture& t : s.textures) {
    if (t.source >= 0) usedImage[size_t(t.source)] = true;
    if (t.extensions.is_object())
      for (const auto& [name, e] : t.extensions.items())
        if (e.is_object() && e.contains("source")) markSource(e["source"]);
  }
  const std::vector<int> imageRemap = keepMarked(s.images, usedImage);
  for (Texture& t : s.textures) {
    if (t.source >= 0) t.source = imageRemap[size_t(t.source)];
    if (t.extensions.is_object())
      for (auto& [name, e] : t.extensions.items())
        if (e.is_object() && e.contains("source") && e["source"].is_number_integer()) {
          const int64_t i = e["source"].get<int64_t>();
          if (i >= 0 && size_t(i) < imageRemap.size()) e["source"] = imageRemap[size_t(i)];
        }
  }
}

}  // namespace

Json buildTextureAtlases(Scene& s, const AtlasOptions& options) {
  Json report = {{"atlases", Json::array()}, {"materialsMerged", 0}, {"blocked", Json::object()}};
  if (hasRootExtensions(s)) {
    report["skipped"] = "root extensions may index textures or images";
    return report;
  }
  if (animatesThroughPointers(s)) {
    report["skipped"] = "KHR_animation_pointer channels may address materials by index";
    return report;
  }
  std::vector<std::vector<Primitive*>> users(s.materials.size());
  for (Mesh& mesh : s.meshes)
    for (Primitive& p : mesh.primitives)
      if (p.material >= 0 && size_t(p.material) < users.size()) users[size_t(p.material)].push_back(&p);

  std::map<std::string, std::vector<size_t>> groups;  // ordered: deterministic
  std::vector<Qualified> qualified(s.materials.size());
  for (size_t i = 0; i < s.materials.size(); ++i) {
    const std::string why = qualify(s, i, users, qualified[i]);
    if (!why.empty()) {
      if (s.materials[i].baseColorTexture.texture >= 0) report["blocked"][why] = report["blocked"].value(why, 0) + 1;
      continue;
    }
    if (qualified[i].texture >= 0) groups[qualified[i].groupKey].push_back(i);
  }

  std::vector<int> remap(s.materials.size());
  for (size_t i = 0; i < remap.size(); ++i) remap[i] = int(i);
  bool changed = false;
  for (const auto& [key, members] : groups) {
    std::vector<int> imageList;
    for (size_t m : members)
      if (std::find(imageList.begin(), imageList.end(), qualified[m].image) == imageList.end())
        imageList.push_back(qualified[m].image);
    if (imageList.size() < 2) continue;
    const int memberCount = int(members.size());  // clang 14 cannot capture a structured binding
    auto block = [&](const char* why) { report["blocked"][why] = report["blocked"].value(why, 0) + memberCount; };
    // Sizes from the PNG / JPEG headers first: a group whose atlas would
    // exceed maxSize is refused without loading the codec or decoding any
    // of its images (the packing below runs again on the decoded sizes).
    std::vector<Tile> sniffed;
    for (int image : imageList)
      if (const auto size = sniffImageSize(s.images[size_t(image)].data))
        sniffed.push_back({image, int(size->width), int(size->height)});
    if (sniffed.size() == imageList.size() && atlasSize(sniffed, options) == 0) {
      block("atlas larger than maxSize");
      continue;
    }
    // Decode every image of the group to RGBA.
    const ImageCodec& codec = imageCodec();
    std::vector<DecodedImage> decoded(imageList.size());
    std::vector<Tile> tiles;
    bool ok = true;
    for (size_t i = 0; i < imageList.size() && ok; ++i) {
      const Image& img = s.images[size_t(imageList[i])];
      std::string error;
      ok = codec.decode(img.data.data(), img.data.size(), img.mimeType == "image/png" ? "png" : "jpeg", &decoded[i],
                        &error);
      if (ok) tiles.push_back({imageList[i], decoded[i].width, decoded[i].height});
    }
    if (!ok) {
      block("image does not decode");
      continue;
    }
    const int size = atlasSize(tiles, options);
    if (size == 0) {
      block("atlas larger than maxSize");
      continue;
    }
    // Compose: each padded tile pixel copies the nearest pixel of its image.
    std::vector<float> atlas(size_t(size) * size_t(size) * 4, 0.0f);
    for (size_t i = 0; i < tiles.size(); ++i) {
      const DecodedImage& d = decoded[i];
      const Tile& t = tiles[i];
      for (int y = 0; y < t.height + 2 * options.padding; ++y)
        for (int x = 0; x < t.width + 2 * options.padding; ++x) {
          const int sx = std::clamp(x - options.padding, 0, d.width - 1),
                    sy = std::clamp(y - options.padding, 0, d.height - 1);
          const float* src = &d.pixels[(size_t(sy) * size_t(d.width) + size_t(sx)) * size_t(d.channels)];
          float rgba[4] = {0, 0, 0, 1};
          if (d.channels >= 3) {
            rgba[0] = src[0], rgba[1] = src[1], rgba[2] = src[2];
            if (d.channels == 4) rgba[3] = src[3];
          } else {  // grey (+ alpha)
            rgba[0] = rgba[1] = rgba[2] = src[0];
            if (d.channels == 2) rgba[3] = src[1];
          }
          float* dst = &atlas[(size_t(t.y + y) * size_t(size) + size_t(t.x + x)) * 4];
          std::copy(rgba, rgba + 4, dst);
        }
    }
    Image image;
    image.name = s.materials[members.front()].name + "_atlas";
    image.mimeType = "image/png";
    std::string error;
    if (!codec.encode("png", size, size, 4, SampleType::Uint8, atlas.data(), &image.data, &error))
      throw AssetError("/images", "cannot encode the atlas: " + error);
    const int imageIndex = int(s.images.size());
    s.images.push_back(std::move(image));
    Texture texture;
    texture.name = s.materials[members.front()].name + "_atlas";
    texture.source = imageIndex;
    Sampler sampler;
    const int oldSampler = s.textures[size_t(qualified[members.front()].texture)].sampler;
    if (oldSampler >= 0) sampler = s.samplers[size_t(oldSampler)];
    sampler.wrapS = sampler.wrapT = kClampToEdge;
    sampler.name = texture.name;
    texture.sampler = int(s.samplers.size());
    s.samplers.push_back(sampler);
    const int textureIndex = int(s.textures.size());
    s.textures.push_back(texture);

    // UVs into tiles; every member points at the first, which uses the atlas.
    std::map<int, const Tile*> tileOf;
    for (const Tile& t : tiles) tileOf[t.image] = &t;
    std::set<const Primitive*> done;
    for (size_t m : members) {
      const Tile& t = *tileOf[qualified[m].image];
      const std::string uv = "TEXCOORD_" + std::to_string(qualified[m].texCoord);
      for (Primitive* p : users[m]) {
        if (!done.insert(p).second) continue;
        Attribute* a = p->find(uv);
        for (size_t v = 0; v < a->count(); ++v) {
          a->data[v * 2] = float((t.x + options.padding + double(a->data[v * 2]) * t.width) / size);
          a->data[v * 2 + 1] = float((t.y + options.padding + double(a->data[v * 2 + 1]) * t.height) / size);
        }
      }
      remap[m] = int(members.front());
    }
    Material& first = s.materials[members.front()];
    first.baseColorTexture.texture = textureIndex;
    Json& toon = first.extensions[kToonExtension];
    toon["baseColorTexture"]["index"] = textureIndex;
    if (toon.contains("shadeTexture")) toon["shadeTexture"]["index"] = textureIndex;
    if (first.extensions.contains(kMToonExtension) &&
        first.extensions[kMToonExtension].contains("shadeMultiplyTexture"))
      first.extensions[kMToonExtension]["shadeMultiplyTexture"]["index"] = textureIndex;
    toon["key"] = canonicalKeyOfJson(toon);
    report["atlases"].push_back({{"image", s.images[size_t(imageIndex)].name},
                                 {"size", size},
                                 {"tiles", tiles.size()},
                                 {"materials", members.size()},
                                 {"padding", options.padding},
                                 {"mipLevelsSafe", int(std::floor(std::log2(std::max(options.padding, 1))))}});
    report["materialsMerged"] = report["materialsMerged"].get<int>() + int(members.size());
    changed = true;
  }
  if (!changed) return report;

  // Drop the merged materials, then textures and images left unused.
  std::vector<bool> first(s.materials.size());
  for (size_t i = 0; i < remap.size(); ++i) first[i] = remap[i] == int(i);
  const std::vector<int> compact = keepMarked(s.materials, first);
  for (size_t i = 0; i < remap.size(); ++i) remap[i] = compact[size_t(remap[i])];
  remapMaterialIndices(s, remap);
  removeUnusedTexturesAndImages(s);
  // Renumbered texture indices are part of the toon identity.
  for (Material& m : s.materials)
    if (m.extensions.is_object() && m.extensions.contains(kToonExtension))
      m.extensions[kToonExtension]["key"] = canonicalKeyOfJson(m.extensions[kToonExtension]);
  return report;
}

}  // namespace toonbake
