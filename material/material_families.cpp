// Material families: untextured toon materials that differ only in their
// colour factors become one material; each member's factors move into a
// small palette texture that every reader samples.
//
// Two toon materials are one family when everything they write (every
// extension, extras, alpha mode, ...) is equal except
//   - the base colour factor (RGBA; glTF's and TOONBAKE_materials_toon's);
//   - the shade colour factor, which must be the base colour times one tint
//     shared by the whole family (per channel; a zero base channel needs a
//     zero shade channel). VRMC_materials_mtoon's shade is checked the same way;
//   - the rim colour, strength and power (derived from metallic/roughness by
//     the PBR rules, so colour variants of one surface often differ there),
//     and with them the PBR metallic and roughness factors.
// The emissive factor must be equal. Members reference no texture: a
// textured member's tint could only be a vertex colour, which MToon 1.0
// readers ignore (its specification says so; three-vrm does), so textured
// materials stay apart (docs/readers.md).
//
// Why a palette and not COLOR_0: glTF PBR viewers multiply COLOR_0 into the
// base colour but MToon does not, and no vertex stream carries metallic and
// roughness. A texture is read alike by our runtime, PBR viewers and MToon.
//
// Changes: the family's primitives point at one new material whose base
// colour factor is white and whose base colour texture is the palette: one
// texel per member (sRGB RGBA8 PNG, NEAREST filtering without mipmaps, so no
// texel bleeds into another), also the toon shade texture and MToon's
// shadeMultiplyTexture (shade = the shared tint x the member's base colour).
// Where members' metallic or roughness differ, a second palette in linear
// values (G roughness, B metallic) is the metallicRoughnessTexture with
// factors 1. Each primitive's TEXCOORD_0 becomes its member's texel centre;
// other texture coordinate sets (no texture read them) are removed. When the
// members' rims differ, the palette has a second half below the colours: the
// member's rim colour x strength (RGB, sRGB-encoded like the colours above it,
// over the family's largest value) and power (A, linear, over the largest
// power), one texel per member at the colour texel's position plus half the
// palette's height; the material's rim.paletteTexture names the palette with that
// offset and the scales. A texel per member costs 4 bytes once, where the
// per-vertex stream it replaces (`_TOON_RIM`, until 2026-12-22) cost 4 bytes
// per vertex: 7 % of the fixture's baked file. VRMC_materials_mtoon's one
// parametric rim is the first member's, and the report counts the members
// approximated that way.
// Materials left unused are removed.
//
// Refuses (returns the reason, changes nothing) where something else indexes
// materials: a VRM root extension or a KHR_animation_pointer channel. A
// material is kept out of its family (counted under `blocked`) when one of its
// primitives has KHR_materials_variants mappings.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>

#include <stb_image_write.h>

#include "material/toon_materials.h"
#include "scene/scene_ops.h"

