// Typed, checked reads of glTF JSON fields. Every failure throws AssetError
// with the file and the JSON pointer of the field, so the loader's messages
// always say where the problem is.
#pragma once

#include <array>
#include <cmath>
#include <string>

#include "scene/error.h"
#include "scene/scene.h"

namespace toonbake {

struct JsonContext {
  std::string file;  // display name used in messages
  [[noreturn]] void fail(const std::string& pointer, const std::string& message) const {
    throw AssetError(file, pointer, message);
  }
};

std::string childPointer(const std::string& pointer, const std::string& key);
std::string childPointer(const std::string& pointer, size_t index);

const Json* findMember(const Json& object, const char* key);

// Index into an array of `limit` elements; -1 when absent and not required.
int readIndex(const JsonContext& c, const Json& object, const std::string& pointer, const char* key, size_t limit,
              const char* what, bool required = false);
// Element k of an array of indices.
int readIndexAt(const JsonContext& c, const Json& array, const std::string& arrayPointer, size_t k, size_t limit,
                const char* what);
// Non-negative integer (counts, offsets, lengths) up to 2^53.
uint64_t readUnsigned(const JsonContext& c, const Json& object, const std::string& pointer, const char* key,
                      uint64_t fallback, bool required = false);
int readEnum(const JsonContext& c, const Json& object, const std::string& pointer, const char* key, int fallback,
             std::initializer_list<int> allowed, bool required = false);
double readNumber(const JsonContext& c, const Json& object, const std::string& pointer, const char* key,
                  double fallback, double lo, double hi, bool required = false);
std::string readString(const JsonContext& c, const Json& object, const std::string& pointer, const char* key,
                       const std::string& fallback = "", bool required = false);
bool readBool(const JsonContext& c, const Json& object, const std::string& pointer, const char* key, bool fallback);

template <size_t N>
std::array<double, N> readNumbers(const JsonContext& c, const Json& object, const std::string& pointer, const char* key,
                                  const std::array<double, N>& fallback) {
  const Json* v = findMember(object, key);
  if (!v) return fallback;
  const std::string p = childPointer(pointer, key);
  if (!v->is_array() || v->size() != N) c.fail(p, "must be an array of " + std::to_string(N) + " numbers");
  std::array<double, N> out{};
  for (size_t i = 0; i < N; ++i) {
    if (!(*v)[i].is_number()) c.fail(childPointer(p, i), "must be a number");
    out[i] = (*v)[i].get<double>();
    if (!std::isfinite(out[i])) c.fail(childPointer(p, i), "must be finite");
  }
  return out;
}

// An optional array member (an empty array when absent); elements unchecked.
const Json& readArray(const JsonContext& c, const Json& object, const std::string& pointer, const char* key,
                      bool required = false);
// Checks that value is an object (for array elements).
void requireObject(const JsonContext& c, const Json& value, const std::string& pointer);

// `extensions` (must be an object) and `extras` (anything), verbatim; null when absent.
Json readExtensions(const JsonContext& c, const Json& object, const std::string& pointer);
Json readExtras(const Json& object);

}  // namespace toonbake
