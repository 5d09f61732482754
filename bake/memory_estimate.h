// What one bake may hold at its peak, estimated before the asset is loaded,
// for batch's --max-memory: the budget reserves this much per asset so that
// huge assets do not load at once.
#pragma once

#include <cstdint>
#include <filesystem>

namespace toonbake {

// Bytes a bake of `input` with `threads` pass threads may hold above the
// process's own baseline (code, libraries): the input and the files it
// references, kBytesPerInputByte each (the Scene, the baked copy, the encoded
// output), plus the decoded images that can be in flight at once (the
// `threads` largest, kBytesPerPixel each: RGBA floats and the resized copy).
// Image sizes come from PNG and JPEG headers, external or embedded; other
// formats count their compressed bytes as pixels. An input that cannot be
// read or parsed gets kBytesPerInputByte x its size (its bake will fail).
uint64_t estimateBakeMemory(const std::filesystem::path& input, int threads);

inline constexpr uint64_t kBytesPerInputByte = 12;
inline constexpr uint64_t kBytesPerPixel = 32;

}  // namespace toonbake
