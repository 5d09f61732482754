// ToonMaterial → TOONBAKE_materials_toon JSON and its canonical key.
#include "material/toon_model.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace toonbake {

const char* outlineModeName(OutlineMode mode) {
  switch (mode) {
    case OutlineMode::None: return "none";
    case OutlineMode::Screen: return "screen";
    case OutlineMode::Hull: return "hull";
  }
  return "none";
}

double tidy(float value) {
  if (!std::isfinite(value)) return 0.0;
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, value);
  *r.ptr = '\0';
  return std::strtod(buf, nullptr);
}

float srgbToLinear(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }

float linearToSrgb(float c) { return c <= 0.0031308f ? c * 12.92f : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f; }

bool globMatch(const std::string& pattern, const std::string& text) {
  // Iterative matcher with single-star backtracking.
  size_t p = 0, t = 0, starP = std::string::npos, starT = 0;
  auto classMatch = [&](size_t& pi, char c) {
    // pattern[pi] == '['; advances pi past ']'
    size_t i = pi + 1;
    bool negate = i < pattern.size() && (pattern[i] == '!' || pattern[i] == '^');
    if (negate) ++i;
    bool hit = false;
    bool first = true;
    for (; i < pattern.size() && (first || pattern[i] != ']'); ++i, first = false) {
      if (i + 2 < pattern.size() && pattern[i + 1] == '-' && pattern[i + 2] != ']') {
        if (c >= pattern[i] && c <= pattern[i + 2]) hit = true;
        i += 2;
      } else if (pattern[i] == c) {
        hit = true;
      }
    }
    pi = i < pattern.size() ? i + 1 : i;
    return hit != negate;
  };
  while (t < text.size()) {
    if (p < pattern.size() && pattern[p] == '*') {
      starP = p++;
      starT = t;
      continue;
    }
    if (p < pattern.size()) {
      if (pattern[p] == '?') {
        ++p, ++t;
        continue;
      }
      if (pattern[p] == '[' && pattern.find(']', p + 2) != std::string::npos) {
        size_t q = p;
        if (classMatch(q, text[t])) {
          p = q, ++t;
          continue;
        }
      } else if (pattern[p] == text[t]) {
        ++p, ++t;
        continue;
      }
    }
    if (starP == std::string::npos) return false;
    p = starP + 1;
    t = ++starT;
  }
  while (p < pattern.size() && pattern[p] == '*') ++p;
  return p == pattern.size();
}

namespace {
Json arr(const float* v, size_t n) {
  Json a = Json::array();
  for (size_t i = 0; i < n; ++i) a.push_back(tidy(v[i]));
  return a;
}
const char* alphaName(AlphaMode m) {
  return m == AlphaMode::Mask ? "MASK" : m == AlphaMode::Blend ? "BLEND" : "OPAQUE";
}
Json toonJsonWithoutKey(const ToonMaterial& t) {
  Json j = Json::object();
  j["source"] = t.source;
  j["shading"] = t.unlit ? "unlit" : "cel";
  j["baseColorFactor"] = arr(t.baseColorFactor.data(), 4);
  if (t.baseColorTexture.texture >= 0) j["baseColorTexture"] = textureRefToJson(t.baseColorTexture, nullptr);
  j["shadeColorFactor"] = arr(t.shadeColorFactor.data(), 3);
  if (t.shadeTexture.texture >= 0) j["shadeTexture"] = textureRefToJson(t.shadeTexture, nullptr);
  if (t.shadeOcclusionTexture.texture >= 0)
    j["shadeOcclusionTexture"] = textureRefToJson(t.shadeOcclusionTexture, "strength");
  j["bands"] = t.bands;
  j["bandSoftness"] = tidy(t.bandSoftness);
  j["bandShift"] = tidy(t.bandShift);
  j["ambientFloor"] = tidy(t.ambientFloor);
  j["shadingShift"] = tidy(t.shadingShift);
  j["shadingToony"] = tidy(t.shadingToony);
  j["rim"] = {{"color", arr(t.rimColor.data(), 3)},
              {"power", tidy(t.rimPower)},
              {"strength", tidy(t.rimStrength)},
              {"lift", tidy(t.rimLift)},
              {"lightingMix", tidy(t.rimLightingMix)}};
  Json outline = {{"mode", outlineModeName(t.outlineMode)},
                  {"width", tidy(t.outlineWidth)},
                  {"color", arr(t.outlineColor.data(), 3)},
                  {"lightingMix", tidy(t.outlineLightingMix)}};
  if (t.outlineWidthTexture.texture >= 0) outline["widthTexture"] = textureRefToJson(t.outlineWidthTexture, nullptr);
  if (t.outlineMode == OutlineMode::Hull && t.outlineWidthInScreen) outline["widthSpace"] = "screen";
  j["outline"] = outline;
  j["emissiveFactor"] = arr(t.emissiveFactor.data(), 3);
  j["emissiveStrength"] = tidy(t.emissiveStrength);
  if (t.emissiveTexture.texture >= 0) j["emissiveTexture"] = textureRefToJson(t.emissiveTexture, nullptr);
  j["alphaMode"] = alphaName(t.alphaMode);
  j["alphaCutoff"] = tidy(t.alphaCutoff);
  j["doubleSided"] = t.doubleSided;
  return j;
}
}  // namespace

Json textureRefToJson(const TextureRef& ref, const char* scaleName) {
  Json j = Json::object();
  j["index"] = ref.texture;
  j["texCoord"] = ref.texCoord;
  if (scaleName) j[scaleName] = tidy(ref.scale);
  if (!ref.extensions.is_null() && !ref.extensions.empty()) j["extensions"] = ref.extensions;
  return j;
}

std::string canonicalKey(const ToonMaterial& toon) {
  const std::string text = toonJsonWithoutKey(toon).dump();
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(fnv1a64(text.data(), text.size())));
  return buf;
}

std::string canonicalKeyOfJson(const Json& toonExtension) {
  Json body = toonExtension;
  body.erase("key");
  const std::string text = body.dump();
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(fnv1a64(text.data(), text.size())));
  return buf;
}

Json toonToJson(const ToonMaterial& toon) {
  Json j = Json::object();
  j["key"] = canonicalKey(toon);
  const Json body = toonJsonWithoutKey(toon);
  for (auto it = body.begin(); it != body.end(); ++it) j[it.key()] = it.value();
  return j;
}

}  // namespace toonbake
