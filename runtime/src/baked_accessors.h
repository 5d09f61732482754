// Accessor → stream for the runtime loader. Every bufferView and accessor
// range is checked against its buffer before a byte is read; float streams
// must be finite. Tight little-endian FLOAT data is handed out in place
// (no copy); strided, normalized-integer or 8-bit index data is converted once
// into BakedScene::converted. An accessor without a bufferView is zeros.
// Sparse accessors are refused: the toonbake writer never emits them.
#pragma once

#include <map>

#include "json_read.h"

namespace toonbake::rt {

class AccessorReader {
 public:
  AccessorReader(const JsonReader& reader, const Json& document, BakedScene& scene);

  // `components` allowed: a mask of 1 << n (VEC2 = 1 << 2, MAT4 = 1 << 16, ...).
  FloatStream floats(int accessor, unsigned componentMask, const std::string& usePointer);
  // Unsigned integer stream as floats (JOINTS_n): exact for values < 2^24.
  FloatStream integersAsFloats(int accessor, unsigned componentMask, const std::string& usePointer);
  IndexStream indices(int accessor, const std::string& usePointer);
  // COLOR_0: VEC3 or VEC4, float or normalized; always handed out as VEC4.
  FloatStream colors(int accessor, const std::string& usePointer);
  size_t accessorCount() const { return accessors_.size(); }
  // Element count of an existing accessor (index checked by the caller).
  size_t elements(int accessor) const { return accessors_[size_t(accessor)].count; }

 private:
  struct View {
    int buffer = -1;
    size_t offset = 0, length = 0, stride = 0;
  };
  void decodeMeshopt(const Json& extension, const std::string& pointer, const View& view);

  struct Accessor {
    int view = -1;
    size_t offset = 0, count = 0;
    int componentType = 0;
    unsigned components = 0;
    bool normalized = false;
  };
  const Accessor& accessor(int index, const std::string& usePointer) const;
  const uint8_t* elementBase(const Accessor& a, size_t& stride);

  const JsonReader& reader_;
  BakedScene& scene_;
  std::vector<View> views_;
  std::vector<Accessor> accessors_;
  std::map<int, FloatStream> floatsOf_;  // accessor -> what floats() handed out
};

}  // namespace toonbake::rt
