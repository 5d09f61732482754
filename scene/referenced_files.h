// The files a glTF document names by URI (its buffers and images), resolved
// inside the asset's folder the way the loader resolves them and read. For
// what must know an asset's whole input before loading it: the batch cache's
// key and batch's memory estimate.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include "scene/file_access.h"
#include "scene/scene.h"

namespace toonbake {

struct ReferencedFile {
  std::string array;  // "buffers" or "images"
  size_t index = 0;
  std::string uri;
  ByteVector bytes;
};

// Calls `visit` for every buffer and image of `doc` with a file URI, in
// document order (buffers first); data: URIs are part of the document and
// skipped. Throws AssetError(displayName, "/<array>/<i>/uri", ...) when a file
// is outside `assetDir` or cannot be read.
void forEachReferencedFile(const Json& doc, const std::filesystem::path& assetDir, const std::string& displayName,
                           const std::function<void(const ReferencedFile&)>& visit);

}  // namespace toonbake
