// PNG encode/decode (stb), side-by-side stereo layout, image differences
// (declared in renderer.h). Differences are over RGB; alpha is always 255.
#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <stb_image.h>
#include <stb_image_write.h>

#include "toonbake/renderer.h"

namespace toonbake::rt {

RenderedImage sideBySide(const RenderedImage& image) {
  RenderedImage out;
  out.width = image.width * image.layers;
  out.height = image.height;
  out.rgba.resize(size_t(out.width) * out.height * 4);
  for (uint32_t layer = 0; layer < image.layers; ++layer)
    for (uint32_t y = 0; y < image.height; ++y) {
      const uint8_t* src = &image.rgba[((size_t(layer) * image.height + y) * image.width) * 4];
      uint8_t* dst = &out.rgba[(size_t(y) * out.width + size_t(layer) * image.width) * 4];
      std::copy(src, src + size_t(image.width) * 4, dst);
    }
  return out;
}

std::vector<uint8_t> encodePng(const RenderedImage& image) {
  std::vector<uint8_t> bytes;
  const int height = int(image.height * image.layers);
  stbi_write_png_to_func(
      [](void* context, void* data, int size) {
        auto* out = static_cast<std::vector<uint8_t>*>(context);
        out->insert(out->end(), static_cast<uint8_t*>(data), static_cast<uint8_t*>(data) + size);
      },
      &bytes, int(image.width), height, 4, image.rgba.data(), int(image.width) * 4);
  return bytes;
}

RenderedImage decodePng(const std::vector<uint8_t>& bytes, const std::string& name) {
  int w = 0, h = 0, n = 0;
  stbi_uc* pixels = stbi_load_from_memory(bytes.data(), int(bytes.size()), &w, &h, &n, 4);
  if (!pixels) throw LoadError(name, "", std::string("PNG does not decode: ") + stbi_failure_reason());
  RenderedImage image;
  image.width = uint32_t(w);
  image.height = uint32_t(h);
  image.rgba.assign(pixels, pixels + size_t(w) * size_t(h) * 4);
  stbi_image_free(pixels);
  return image;
}

ImageDifference compareImages(const RenderedImage& a, const RenderedImage& b, uint32_t tolerance) {
  ImageDifference d;
  d.tolerance = tolerance;
  if (a.width != b.width || a.height * a.layers != b.height * b.layers)
    throw std::invalid_argument("compareImages: the images differ in size");
  d.pixels = uint64_t(a.width) * a.height * a.layers;
  uint64_t sumAbs = 0, beyond = 0;
  double sumSq = 0;
  for (uint64_t p = 0; p < d.pixels; ++p) {
    int largest = 0;
    for (int c = 0; c < 3; ++c) {
      const int diff = std::abs(int(a.rgba[p * 4 + uint64_t(c)]) - int(b.rgba[p * 4 + uint64_t(c)]));
      sumAbs += uint64_t(diff);
      sumSq += double(diff) * diff;
      largest = std::max(largest, diff);
    }
    if (uint32_t(largest) > tolerance) ++beyond;
  }
  const double samples = double(d.pixels) * 3;
  d.meanAbsoluteDifference = d.pixels ? double(sumAbs) / samples : 0;
  d.pixelsBeyondTolerance = d.pixels ? double(beyond) / double(d.pixels) : 0;
  const double mse = d.pixels ? sumSq / samples : 0;
  d.psnr = mse > 0 ? 10.0 * std::log10(255.0 * 255.0 / mse) : 999.0;
  return d;
}

RenderedImage differencePicture(const RenderedImage& a, const RenderedImage& b) {
  const RenderedImage sa = sideBySide(a), sb = sideBySide(b);
  RenderedImage out;
  out.width = sa.width * 3;
  out.height = sa.height;
  out.rgba.assign(size_t(out.width) * out.height * 4, 255);
  for (uint32_t y = 0; y < sa.height; ++y)
    for (uint32_t x = 0; x < sa.width; ++x) {
      const size_t s = (size_t(y) * sa.width + x) * 4;
      uint8_t* row = &out.rgba[size_t(y) * out.width * 4];
      for (int c = 0; c < 3; ++c) {
        row[x * 4 + uint32_t(c)] = sa.rgba[s + size_t(c)];
        row[(sa.width + x) * 4 + uint32_t(c)] = sb.rgba[s + size_t(c)];
        const int diff = std::abs(int(sa.rgba[s + size_t(c)]) - int(sb.rgba[s + size_t(c)]));
        row[(2 * sa.width + x) * 4 + uint32_t(c)] = uint8_t(std::min(255, diff * 4));
      }
    }
  return out;
}

}  // namespace toonbake::rt
