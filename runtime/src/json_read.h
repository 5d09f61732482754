// Checked reads from the glTF JSON for the runtime loader: every getter takes
// the JSON pointer of the object it reads from, so a wrong type, a missing
// required field, a non-finite number or an out-of-range index becomes one
// LoadError naming the file and the exact pointer.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "toonbake/baked_scene.h"

namespace toonbake::rt {

using Json = nlohmann::json;

struct JsonReader {
  std::string file;  // display name for errors

  [[noreturn]] void fail(const std::string& pointer, const std::string& message) const {
    throw LoadError(file, pointer, message);
  }

  static std::string child(const std::string& pointer, const std::string& key) { return pointer + "/" + key; }
  static std::string child(const std::string& pointer, size_t index) { return pointer + "/" + std::to_string(index); }

  const Json* member(const Json& object, const char* key) const {
    if (!object.is_object()) return nullptr;
    auto it = object.find(key);
    return it == object.end() ? nullptr : &*it;
  }

  const Json& object(const Json& value, const std::string& pointer) const {
    if (!value.is_object()) fail(pointer, "expected an object");
    return value;
  }
  const Json& array(const Json& value, const std::string& pointer) const {
    if (!value.is_array()) fail(pointer, "expected an array");
    return value;
  }
  // The array at key, or an empty array when absent.
  const Json& optionalArray(const Json& object, const char* key, const std::string& pointer) const {
    static const Json empty = Json::array();
    const Json* v = member(object, key);
    if (!v) return empty;
    return array(*v, child(pointer, key));
  }

  int64_t integer(const Json& object, const char* key, const std::string& pointer, int64_t fallback, int64_t min,
                  int64_t max) const {
    const Json* v = member(object, key);
    if (!v) return fallback;
    return integerValue(*v, child(pointer, key), min, max);
  }
  int64_t requiredInteger(const Json& object, const char* key, const std::string& pointer, int64_t min,
                          int64_t max) const {
    const Json* v = member(object, key);
    if (!v) fail(pointer, std::string("missing required '") + key + "'");
    return integerValue(*v, child(pointer, key), min, max);
  }
  int64_t integerValue(const Json& v, const std::string& pointer, int64_t min, int64_t max) const {
    int64_t x = 0;
    if (v.is_number_unsigned()) {
      const uint64_t u = v.get<uint64_t>();
      if (u > uint64_t(std::numeric_limits<int64_t>::max())) fail(pointer, "integer out of range");
      x = int64_t(u);
    } else if (v.is_number_integer()) {
      x = v.get<int64_t>();
    } else if (v.is_number_float()) {
      const double d = v.get<double>();
      if (!(d == std::floor(d)) || std::fabs(d) > 9.0e15) fail(pointer, "expected an integer");
      x = int64_t(d);
    } else {
      fail(pointer, "expected an integer");
    }
    if (x < min || x > max)
      fail(pointer,
           "value " + std::to_string(x) + " outside [" + std::to_string(min) + ", " + std::to_string(max) + "]");
    return x;
  }
  // An index into an array of `size` elements named `what`, or -1 when absent.
  int index(const Json& object, const char* key, const std::string& pointer, size_t size, const char* what) const {
    const Json* v = member(object, key);
    if (!v) return -1;
    return indexValue(*v, child(pointer, key), size, what);
  }
  int indexValue(const Json& v, const std::string& pointer, size_t size, const char* what) const {
    const int64_t i = integerValue(v, pointer, 0, std::numeric_limits<int32_t>::max());
    if (size_t(i) >= size)
      fail(pointer,
           std::string(what) + " " + std::to_string(i) + " does not exist (" + std::to_string(size) + " present)");
    return int(i);
  }

  float number(const Json& object, const char* key, const std::string& pointer, float fallback) const {
    const Json* v = member(object, key);
    if (!v) return fallback;
    return numberValue(*v, child(pointer, key));
  }
  float numberValue(const Json& v, const std::string& pointer) const {
    if (!v.is_number()) fail(pointer, "expected a number");
    const double d = v.get<double>();
    if (!std::isfinite(d) || std::fabs(d) > double(std::numeric_limits<float>::max()))
      fail(pointer, "number is not finite as a 32-bit float");
    return float(d);
  }
  // Exactly n finite numbers, as float or (node transforms: a level 1e5 m
  // from the origin keeps sub-millimetre placement) as double; either way
  // refused beyond float range.
  template <typename T = float>
  std::vector<T> numbers(const Json& value, const std::string& pointer, size_t n) const {
    array(value, pointer);
    if (value.size() != n)
      fail(pointer, "expected " + std::to_string(n) + " numbers, got " + std::to_string(value.size()));
    std::vector<T> out(n);
    for (size_t i = 0; i < n; ++i) {
      numberValue(value[i], child(pointer, i));
      out[i] = T(value[i].get<double>());
    }
    return out;
  }
  template <typename T, size_t N>
  void fixed(const Json& object, const char* key, const std::string& pointer, std::array<T, N>& out) const {
    if (const Json* v = member(object, key)) {
      const auto n = numbers<T>(*v, child(pointer, key), N);
      for (size_t i = 0; i < N; ++i) out[i] = n[i];
    }
  }

  std::string string(const Json& object, const char* key, const std::string& pointer,
                     const std::string& fallback) const {
    const Json* v = member(object, key);
    if (!v) return fallback;
    if (!v->is_string()) fail(child(pointer, key), "expected a string");
    return v->get<std::string>();
  }
  bool boolean(const Json& object, const char* key, const std::string& pointer, bool fallback) const {
    const Json* v = member(object, key);
    if (!v) return fallback;
    if (!v->is_boolean()) fail(child(pointer, key), "expected true or false");
    return v->get<bool>();
  }
};

}  // namespace toonbake::rt