namespace toonbake {

namespace {

struct Candidate {
  std::string familyKey;  // identity without the per-object factors
  // shade / base per channel (toon extension, then MToon's); NaN where the
  // base channel is zero and any tint would do.
  std::array<float, 6> tint{};
  bool hasMToon = false;
  std::array<float, 4> rim{};  // colour x strength, power
};

Json jsonArray(const float* v, size_t n) {
  Json a = Json::array();
  for (size_t i = 0; i < n; ++i) a.push_back(tidy(v[i]));
  return a;
}

bool readVec(const Json& j, const char* key, size_t n, float* out) {
  auto it = j.find(key);
  if (it == j.end() || !it->is_array() || it->size() != n) return false;
  for (size_t i = 0; i < n; ++i) {
    if (!(*it)[i].is_number()) return false;
    out[i] = (*it)[i].get<float>();
  }
  return true;
}

// shade = base * tint per channel, into tint[offset..offset+2]; false when no
// single tint explains it.
bool tintOf(const std::array<float, 4>& base, const float shade[3], std::array<float, 6>& tint, size_t offset) {
  for (size_t c = 0; c < 3; ++c) {
    if (base[c] == 0) {
      if (shade[c] != 0) return false;
      tint[offset + c] = std::numeric_limits<float>::quiet_NaN();
    } else {
      tint[offset + c] = shade[c] / base[c];
    }
  }
  return true;
}

// Same tint where both are known; factors written as shortest decimals make
// exact ratios differ in the last bits, hence the tolerance.
bool tintsAgree(const std::array<float, 6>& a, const std::array<float, 6>& b) {
  for (size_t c = 0; c < 6; ++c)
    if (!std::isnan(a[c]) && !std::isnan(b[c]) && std::fabs(a[c] - b[c]) > 1e-5f * std::max(1.0f, std::fabs(a[c])))
      return false;
  return true;
}

// Whether j holds a textureInfo-shaped member ("...Texture": {...}) anywhere.
bool namesTexture(const Json& j) {
  if (j.is_array()) return std::any_of(j.begin(), j.end(), namesTexture);
  if (!j.is_object()) return false;
  for (auto it = j.begin(); it != j.end(); ++it)
    if ((it.key().ends_with("Texture") && it.value().is_object()) || namesTexture(it.value())) return true;
  return false;
}

std::optional<Candidate> familyCandidate(const Material& m) {
  if (!m.extensions.is_object() || !m.extensions.contains(kToonExtension)) return std::nullopt;
  for (const TextureRef* r : m.textureRefs())
    if (r->texture >= 0) return std::nullopt;
  if (namesTexture(m.extensions) || namesTexture(m.pbrExtensions)) return std::nullopt;
  const Json& toon = m.extensions[kToonExtension];
  float base[4], shade[3];
  if (!readVec(toon, "baseColorFactor", 4, base) || !readVec(toon, "shadeColorFactor", 3, shade)) return std::nullopt;
  Candidate c;
  c.tint.fill(std::numeric_limits<float>::quiet_NaN());
  if (!tintOf(m.baseColorFactor, shade, c.tint, 0)) return std::nullopt;
  Json identity = materialIdentityJson(m);
  identity["pbr"].erase("baseColorFactor");
  identity["pbr"].erase("metallicFactor");
  identity["pbr"].erase("roughnessFactor");
  Json& ext = identity["extensions"];
  ext[kToonExtension].erase("key");
  ext[kToonExtension].erase("baseColorFactor");
  ext[kToonExtension].erase("shadeColorFactor");
  Json& rim = ext[kToonExtension]["rim"];
  if (!rim.is_object() || rim.contains("vertexAttribute") || rim.contains("paletteTexture"))
    return std::nullopt;  // already a family
  float rimColor[3];
  if (!readVec(rim, "color", 3, rimColor) || !rim.contains("strength") || !rim["strength"].is_number() ||
      !rim.contains("power") || !rim["power"].is_number())
    return std::nullopt;
  const float strength = rim["strength"].get<float>();
  c.rim = {rimColor[0] * strength, rimColor[1] * strength, rimColor[2] * strength, rim["power"].get<float>()};
  rim.erase("color");
  rim.erase("strength");
  rim.erase("power");
  if (ext.contains(kMToonExtension)) {
    ext[kMToonExtension].erase("parametricRimColorFactor");
    ext[kMToonExtension].erase("parametricRimFresnelPowerFactor");
    float mshade[3];
    if (!readVec(ext[kMToonExtension], "shadeColorFactor", 3, mshade) || !tintOf(m.baseColorFactor, mshade, c.tint, 3))
      return std::nullopt;
    ext[kMToonExtension].erase("shadeColorFactor");
    c.hasMToon = true;
  }
  // The toon extension's base colour must be the material's own (it always is
  // after conversion; a hand-edited file may differ).
  for (size_t i = 0; i < 4; ++i)
    if (base[i] != m.baseColorFactor[i]) return std::nullopt;
  c.familyKey = identity.dump();
  return c;
}

// A palette: one texel per member, row by row, on the smallest power-of-two
// rectangle that holds them (width >= height).
struct PaletteSize {
  int width = 1, height = 1;
};

PaletteSize paletteSize(size_t members) {
  PaletteSize p;
  while (size_t(p.width) * size_t(p.height) < members) {
    if (p.width == p.height)
      p.width *= 2;
    else
      p.height *= 2;
  }
  return p;
}

std::array<float, 2> texelCentre(const PaletteSize& p, size_t slot) {
  return {float((double(slot % size_t(p.width)) + 0.5) / p.width),
          float((double(slot / size_t(p.width)) + 0.5) / p.height)};
}

void appendBytes(void* context, void* data, int size) {
  auto* out = static_cast<std::vector<uint8_t>*>(context);
  const auto* bytes = static_cast<const uint8_t*>(data);
  out->insert(out->end(), bytes, bytes + size);
}

// Adds a PNG image, its texture and (once per scene) the nearest sampler;
// returns the texture index.
int addPaletteTexture(Scene& scene, const std::string& name, const PaletteSize& size, const std::vector<uint8_t>& rgba,
                      int& sampler) {
  Image image;
  image.name = name;
  image.mimeType = "image/png";
  if (!stbi_write_png_to_func(appendBytes, &image.data, size.width, size.height, 4, rgba.data(), size.width * 4))
    throw AssetError("/images", "cannot encode the palette " + name);
  if (sampler < 0) {
    Sampler s;
    s.name = "palette";
    s.magFilter = s.minFilter = 9728;  // NEAREST, no mipmaps: a texel is one member
    s.wrapS = s.wrapT = 33071;         // CLAMP_TO_EDGE
    sampler = int(scene.samplers.size());
    scene.samplers.push_back(s);
  }
  Texture texture;
  texture.name = name;
  texture.sampler = sampler;
  texture.source = int(scene.images.size());
  scene.images.push_back(std::move(image));
  scene.textures.push_back(texture);
  return int(scene.textures.size()) - 1;
}

uint8_t unorm8(float v) { return uint8_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); }

// TEXCOORD_0 = the member's texel centre, everywhere on the primitive; other
// sets and texture-coordinate morph displacements go (no texture reads them).
void setPaletteUv(Primitive& p, const std::array<float, 2>& uv) {
  const size_t n = p.vertexCount();
  auto isUv = [](const Attribute& a) { return a.semantic.starts_with("TEXCOORD_"); };
  std::erase_if(p.attributes, isUv);
  for (MorphTarget& t : p.targets) std::erase_if(t.attributes, isUv);
  Attribute a;
  a.semantic = "TEXCOORD_0";
  a.components = 2;
  a.data.resize(n * 2);
  for (size_t v = 0; v < n; ++v) a.data[v * 2] = uv[0], a.data[v * 2 + 1] = uv[1];
  p.attributes.push_back(std::move(a));
}

// The members' rims in the palette's lower half: colour x strength over
// scale[0] (sRGB-encoded: the palette is a colour texture, decoded by every
// sampler), power over scale[3] (alpha is never decoded).
struct RimPalette {
  std::array<float, 4> scale = {1, 1, 1, 1};
  double maxColorError = 0, maxPowerError = 0;  // after decoding, in rim units
};

RimPalette writeRimTexels(const std::vector<std::array<float, 4>>& rims, const PaletteSize& colours,
                          std::vector<uint8_t>& rgba) {
  RimPalette r;
  float colourMax = 0, powerMax = 0;
  for (const auto& rim : rims) {
    colourMax = std::max({colourMax, rim[0], rim[1], rim[2]});
    powerMax = std::max(powerMax, rim[3]);
  }
  if (colourMax > 0) r.scale[0] = r.scale[1] = r.scale[2] = colourMax;
  if (powerMax > 0) r.scale[3] = powerMax;
  const size_t rowOffset = size_t(colours.width) * size_t(colours.height);  // texels above the rims
  for (size_t slot = 0; slot < rims.size(); ++slot) {
    uint8_t* texel = &rgba[(rowOffset + slot) * 4];
    for (size_t c = 0; c < 3; ++c) {
      texel[c] = unorm8(linearToSrgb(rims[slot][c] / r.scale[c]));
      r.maxColorError = std::max(r.maxColorError,
                                 std::fabs(double(srgbToLinear(texel[c] / 255.0f)) * r.scale[c] - rims[slot][c]));
    }
    texel[3] = unorm8(rims[slot][3] / r.scale[3]);
    r.maxPowerError = std::max(r.maxPowerError, std::fabs(double(texel[3]) / 255.0 * r.scale[3] - rims[slot][3]));
  }
  return r;
}

// baseTexture: the base colour palette; mrTexture: the metallic/roughness
// palette, or -1 when every member has the first one's factors; rim: the
// scales of the rim half of the palette when the members' rims differ.
Material familyMaterial(const Material& first, const Candidate& c, const std::array<float, 6>& tint, size_t members,
                        const std::optional<RimPalette>& rimPalette, int baseTexture, int mrTexture) {
  float toonTint[3], mtoonTint[3];
  for (size_t i = 0; i < 3; ++i) {
    toonTint[i] = std::isnan(tint[i]) ? 0.0f : tint[i];
    mtoonTint[i] = std::isnan(tint[3 + i]) ? 0.0f : tint[3 + i];
  }
  Material m = first;
  m.name = first.name + "_family";
  m.baseColorFactor = {1, 1, 1, 1};
  m.baseColorTexture = TextureRef{};
  m.baseColorTexture.texture = baseTexture;
  if (mrTexture >= 0) {
    m.metallicFactor = m.roughnessFactor = 1;
    m.metallicRoughnessTexture = TextureRef{};
    m.metallicRoughnessTexture.texture = mrTexture;
  }
  const Json palette = textureRefToJson(m.baseColorTexture, nullptr);
  Json& toon = m.extensions[kToonExtension];
  const float white[4] = {1, 1, 1, 1};
  toon["baseColorFactor"] = jsonArray(white, 4);
  toon["baseColorTexture"] = palette;
  toon["shadeColorFactor"] = jsonArray(toonTint, 3);
  toon["shadeTexture"] = palette;
  if (rimPalette) {
    Json& rim = toon["rim"];
    rim["color"] = jsonArray(white, 3);
    rim["strength"] = 1.0;
    rim["paletteTexture"] = palette;
    rim["paletteOffset"] = {0.0, 0.5};
    rim["paletteScale"] = jsonArray(rimPalette->scale.data(), 4);
  }
  toon["key"] = canonicalKeyOfJson(toon);
  if (c.hasMToon) {
    m.extensions[kMToonExtension]["shadeColorFactor"] = jsonArray(mtoonTint, 3);
    m.extensions[kMToonExtension]["shadeMultiplyTexture"] = palette;
  }
  if (!m.extras.is_object()) m.extras = Json::object();
  m.extras["toonbakeFamilyMembers"] = members;
  return m;
}

}  // namespace

