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

}  // namespace toonbake
