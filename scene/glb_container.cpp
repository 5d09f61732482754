#include "scene/glb_container.h"

#include <cstring>

#include "scene/error.h"

namespace toonbake {

namespace {
constexpr uint32_t kMagic = 0x46546C67;      // "glTF"
constexpr uint32_t kChunkJson = 0x4E4F534A;  // "JSON"
constexpr uint32_t kChunkBin = 0x004E4942;   // "BIN\0"

uint32_t readU32(const uint8_t* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;  // GLB is little-endian, as is every machine we build for
}
}  // namespace

bool looksLikeGlb(std::span<const uint8_t> bytes) { return bytes.size() >= 4 && readU32(bytes.data()) == kMagic; }

GlbChunks parseGlb(std::span<const uint8_t> bytes, const std::string& file) {
  auto fail = [&](const std::string& msg) { return AssetError(file, "", "GLB: " + msg); };
  if (bytes.size() < 12)
    throw fail("file too short for the 12-byte header (" + std::to_string(bytes.size()) + " bytes)");
  if (readU32(bytes.data()) != kMagic) throw fail("bad magic");
  const uint32_t version = readU32(bytes.data() + 4);
  if (version != 2) throw fail("unsupported container version " + std::to_string(version) + " (only 2)");
  const uint32_t length = readU32(bytes.data() + 8);
  if (length > bytes.size())
    throw fail("header length " + std::to_string(length) + " is larger than the file (" + std::to_string(bytes.size()) +
               " bytes)");
  if (length < 12) throw fail("header length " + std::to_string(length) + " is smaller than the header");
  // Bytes after the declared length are ignored (the validator only warns).
  bytes = bytes.first(length);
  if (length % 4 != 0) throw fail("length " + std::to_string(length) + " is not a multiple of 4");

  GlbChunks chunks;
  bool haveJson = false;
  size_t offset = 12;
  int index = 0;
  while (offset < bytes.size()) {
    if (bytes.size() - offset < 8) throw fail("truncated chunk header at byte " + std::to_string(offset));
    const uint32_t chunkLength = readU32(bytes.data() + offset);
    const uint32_t chunkType = readU32(bytes.data() + offset + 4);
    offset += 8;
    if (chunkLength > bytes.size() - offset)
      throw fail("chunk " + std::to_string(index) + " length " + std::to_string(chunkLength) +
                 " runs past the end of the file");
    if (chunkLength % 4 != 0)
      throw fail("chunk " + std::to_string(index) + " length " + std::to_string(chunkLength) +
                 " is not a multiple of 4");
    const uint8_t* data = bytes.data() + offset;
    if (index == 0) {
      if (chunkType != kChunkJson) throw fail("first chunk is not JSON");
      if (chunkLength == 0) throw fail("JSON chunk is empty");
      chunks.json = std::string_view(reinterpret_cast<const char*>(data), chunkLength);
      haveJson = true;
    } else if (chunkType == kChunkJson) {
      throw fail("more than one JSON chunk");
    } else if (chunkType == kChunkBin) {
      if (index != 1) throw fail("BIN chunk must directly follow the JSON chunk");
      if (chunks.hasBin) throw fail("more than one BIN chunk");
      chunks.bin = std::span<const uint8_t>(data, chunkLength);
      chunks.hasBin = true;
    }
    // Unknown chunk types are skipped, as the specification says.
    offset += chunkLength;
    ++index;
  }
  if (!haveJson) throw fail("no JSON chunk");
  return chunks;
}

}  // namespace toonbake
