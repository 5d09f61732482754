// Reading an asset's own files, and nothing else: URIs in an asset are
// untrusted, so they resolve only to files inside the asset's directory.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace toonbake {

// std::allocator that leaves bytes uninitialised on resize: file contents are
// overwritten at once, and zero-filling a large asset first costs a full pass
// over its memory.
template <typename T>
struct DefaultInitAllocator : std::allocator<T> {
  template <typename U>
  struct rebind {
    using other = DefaultInitAllocator<U>;
  };
  DefaultInitAllocator() = default;
  template <typename U>
  DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}
  template <typename U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <typename U, typename... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
using ByteVector = std::vector<uint8_t, DefaultInitAllocator<uint8_t>>;

// Reads a whole file. Throws AssetError(displayName, pointer, ...) on failure.
ByteVector readWholeFile(const std::filesystem::path& path, const std::string& displayName, const std::string& pointer);

// Reads a file that resolveAssetUri returned (canonical, absolute), opening
// it without following any symlink on the way (openat + O_NOFOLLOW per
// component): a link swapped in between the check and the open is refused,
// not followed outside the asset's directory.
ByteVector readResolvedAssetFile(const std::filesystem::path& resolved, const std::string& displayName,
                                 const std::string& pointer);

bool isDataUri(const std::string& uri);

// Decodes `data:[<mime>][;base64],<payload>`. Throws AssetError naming pointer.
struct DataUri {
  std::string mimeType;
  std::vector<uint8_t> bytes;
};
DataUri decodeDataUri(const std::string& uri, const std::string& file, const std::string& pointer);

// Maps a relative URI reference to a path inside assetDir. Refuses absolute
// paths, schemes (http:, file:, C:), `..` segments, NUL, and anything that
// resolves (through symlinks too) outside assetDir. Percent-decodes.
std::filesystem::path resolveAssetUri(const std::filesystem::path& assetDir, const std::string& uri,
                                      const std::string& file, const std::string& pointer);

}  // namespace toonbake
