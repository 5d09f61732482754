// The container layer of the runtime loader: a .glb (JSON + BIN chunks) or a
// .gltf whose buffers are files next to it. Refuses truncated or oversized
// chunks, JSON nested deeper than 64 levels (nlohmann's parser recurses),
// data: URIs and URIs leaving the file's directory (buffers and images alike).
#pragma once

#include <filesystem>
#include <vector>

#include "json_read.h"

namespace toonbake::rt {

struct Container {
  Json document;
  std::vector<std::vector<uint8_t>> buffers;  // one per glTF buffer, byteLength checked
};

Container readContainer(const std::filesystem::path& file, const JsonReader& reader);

// The bytes of a file a buffer or image `uri` names, at `pointer`: a plain
// relative path inside the asset file's directory (no data: URI, no "..",
// no absolute path, no percent-encoding or scheme), else an error.
std::vector<uint8_t> readAssetFile(const std::filesystem::path& assetFile, const std::string& uri,
                                   const JsonReader& reader, const std::string& pointer);

}  // namespace toonbake::rt
