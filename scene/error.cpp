#include "scene/error.h"

namespace toonbake {

namespace {
std::string formatError(const std::string& file, const std::string& pointer, const std::string& message) {
  std::string s = file;
  if (!file.empty()) s += ": ";
  if (!pointer.empty()) {
    s += pointer;
    s += ": ";
  }
  s += message;
  return s;
}
}  // namespace

AssetError::AssetError(std::string file, std::string pointer, std::string message)
    : std::runtime_error(formatError(file, pointer, message)),
      file_(std::move(file)),
      pointer_(std::move(pointer)),
      message_(std::move(message)) {}

}  // namespace toonbake
