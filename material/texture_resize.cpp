// Textures through the image codec (image_codec.h; OpenImageIO in a plugin
// loaded on first use): validate, deduplicate, downscale.
//
// Changes: Image::data (and mimeType for placeholders) of images that are
// resized or replaced; Texture::source and the "source" of texture
// extensions (EXT_texture_webp, ...) when identical images are merged; the
// image list loses the merged duplicates (indices remapped).
// Every image a material references (core slots, and any "...Texture" object
// inside material extensions) that is PNG, JPEG or WebP is decoded in memory.
// With maxTextureSize N, one larger than N×N is fitted inside
// it (aspect kept, lanczos3): colour textures (base, emissive, shade, matcap,
// rim, sheen/specular colour) in linear light with premultiplied alpha and
// back to sRGB, data textures (normal, occlusion, metallic-roughness, masks)
// as stored. Only resized images are re-encoded, in their own format with
// fixed settings (PNG zlib level 6, JPEG/WebP quality 90, no metadata).
// Refuses (AssetError naming the image and a material that uses it): an
// image with no bytes or that does not decode — unless allowMissingTextures,
// then a 1×1 placeholder (white; flat normal for normal maps) and a warning.
// KTX2 / AVIF / DDS images are left as they are (counted as skipped).
// The codec plugin is loaded only when an image is decoded or a placeholder
// encoded: a scene with no referenced images never loads it, nor one whose
// PNG / JPEG images need no resize and decode with stb_image (proof enough
// that they decode; whatever stb refuses is asked of the codec). If it cannot be
// loaded, the pass fails with AssetError (empty pointer) saying where it
// looked.
#include <algorithm>
#include <climits>
#include <cmath>
#include <exception>
#include <map>
#include <set>

#include <stb_image.h>

#include "material/image_codec.h"
#include "material/image_resample.h"
#include "material/jpeg_decodes.h"
#include "material/toon_materials.h"
#include "scene/image_type.h"
#include "scene/parallel_for.h"

