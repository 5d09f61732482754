// The one error type for bad input and failed output. It carries the file and
// the JSON pointer of the offending element so the CLI can print one line:
//   toonbake: error: scene.gltf: /accessors/3: reads 240 bytes past the end of bufferView 2
#pragma once

#include <stdexcept>
#include <string>

namespace toonbake {

class AssetError : public std::runtime_error {
 public:
  // pointer: a JSON pointer ("/accessors/3") or "" when the whole file is meant.
  AssetError(std::string file, std::string pointer, std::string message);

  const std::string& file() const { return file_; }
  const std::string& pointer() const { return pointer_; }
  const std::string& message() const { return message_; }

 private:
  std::string file_, pointer_, message_;
};

}  // namespace toonbake
