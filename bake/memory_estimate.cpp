#include "bake/memory_estimate.h"

#include <algorithm>
#include <functional>
#include <span>
#include <vector>

#include "scene/error.h"
#include "scene/file_access.h"
#include "scene/glb_container.h"
#include "scene/image_type.h"
#include "scene/referenced_files.h"

namespace toonbake {

namespace fs = std::filesystem;

namespace {
uint64_t pixelsOf(std::span<const uint8_t> image) {
  if (const std::optional<ImageSize> size = sniffImageSize(image)) return uint64_t(size->width) * size->height;
  return image.size();
}

// The bytes of an image stored in a bufferView of the GLB's BIN chunk, or an empty span.
std::span<const uint8_t> embeddedImage(const Json& doc, const Json& image, std::span<const uint8_t> bin) {
  if (!image.contains("bufferView") || !image["bufferView"].is_number_unsigned()) return {};
  const Json* views = doc.contains("bufferViews") && doc["bufferViews"].is_array() ? &doc["bufferViews"] : nullptr;
  const uint64_t index = image["bufferView"].get<uint64_t>();
  if (!views || index >= views->size() || !(*views)[index].is_object()) return {};
  const Json& view = (*views)[index];
  if (view.value("buffer", Json(-1)) != Json(0)) return {};  // only the BIN chunk (buffer 0) is in memory here
  const Json offsetJson = view.value("byteOffset", Json(0)), lengthJson = view.value("byteLength", Json(0));
  if (!offsetJson.is_number_unsigned() || !lengthJson.is_number_unsigned()) return {};
  const uint64_t offset = offsetJson.get<uint64_t>(), length = lengthJson.get<uint64_t>();
  if (offset > bin.size() || length > bin.size() - offset) return {};
  return bin.subspan(size_t(offset), size_t(length));
}
}  // namespace

uint64_t estimateBakeMemory(const fs::path& input, int threads) {
  std::error_code ec;
  const uint64_t fileBytes = fs::file_size(input, ec);
  const uint64_t fallback = kBytesPerInputByte * (ec ? 0 : fileBytes);
  try {
    const std::string display = input.filename().string();
    const ByteVector bytes = readWholeFile(input, display, "");
    std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    std::span<const uint8_t> bin;
    if (looksLikeGlb(bytes)) {
      const GlbChunks glb = parseGlb(bytes, display);
      text = glb.json;
      bin = glb.bin;
    }
    const Json doc = Json::parse(text.begin(), text.end(), nullptr, false);
    if (!doc.is_object()) return fallback;

    uint64_t inputBytes = bytes.size();
    std::vector<uint64_t> imagePixels;
    fs::path dir = input.parent_path();
    if (dir.empty()) dir = ".";
    forEachReferencedFile(doc, dir, display, [&](const ReferencedFile& file) {
      inputBytes += file.bytes.size();
      if (file.array == "images") imagePixels.push_back(pixelsOf(file.bytes));
    });
    if (doc.contains("images") && doc["images"].is_array())
      for (const Json& image : doc["images"])
        if (image.is_object() && !image.contains("uri"))
          if (const std::span<const uint8_t> embedded = embeddedImage(doc, image, bin); !embedded.empty())
            imagePixels.push_back(pixelsOf(embedded));

    // The images decoded at once: one per pass thread, the largest first.
    std::sort(imagePixels.begin(), imagePixels.end(), std::greater<>());
    uint64_t inFlight = 0;
    for (size_t i = 0; i < imagePixels.size() && i < size_t(std::max(threads, 1)); ++i) inFlight += imagePixels[i];
    return kBytesPerInputByte * inputBytes + kBytesPerPixel * inFlight;
  } catch (const AssetError&) {
    return fallback;
  }
}

}  // namespace toonbake
