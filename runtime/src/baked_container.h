// The container layer of the runtime loader: a .glb (JSON + BIN chunks) or a
// .gltf whose buffers are files next to it. Refuses truncated or oversized
// chunks, JSON nested deeper than 64 levels (nlohmann's parser recurses),
// data: URIs and URIs leaving the file's directory.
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

}  // namespace toonbake::rt
