// SHA-256, for content-addressed cache keys (collisions must not be a
// practical concern, so no shortcut hash).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace toonbake {

class Sha256 {
 public:
  Sha256();
  void update(std::span<const uint8_t> bytes);
  void update(std::string_view text) {
    update(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(text.data()), text.size()));
  }
  // Lower-case hex of the 32-byte digest. The object cannot be updated after.
  std::string hexDigest();

 private:
  void block(const uint8_t* p);
  std::array<uint32_t, 8> h_;
  std::array<uint8_t, 64> buffer_{};
  size_t buffered_ = 0;
  uint64_t length_ = 0;
};

// The lower-case hex SHA-256 of `bytes`.
inline std::string sha256Hex(std::span<const uint8_t> bytes) {
  Sha256 h;
  h.update(bytes);
  return h.hexDigest();
}

}  // namespace toonbake
