#include "scene/image_type.h"

#include <initializer_list>

namespace toonbake {

std::string sniffImageType(const std::vector<uint8_t>& b) {
  auto starts = [&](std::initializer_list<uint8_t> sig, size_t at = 0) {
    if (b.size() < at + sig.size()) return false;
    size_t k = at;
    for (uint8_t x : sig)
      if (b[k++] != x) return false;
    return true;
  };
  if (starts({0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A})) return "image/png";
  if (starts({0xFF, 0xD8, 0xFF})) return "image/jpeg";
  if (starts({'R', 'I', 'F', 'F'}) && starts({'W', 'E', 'B', 'P'}, 8)) return "image/webp";
  if (starts({0xAB, 'K', 'T', 'X', ' ', '2', '0', 0xBB})) return "image/ktx2";
  if (starts({'f', 't', 'y', 'p', 'a', 'v', 'i', 'f'}, 4)) return "image/avif";
  if (starts({'D', 'D', 'S', ' '})) return "image/vnd-ms.dds";
  return "";
}

namespace {
uint32_t bigEndian(std::span<const uint8_t> b, size_t at, int bytes) {
  uint32_t v = 0;
  for (int k = 0; k < bytes; ++k) v = (v << 8) | b[at + size_t(k)];
  return v;
}
}  // namespace

std::optional<ImageSize> sniffImageSize(std::span<const uint8_t> b) {
  // PNG: signature, then the IHDR chunk (length, "IHDR", width, height).
  if (b.size() >= 24 && b[0] == 0x89 && b[1] == 'P' && b[12] == 'I' && b[13] == 'H' && b[14] == 'D' && b[15] == 'R')
    return ImageSize{bigEndian(b, 16, 4), bigEndian(b, 20, 4)};
  if (b.size() < 4 || b[0] != 0xFF || b[1] != 0xD8) return std::nullopt;
  // JPEG: walk the marker segments to the first frame header. SOF0..SOF15 are
  // C0..CF except C4 (Huffman tables), C8 (reserved) and CC (arithmetic tables).
  size_t at = 2;
  while (at + 4 <= b.size()) {
    if (b[at] != 0xFF) return std::nullopt;
    const uint8_t marker = b[at + 1];
    if (marker == 0xFF) {  // fill byte
      ++at;
      continue;
    }
    if (marker == 0xD8 || (marker >= 0xD0 && marker <= 0xD7) || marker == 0x01) {  // no length
      at += 2;
      continue;
    }
    const uint32_t length = bigEndian(b, at + 2, 2);
    if (length < 2) return std::nullopt;
    if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC) {
      if (at + 9 > b.size()) return std::nullopt;
      return ImageSize{bigEndian(b, at + 7, 2), bigEndian(b, at + 5, 2)};
    }
    if (marker == 0xD9 || marker == 0xDA) return std::nullopt;  // end of image / scan data before any frame
    at += 2 + length;
  }
  return std::nullopt;
}

}  // namespace toonbake
