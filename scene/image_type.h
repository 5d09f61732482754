// An image's MIME type from its first bytes, for the loader (an image with no
// mimeType) and the writer (an image a pass made without one). One table, so
// both name the same formats the same way.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace toonbake {

// "image/png", "image/jpeg", "image/webp", "image/ktx2", "image/avif",
// "image/vnd-ms.dds", or "" when the bytes are none of these.
std::string sniffImageType(const std::vector<uint8_t>& bytes);

}  // namespace toonbake