Json mergeMaterialFamilies(Scene& scene) {
  Json report = {{"materialsBefore", scene.materials.size()},
                 {"families", 0},
                 {"materialsMerged", 0},
                 {"primitivesTinted", 0},
                 {"blocked", Json::object()}};
  if (scene.extensions.is_object() && (scene.extensions.contains("VRM") || scene.extensions.contains("VRMC_vrm"))) {
    report["skipped"] = "the VRM root extension indexes materials";
    return report;
  }
  if (animatesThroughPointers(scene)) {
    report["skipped"] = "KHR_animation_pointer channels may address materials by index";
    return report;
  }

  // Materials a variant mapping can switch to or from stay as they are: the
  // mapping names a material, not a colour.
  std::vector<bool> pinned(scene.materials.size(), false);
  auto pin = [&](int64_t m) {
    if (m >= 0 && size_t(m) < pinned.size()) pinned[size_t(m)] = true;
  };
  for (const Mesh& mesh : scene.meshes)
    for (const Primitive& p : mesh.primitives) {
      if (!p.extensions.is_object() || !p.extensions.contains("KHR_materials_variants")) continue;
      pin(p.material);
      const Json& v = p.extensions["KHR_materials_variants"];
      if (v.is_object() && v.contains("mappings") && v["mappings"].is_array())
        for (const Json& mapping : v["mappings"])
          if (mapping.is_object() && mapping.contains("material") && mapping["material"].is_number_integer())
            pin(mapping["material"].get<int64_t>());
    }

  std::vector<std::optional<Candidate>> candidates(scene.materials.size());
  std::map<std::string, std::vector<size_t>> byIdentity;  // ordered: deterministic
  for (size_t i = 0; i < scene.materials.size(); ++i) {
    candidates[i] = familyCandidate(scene.materials[i]);
    if (candidates[i] && !pinned[i]) byIdentity[candidates[i]->familyKey].push_back(i);
  }
  for (size_t i = 0; i < scene.materials.size(); ++i)
    if (pinned[i] && candidates[i] && byIdentity.count(candidates[i]->familyKey))
      report["blocked"]["KHR_materials_variants"] = report["blocked"].value("KHR_materials_variants", 0) + 1;

  // Within one identity, members join the first family whose tint they agree
  // with (a zero base channel agrees with any tint and learns none).
  std::vector<std::vector<size_t>> familyMembers;
  std::vector<std::array<float, 6>> familyTint;
  std::vector<int> familyOf(scene.materials.size(), -1);
  for (const auto& [identity, members] : byIdentity) {
    const size_t firstFamily = familyMembers.size();
    for (size_t m : members) {
      size_t f = firstFamily;
      while (f < familyMembers.size() && !tintsAgree(familyTint[f], candidates[m]->tint)) ++f;
      if (f == familyMembers.size()) {
        familyMembers.emplace_back();
        familyTint.push_back(candidates[m]->tint);
      }
      familyMembers[f].push_back(m);
      for (size_t c = 0; c < 6; ++c)
        if (std::isnan(familyTint[f][c])) familyTint[f][c] = candidates[m]->tint[c];
    }
  }
  for (size_t f = 0; f < familyMembers.size(); ++f)
    if (familyMembers[f].size() >= 2)
      for (size_t m : familyMembers[f]) familyOf[m] = int(f);

  // New material list: every material that is not in a family of two or more
  // keeps its place; each family becomes one material at its first member's place.
  std::vector<int> remap(scene.materials.size(), -1);
  std::vector<Material> kept;
  std::vector<bool> tinted(scene.materials.size(), false);
  int rimApproximated = 0;  // members given the first member's MToon rim
  int families = 0, merged = 0, rimPalettes = 0;
  double rimColorError = 0, rimPowerError = 0;
  std::vector<std::array<float, 2>> paletteUv(scene.materials.size());
  int paletteSampler = -1;
  for (size_t i = 0; i < scene.materials.size(); ++i) {
    if (remap[i] >= 0) continue;
    if (familyOf[i] < 0) {
      remap[i] = int(kept.size());
      kept.push_back(scene.materials[i]);
      continue;
    }
    const std::vector<size_t>& members = familyMembers[size_t(familyOf[i])];
    const Material& first = scene.materials[i];
    const bool rimPerMember = std::any_of(members.begin(), members.end(),
                                          [&](size_t m) { return candidates[m]->rim != candidates[i]->rim; });
    const PaletteSize colours = paletteSize(members.size());
    const PaletteSize size = {colours.width, colours.height * (rimPerMember ? 2 : 1)};  // rims below the colours
    std::vector<uint8_t> base(size_t(size.width) * size_t(size.height) * 4, 255), mr(base.size(), 255);
    bool mrPerMember = false;
    std::vector<std::array<float, 4>> rims;
    for (size_t slot = 0; slot < members.size(); ++slot) {
      const size_t m = members[slot];
      const Material& mm = scene.materials[m];
      mrPerMember = mrPerMember || mm.metallicFactor != first.metallicFactor || mm.roughnessFactor != first.roughnessFactor;
      for (size_t c = 0; c < 3; ++c) base[slot * 4 + c] = unorm8(linearToSrgb(mm.baseColorFactor[c]));
      base[slot * 4 + 3] = unorm8(mm.baseColorFactor[3]);
      mr[slot * 4 + 0] = 0;
      mr[slot * 4 + 1] = unorm8(mm.roughnessFactor);
      mr[slot * 4 + 2] = unorm8(mm.metallicFactor);
      paletteUv[m] = texelCentre(size, slot);
      rims.push_back(candidates[m]->rim);
    }
    std::optional<RimPalette> rimPalette;
    if (rimPerMember) {
      rimPalette = writeRimTexels(rims, colours, base);
      rimColorError = std::max(rimColorError, rimPalette->maxColorError);
      rimPowerError = std::max(rimPowerError, rimPalette->maxPowerError);
      ++rimPalettes;
    }
    const int baseTexture = addPaletteTexture(scene, first.name + "_family_palette", size, base, paletteSampler);
    const int mrTexture = mrPerMember ? addPaletteTexture(scene, first.name + "_family_metallic_roughness", size, mr,
                                                          paletteSampler)
                                      : -1;
    const int index = int(kept.size());
    kept.push_back(familyMaterial(first, *candidates[i], familyTint[size_t(familyOf[i])], members.size(), rimPalette,
                                  baseTexture, mrTexture));
    for (size_t m : members) {
      remap[m] = index;
      tinted[m] = true;
      if (candidates[m]->rim != candidates[i]->rim) ++rimApproximated;
    }
    ++families;
    merged += int(members.size());
  }

  int primitivesTinted = 0;
  for (Mesh& mesh : scene.meshes)
    for (Primitive& p : mesh.primitives) {
      if (p.material < 0 || size_t(p.material) >= tinted.size() || !tinted[size_t(p.material)]) continue;
      setPaletteUv(p, paletteUv[size_t(p.material)]);
      ++primitivesTinted;
    }
  scene.materials = std::move(kept);
  remapMaterialIndices(scene, remap);
  report["families"] = families;
  report["materialsMerged"] = merged;
  report["primitivesTinted"] = primitivesTinted;
  report["mtoonRimApproximated"] = rimApproximated;
  report["rimPalettes"] = {{"families", rimPalettes}, {"maxColorError", rimColorError}, {"maxPowerError", rimPowerError}};
  report["materialsAfter"] = scene.materials.size();
  return report;
}

}  // namespace toonbake
