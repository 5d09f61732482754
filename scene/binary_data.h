// Buffers and buffer views of a glTF document, resolved to bytes and checked:
// every view lies inside its buffer, strides are legal, and
// EXT_meshopt_compression views are decoded up front so that accessors read
// them like any other view.
#pragma once

#include <cstdint>
#include <deque>
#include <filesystem>
#include <span>
#include <vector>

#include "scene/file_access.h"
#include "scene/glb_container.h"
#include "scene/json_fields.h"

namespace toonbake {

struct BufferViewData {
  std::span<const uint8_t> bytes;
  uint64_t byteOffset = 0;  // as declared, for the accessors' alignment check
  uint64_t byteLength = 0;  // as declared (bytes may be empty for a buffer without data)
  uint32_t byteStride = 0;  // 0: tightly packed
  int target = 0;           // 0 when absent
  bool hasData = true;      // false for a view into a meshopt fallback buffer without data
};

struct BinaryData {
  std::deque<ByteVector> owned;                   // storage for external, data-URI and decoded bytes
  std::vector<std::span<const uint8_t>> buffers;  // one per glTF buffer
  std::vector<bool> bufferHasData;
  std::vector<BufferViewData> views;
  bool usedMeshopt = false;
};

BinaryData loadBinaryData(const JsonContext& c, const Json& doc, const std::filesystem::path& assetDir,
                          const GlbChunks* glb);

}  // namespace toonbake
