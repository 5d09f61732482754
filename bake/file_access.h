// Reading an asset's own files, and nothing else: URIs in an asset are
// untrusted, so they resolve only to files inside the asset's directory.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace toonbake {

// Reads a whole file. Throws AssetError(displayName, pointer, ...) on failure.
std::vector<uint8_t> readWholeFile(const std::filesystem::path& path, const std::string& displayName,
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
