// The input format of fuzz_gltf (docs/fuzzing.md): one .gltf JSON document
// plus a few named side files (.bin buffers, images, Draco / meshopt
// payloads), packed into one byte string. Every byte string decodes:
//
//   input := chunk*
//   chunk := length (uint32, little-endian)  payload (length bytes)
//
//   - a length longer than what remains is clipped to what remains; fewer
//     than 4 bytes left end the input;
//   - chunk 0 is the JSON document (empty when the input is empty);
//   - every later chunk is a side file: name '\0' bytes. The name is a
//     relative path of 1..4 '/'-separated segments, each 1..128 bytes of
//     anything but NUL, control characters and '/', none "." or "..";
//     a chunk without '\0' or with a bad name is skipped;
//   - at most kMaxSideFiles side files are kept (the later ones are
//     skipped); a repeated name replaces the earlier file.
//
// tests/fuzz/pack_gltf.py writes this format; seed_corpus.sh uses it.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

namespace toonbake::fuzz {

inline constexpr size_t kMaxSideFiles = 8;

struct SideFile {
  std::string name;
  const uint8_t* data = nullptr;
  size_t size = 0;
};

struct VirtualFiles {
  const uint8_t* json = nullptr;
  size_t jsonSize = 0;
  std::vector<SideFile> files;
};

inline bool validSideFileName(std::string_view name) {
  if (name.empty()) return false;
  int segments = 0;
  size_t start = 0;
  while (true) {
    const size_t slash = name.find('/', start);
    const std::string_view seg =
        name.substr(start, slash == std::string_view::npos ? std::string_view::npos : slash - start);
    if (seg.empty() || seg.size() > 128 || seg == "." || seg == "..") return false;
    for (char ch : seg)
      if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f) return false;
    if (++segments > 4) return false;
    if (slash == std::string_view::npos) return true;
    start = slash + 1;
  }
}

inline VirtualFiles splitVirtualFiles(const uint8_t* data, size_t size) {
  VirtualFiles out;
  size_t at = 0;
  bool first = true;
  while (size - at >= 4) {
    uint32_t length;
    std::memcpy(&length, data + at, 4);  // little-endian hosts only (x86-64, arm64)
    at += 4;
    const size_t n = std::min<size_t>(length, size - at);
    const uint8_t* payload = data + at;
    at += n;
    if (first) {
      out.json = payload;
      out.jsonSize = n;
      first = false;
      continue;
    }
    const void* nul = std::memchr(payload, 0, n);
    if (!nul) continue;
    const size_t nameSize = size_t(static_cast<const uint8_t*>(nul) - payload);
    std::string name(reinterpret_cast<const char*>(payload), nameSize);
    if (!validSideFileName(name)) continue;
    SideFile f{std::move(name), payload + nameSize + 1, n - nameSize - 1};
    bool replaced = false;
    for (SideFile& existing : out.files)
      if (existing.name == f.name) {
        existing = f;
        replaced = true;
      }
    if (!replaced && out.files.size() < kMaxSideFiles) out.files.push_back(std::move(f));
  }
  return out;
}

}  // namespace toonbake::fuzz
