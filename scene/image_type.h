// An image's MIME type from its first bytes, for the loader (an image with no
// mimeType) and the writer (an image a pass made without one). One table, so
// both name the same formats the same way.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace toonbake {

// "image/png", "image/jpeg", "image/webp", "image/ktx2", "image/avif",
// "image/vnd-ms.dds", or "" when the bytes are none of these.
std::string sniffImageType(const std::vector<uint8_t>& bytes);

// Width and height from a PNG's IHDR or a JPEG's frame header (SOFn), read
// from the first bytes without decoding; nullopt for other formats or when
// the header is not there. For estimates made before loading (batch's memory
// budget), never for decoding.
struct ImageSize {
  uint32_t width = 0, height = 0;
};
std::optional<ImageSize> sniffImageSize(std::span<const uint8_t> bytes);

}  // namespace toonbake
