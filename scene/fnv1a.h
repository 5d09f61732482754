// FNV-1a, 64-bit: a hash that is the same on every machine and run (std::hash
// is not), for content keys whose collisions the caller settles by comparing
// the content itself.
#pragma once

#include <cstddef>
#include <cstdint>

namespace toonbake {

inline constexpr uint64_t kFnv1aOffset = 0xcbf29ce484222325ull;

// Continue a hash over more bytes by passing the previous result as seed.
inline uint64_t fnv1a64(const void* data, size_t size, uint64_t seed = kFnv1aOffset) {
  const auto* p = static_cast<const uint8_t*>(data);
  uint64_t h = seed;
  for (size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ull;
  }
  return h;
}

}  // namespace toonbake
