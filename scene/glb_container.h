// The GLB container: 12-byte header, a JSON chunk, an optional BIN chunk.
// Checked strictly before anything is allocated from its lengths.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace toonbake {

struct GlbChunks {
  std::string_view json;
  std::span<const uint8_t> bin;  // empty when there is no BIN chunk
  bool hasBin = false;
};

bool looksLikeGlb(std::span<const uint8_t> bytes);

// Views into `bytes`; throws AssetError(file, "", ...) on any container fault.
GlbChunks parseGlb(std::span<const uint8_t> bytes, const std::string& file);

}  // namespace toonbake
