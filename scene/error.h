// The one error type for bad input and failed output. It carries the file and
// the JSON pointer of the offending element so the CLI can print one line:
//   toonbake: error: scene.gltf: /accessors/3: reads 240 bytes past the end of bufferView 2
// Passes work on a Scene and do not know its file: they throw with the pointer
// only, and the pipeline names the file (inFile) on the way out.
#pragma once

#include <stdexcept>
#include <string>

namespace toonbake {

class AssetError : public std::runtime_error {
 public:
  // pointer: a JSON pointer ("/accessors/3") or "" when the whole file is meant.
  AssetError(std::string file, std::string pointer, std::string message);
  // A pass's refusal: the file is named later by whoever knows it (inFile).
  AssetError(std::string pointer, std::string message) : AssetError("", std::move(pointer), std::move(message)) {}

  const std::string& file() const { return file_; }
  const std::string& pointer() const { return pointer_; }
  const std::string& message() const { return message_; }

  // This error naming `file`, unless it already names one.
  AssetError inFile(const std::string& file) const {
    return file_.empty() ? AssetError(file, pointer_, message_) : *this;
  }

 private:
  std::string file_, pointer_, message_;
};

// A bad --config file: the same error, reported as a usage error (exit 2).
class ConfigError : public AssetError {
 public:
  using AssetError::AssetError;
};

}  // namespace toonbake
