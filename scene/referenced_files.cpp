#include "scene/referenced_files.h"

namespace toonbake {

void forEachReferencedFile(const Json& doc, const std::filesystem::path& assetDir, const std::string& displayName,
                           const std::function<void(const ReferencedFile&)>& visit) {
  if (!doc.is_object()) return;
  for (const char* array : {"buffers", "images"}) {
    auto list = doc.find(array);
    if (list == doc.end() || !list->is_array()) continue;
    for (size_t i = 0; i < list->size(); ++i) {
      const Json& item = (*list)[i];
      if (!item.is_object() || !item.contains("uri") || !item["uri"].is_string()) continue;
      ReferencedFile file{array, i, item["uri"].get<std::string>(), {}};
      if (isDataUri(file.uri)) continue;
      const std::string pointer = std::string("/") + array + "/" + std::to_string(i) + "/uri";
      file.bytes =
          readResolvedAssetFile(resolveAssetUri(assetDir, file.uri, displayName, pointer), displayName, pointer);
      visit(file);
    }
  }
}

}  // namespace toonbake