namespace toonbake {

namespace {

enum Use : uint8_t { kData = 1, kColor = 2, kNormal = 4 };

struct ImageUse {
  uint8_t use = 0;
  int material = -1;  // first material that references it
};

const std::set<std::string>& colorKeys() {
  static const std::set<std::string> k = {"baseColorTexture",         "emissiveTexture",      "shadeTexture",
                                          "shadeMultiplyTexture",     "matcapTexture",        "rimMultiplyTexture", "paletteTexture",
                                          "sheenColorTexture",        "specularColorTexture", "diffuseTexture",
                                          "specularGlossinessTexture"};
  return k;
}

std::vector<int> imagesOfTexture(const Scene& s, int texture) {
  std::vector<int> out;
  if (texture < 0 || size_t(texture) >= s.textures.size()) return out;
  const Texture& t = s.textures[size_t(texture)];
  if (t.source >= 0) out.push_back(t.source);
  if (t.extensions.is_object())
    for (const auto& [name, ext] : t.extensions.items())
      if (ext.is_object() && ext.contains("source") && ext["source"].is_number_integer())
        out.push_back(ext["source"].get<int>());
  return out;
}

void markTexture(const Scene& s, std::vector<ImageUse>& uses, int texture, uint8_t use, int material) {
  for (int img : imagesOfTexture(s, texture)) {
    if (img < 0 || size_t(img) >= uses.size()) continue;
    ImageUse& u = uses[size_t(img)];
    u.use |= use;
    if (u.material < 0) u.material = material;
  }
}

void walkExtension(const Scene& s, std::vector<ImageUse>& uses, const Json& j, int material) {
  if (j.is_object()) {
    for (const auto& [key, v] : j.items()) {
      if (v.is_object() && key.size() > 7 && key.compare(key.size() - 7, 7, "Texture") == 0 && v.contains("index") &&
          v["index"].is_number_integer()) {
        uint8_t use = colorKeys().count(key) ? kColor : kData;
        if (key == "normalTexture" || key == "clearcoatNormalTexture") use |= kNormal;
        markTexture(s, uses, v["index"].get<int>(), use, material);
      } else {
        walkExtension(s, uses, v, material);
      }
    }
  } else if (j.is_array()) {
    for (const Json& v : j) walkExtension(s, uses, v, material);
  }
}

std::vector<ImageUse> collectUses(const Scene& s) {
  std::vector<ImageUse> uses(s.images.size());
  for (size_t mi = 0; mi < s.materials.size(); ++mi) {
    const Material& m = s.materials[mi];
    const int i = int(mi);
    markTexture(s, uses, m.baseColorTexture.texture, kColor, i);
    markTexture(s, uses, m.emissiveTexture.texture, kColor, i);
    markTexture(s, uses, m.metallicRoughnessTexture.texture, kData, i);
    markTexture(s, uses, m.occlusionTexture.texture, kData, i);
    markTexture(s, uses, m.normalTexture.texture, kData | kNormal, i);
    walkExtension(s, uses, m.extensions, i);
    walkExtension(s, uses, m.pbrExtensions, i);
  }
  return uses;
}

const char* codecFormat(const std::string& mime) {
  if (mime == "image/png") return "png";
  if (mime == "image/jpeg") return "jpeg";
  if (mime == "image/webp") return "webp";
  return nullptr;
}

std::vector<uint8_t> placeholderPng(bool normal) {
  const float px[4] = {normal ? 128.0f / 255.0f : 1.0f, normal ? 128.0f / 255.0f : 1.0f, 1.0f, 1.0f};
  std::vector<uint8_t> bytes;
  std::string error;
  if (!imageCodec().encode("png", 1, 1, 4, SampleType::Uint8, px, &bytes, &error))
    throw AssetError("", "cannot encode a placeholder PNG: " + error);
  return bytes;
}

// Fits the decoded image inside maxSize × maxSize.
void resizeImage(DecodedImage& d, int maxSize, bool color, int& nw, int& nh) {
  const int w = d.width, h = d.height, nc = d.channels;
  const double scale = double(maxSize) / double(std::max(w, h));
  nw = std::max(1, int(std::lround(w * scale)));
  nh = std::max(1, int(std::lround(h * scale)));
  const int alpha = d.alphaChannel >= 0 ? d.alphaChannel : (nc == 4 ? 3 : nc == 2 ? 1 : -1);
  std::vector<float>& p = d.pixels;
  const size_t n = size_t(w) * size_t(h);
  if (color) {
    for (size_t i = 0; i < n; ++i) {
      float* px = &p[i * size_t(nc)];
      const float a = alpha >= 0 ? px[alpha] : 1.0f;
      for (int c = 0; c < nc; ++c)
        if (c != alpha) px[c] = srgbToLinear(px[c]) * a;
    }
  }
  // Large reductions first halve with a 2x2 box (exact averaging, cheap),
  // while the image stays at least twice the target; lanczos3 does the rest.
  // A one-step lanczos3 from 2048 to 256 costs ~60x more for the same result
  // within a quantization step.
  std::vector<float> cur = std::move(p);
  int cw = w, ch = h;
  while (cw >= 4 * nw && ch >= 4 * nh) {
    cur = halveBox(cur, cw, ch, nc);
    cw = (cw + 1) / 2, ch = (ch + 1) / 2;
  }
  std::vector<float> out = resampleLanczos3(cur, cw, ch, nc, nw, nh);
  const size_t m = size_t(nw) * size_t(nh);
  for (size_t i = 0; i < m; ++i) {
    float* px = &out[i * size_t(nc)];
    for (int c = 0; c < nc; ++c) px[c] = std::clamp(px[c], 0.0f, 1.0f);
    if (!color) continue;
    const float a = alpha >= 0 ? px[alpha] : 1.0f;
    for (int c = 0; c < nc; ++c)
      if (c != alpha) px[c] = a > 0 ? linearToSrgb(std::min(px[c] / a, 1.0f)) : 0.0f;
  }
  d.pixels = std::move(out);
  d.width = nw;
  d.height = nh;
}

std::string describeImage(const Scene& s, size_t i) {
  const Image& img = s.images[i];
  std::string d = "image " + std::to_string(i);
  if (!img.name.empty()) d += " '" + img.name + "'";
  if (!img.uri.empty()) d += " (" + img.uri + ")";
  return d;
}

std::string describeMaterial(const Scene& s, int m) {
  if (m < 0) return "no material";
  std::string d = "material " + std::to_string(m);
  if (!s.materials[size_t(m)].name.empty()) d += " '" + s.materials[size_t(m)].name + "'";
  return d;
}

// Merges byte-identical images; returns how many were removed.
int dedupImages(Scene& s) {
  std::map<std::pair<uint64_t, size_t>, std::vector<size_t>> byHash;
  std::vector<int> target(s.images.size());
  for (size_t i = 0; i < s.images.size(); ++i) {
    target[i] = int(i);
    const Image& img = s.images[i];
    if (img.data.empty()) continue;
    auto& bucket = byHash[{fnv1a64(img.data.data(), img.data.size()), img.data.size()}];
    for (size_t j : bucket)
      if (s.images[j].data == img.data && s.images[j].mimeType == img.mimeType) {
        target[i] = int(j);
        break;
      }
    if (target[i] == int(i)) bucket.push_back(i);
  }
  std::vector<int> newIndex(s.images.size(), -1);
  std::vector<Image> kept;
  for (size_t i = 0; i < s.images.size(); ++i)
    if (target[i] == int(i)) {
      newIndex[i] = int(kept.size());
      kept.push_back(std::move(s.images[i]));
    }
  const int removed = int(s.images.size() - kept.size());
  if (removed == 0) {
    for (size_t i = 0; i < kept.size(); ++i) s.images[i] = std::move(kept[i]);
    return 0;
  }
  auto remap = [&](int old) {
    return old >= 0 && size_t(old) < target.size() ? newIndex[size_t(target[size_t(old)])] : old;
  };
  for (Texture& t : s.textures) {
    t.source = remap(t.source);
    if (t.extensions.is_object())
      for (auto& [name, ext] : t.extensions.items())
        if (ext.is_object() && ext.contains("source") && ext["source"].is_number_integer())
          ext["source"] = remap(ext["source"].get<int>());
  }
  s.images = std::move(kept);
  return removed;
}

}  // namespace

namespace {

// What decoding (and maybe resizing) one image gave; computed in parallel,
// applied to the Scene and the report in image order.
struct ImageOutcome {
  enum Kind { Untouched, DecodeFailed, Decoded, Resized } kind = Untouched;
  std::string error;
  std::vector<uint8_t> bytes;
  int width = 0, height = 0, newWidth = 0, newHeight = 0;
  bool color = false;
};

// A PNG or JPEG that needs no resize only has to prove that it decodes:
// libjpeg-turbo for a JPEG (jpeg_decodes.h), else stb_image (the runtime's
// reader), do that without the codec plugin, whose ~260 libraries take 0.3 s
// to load. Only a success is trusted; anything both refuse or cannot read
// (WebP, 16-bit variants) goes to the codec, which has the last word as
// before.
bool decodedWithoutCodec(const Image& img, const ToonOptions& options, ImageOutcome& o) {
  const std::string sniffed = sniffImageType(img.data);
  if ((img.mimeType != "image/png" && img.mimeType != "image/jpeg") || sniffed != img.mimeType) return false;
  if (img.data.size() > size_t(INT_MAX)) return false;
  int w = 0, h = 0, n = 0;
  const auto* bytes = reinterpret_cast<const stbi_uc*>(img.data.data());
  if (!stbi_info_from_memory(bytes, int(img.data.size()), &w, &h, &n) || w <= 0 || h <= 0) return false;
  if (options.maxTextureSize > 0 && std::max(w, h) > options.maxTextureSize) return false;
  // A JPEG that libjpeg-turbo reads without a warning decodes (half stb's
  // time on the asset yard's); stb has the word on the rest.
  if (img.mimeType != "image/jpeg" || !jpegDecodes(img.data.data(), img.data.size())) {
    stbi_uc* pixels = stbi_load_from_memory(bytes, int(img.data.size()), &w, &h, &n, 0);
    if (!pixels) return false;
    stbi_image_free(pixels);
  }
  o.kind = ImageOutcome::Decoded;
  o.width = w;
  o.height = h;
  return true;
}

ImageOutcome processImage(const Image& img, const ImageUse& u, const ToonOptions& options, const ImageCodec& codec,
                          const char* format) {
  ImageOutcome o;
  DecodedImage d;
  if (!codec.decode(img.data.data(), img.data.size(), format, &d, &o.error)) {
    o.kind = ImageOutcome::DecodeFailed;
    return o;
  }
  o.kind = ImageOutcome::Decoded;
  o.width = d.width;
  o.height = d.height;
  if (options.maxTextureSize <= 0 || std::max(d.width, d.height) <= options.maxTextureSize) return o;
  o.color = (u.use & kColor) != 0;
  resizeImage(d, options.maxTextureSize, o.color, o.newWidth, o.newHeight);
  const SampleType type = d.uint16Samples && std::string(format) == "png" ? SampleType::Uint16 : SampleType::Uint8;
  if (!codec.encode(format, o.newWidth, o.newHeight, d.channels, type, d.pixels.data(), &o.bytes, &o.error))
    throw AssetError("", "encode failed: " + o.error);  // rethrown with the image's pointer below
  o.kind = ImageOutcome::Resized;
  return o;
}

}  // namespace

TextureReport processTextures(Scene& scene, const ToonOptions& options) {
  TextureReport report;
  // Image indices also live in root extensions this pass does not remap
  // (VRM thumbnails, image-based lights): then images keep their places.
  const bool rootIndexesImages =
      scene.extensions.is_object() && (scene.extensions.contains("VRMC_vrm") || scene.extensions.contains("VRM") ||
                                       scene.extensions.contains("EXT_lights_image_based"));
  if (options.dedupImages && !rootIndexesImages) report.imagesDeduplicated = dedupImages(scene);
  const std::vector<ImageUse> uses = collectUses(scene);

  // Which images need the codec: referenced, with data, in a format it reads.
  std::vector<size_t> work;
  for (size_t i = 0; i < scene.images.size(); ++i)
    if (uses[i].use != 0 && !scene.images[i].data.empty() && codecFormat(scene.images[i].mimeType)) work.push_back(i);

  // Decode / resize / encode in parallel; each image on its own, so the
  // result does not depend on the thread count.
  std::vector<ImageOutcome> outcomes(scene.images.size());
  std::vector<std::string> encodeErrors(scene.images.size());
  std::vector<std::exception_ptr> crashes(scene.images.size());  // anything else, rethrown after the join
  std::vector<uint8_t> settled(scene.images.size(), 0);
  parallelFor(work.size(), options.threads,
              [&](size_t k) { settled[work[k]] = decodedWithoutCodec(scene.images[work[k]], options, outcomes[work[k]]); });
  std::erase_if(work, [&](size_t i) { return settled[i] != 0; });
  if (!work.empty()) {
    const ImageCodec& codec = imageCodec();
    parallelFor(work.size(), options.threads, [&](size_t k) {
      const size_t i = work[k];
      try {
        outcomes[i] = processImage(scene.images[i], uses[i], options, codec, codecFormat(scene.images[i].mimeType));
      } catch (const AssetError& e) {
        encodeErrors[i] = e.message();
      } catch (...) {
        crashes[i] = std::current_exception();
      }
    });
    // Anything else is rethrown for the lowest image index, whichever thread saw it first.
    for (const std::exception_ptr& e : crashes)
      if (e) std::rethrow_exception(e);
  }

  for (size_t i = 0; i < scene.images.size(); ++i) {
    const ImageUse& u = uses[i];
    if (u.use == 0) continue;
    Image& img = scene.images[i];
    const std::string pointer = "/images/" + std::to_string(i);
    auto failed = [&](const std::string& what) {
      const std::string message =
          describeImage(scene, i) + " used by " + describeMaterial(scene, u.material) + ": " + what;
      if (!options.allowMissingTextures) throw AssetError(pointer, message);
      report.warnings.push_back(pointer + ": " + message + "; replaced by a 1x1 placeholder");
      img.data = placeholderPng((u.use & kNormal) != 0 && (u.use & kColor) == 0);
      img.mimeType = "image/png";
    };
    if (img.data.empty()) {
      failed("is missing (no image data)");
      continue;
    }
    if (!codecFormat(img.mimeType)) {
      ++report.imagesSkipped;
      continue;
    }
    if (!encodeErrors[i].empty()) throw AssetError(pointer, describeImage(scene, i) + ": " + encodeErrors[i]);
    ImageOutcome& o = outcomes[i];
    if (o.kind == ImageOutcome::DecodeFailed) {
      failed("cannot decode " + img.mimeType + (o.error.empty() ? std::string() : ": " + o.error));
      continue;
    }
    ++report.imagesDecoded;
    if (o.kind != ImageOutcome::Resized) continue;
    img.data = std::move(o.bytes);
    ++report.imagesResized;
    report.resized.push_back({{"image", int(i)},
                              {"from", {o.width, o.height}},
                              {"to", {o.newWidth, o.newHeight}},
                              {"space", o.color ? "sRGB" : "linear"}});
  }
  return report;
}

}  // namespace toonbake
