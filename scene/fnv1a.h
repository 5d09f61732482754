// FNV-1a, 64-bit: a hash that is the same on every machine and run (std::hash
// is not), for content keys whose collisions the caller settles by comparing
// the content itself.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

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

// The same step over 8-byte words, then the bytes left one by one: not the
// byte-wise hash, but several times faster over large buffers (a byte-wise
// hash of every vertex stream was 15 % of the writer's time).
inline uint64_t fnv1a64Words(const void* data, size_t size, uint64_t seed = kFnv1aOffset) {
  const auto* p = static_cast<const uint8_t*>(data);
  uint64_t h = seed;
  size_t i = 0;
  for (; i + 8 <= size; i += 8) {
    uint64_t word;
    std::memcpy(&word, p + i, 8);
    h = (h ^ word) * 0x100000001b3ull;
  }
  return fnv1a64(p + i, size - i, h);
}

}  // namespace toonbake
