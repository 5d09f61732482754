// glTF accessors: every accessor is checked when the document is opened
// (types, alignment, bounds inside its buffer view, sparse ranges, sizes that
// would overflow); reading one yields dequantized floats or 32-bit indices.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "scene/binary_data.h"

namespace toonbake {

struct AccessorInfo {
  int componentType = 0;
  int components = 0;  // 1..4, 4, 9, 16
  std::string type;    // "SCALAR", "VEC3", "MAT4", ...
  bool normalized = false;
  uint64_t count = 0;
  int bufferView = -1;
  uint64_t byteOffset = 0;
  uint32_t elementSize = 0;      // bytes per element including matrix column padding
  uint32_t lastElementSize = 0;  // the last element needs no trailing column padding
  bool sparse = false;
  std::string invalid;  // non-empty: unusable (unknown type); an error only when something reads it
};

class Accessors {
 public:
  Accessors(const JsonContext& c, const Json& doc, const BinaryData& data);

  size_t size() const { return infos_.size(); }
  const AccessorInfo& info(int index) const { return infos_[size_t(index)]; }
  static std::string pointer(int index) { return "/accessors/" + std::to_string(index); }

  // Dequantized values (normalized integers mapped to [0,1] / [-1,1]); every
  // value is checked to be finite.
  std::vector<float> readFloats(int index) const;
  std::vector<uint32_t> readIndices(int index) const;
  Attribute readAttribute(int index, const std::string& semantic) const;

 private:
  void readRaw(int index, const std::function<void(size_t, const uint8_t*)>& element) const;
  // Calls visit(element index, value bytes) for each sparse substitution.
  void forEachSparseValue(int index, const std::function<void(uint32_t, const uint8_t*)>& visit) const;
  // The accessor's bufferView; refuses (naming the accessor) one whose buffer has no data.
  const BufferViewData& viewWithData(int index, const AccessorInfo& info) const;

  const JsonContext& c_;
  const Json& doc_;
  const BinaryData& data_;
  std::vector<AccessorInfo> infos_;
};

int componentSize(int componentType);
ComponentType toComponentType(int componentType);

}  // namespace toonbake
