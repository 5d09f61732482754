#include "scene/json_fields.h"

#include <cmath>

namespace toonbake {

std::string childPointer(const std::string& pointer, const std::string& key) {
  std::string escaped;
  for (char ch : key) {
    if (ch == '~') escaped += "~0";
    else if (ch == '/') escaped += "~1";
    else escaped += ch;
  }
  return pointer + "/" + escaped;
}

std::string childPointer(const std::string& pointer, size_t index) { return pointer + "/" + std::to_string(index); }

const Json* findMember(const Json& object, const char* key) {
  if (!object.is_object()) return nullptr;
  auto it = object.find(key);
  return it == object.end() ? nullptr : &*it;
}

namespace {
// JSON numbers that are integral, whether the parser stored them as integer or float (e.g. 2.0).
bool asInteger(const Json& v, int64_t& out) {
  if (v.is_number_unsigned()) {
    const uint64_t u = v.get<uint64_t>();
    if (u > (uint64_t(1) << 53)) return false;
    out = int64_t(u);
    return true;
  }
  if (v.is_number_integer()) {
    out = v.get<int64_t>();
    return true;
  }
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (!std::isfinite(d) || d != std::floor(d) || std::fabs(d) > 9007199254740992.0) return false;
    out = int64_t(d);
    return true;
  }
  return false;
}
}  // namespace

int readIndex(const JsonContext& c, const Json& object, const std::string& pointer, const char* key, size_t limit,
              const char* what, bool required) {
  const Json* v = findMember(object, key);
  const std::string p = childPointer(pointer, key);
  if (!v) {
    if (required) c.fail(pointer, std::string("missing required property '") + key + "'");
    return -1;
  }
  int64_t i;
  if (!asInteger(*v, i)) c.fail(p, std::string("must be an integer index into ") + what);
  if (i < 0 || uint64_t(i) >= limit)
    c.fail(p, std::string("refers to ") + what + " " + std::to_string(i) + ", but there are " + std::to_string(limit));
  return int(i);
}

int readIndexAt(const JsonContext& c, const Json& array, const std::string& arrayPointer, size_t k, size_t limit,
                const char* what) {
  const std::string p = childPointer(arrayPointer, k);
  int64_t i;
  if (!asInteger(array[k], i)) c.fail(p, std::string("must be an integer index into ") + what);
  if (i < 0 || uint64_t(i) >= limit)
    c.fail(p, std::string("refers to ") + what + " " + std::to_string(i) + ", but there are " + std::to_string(limit));
  return int(i);
}

uint64_t readUnsigned(const JsonContext& c, const Json& object, const std::string& pointer, const char* key,
                      uint64_t fallback, bool required) {
  const Json* v = findMember(object, key);
  if (!v) {
    if (required) c.fail(pointer, std::string("missing required property '") + key + "'");
    return fallback;
  }
  int64_t i;
  if (!asInteger(*v, i) || i < 0) c.fail(childPointer(pointer, key), "must be a non-negative integer");
  return uint64_t(i);
}

int readEnum(const JsonContext& c, const Json& object, const std::string& pointer, const char* key, int fallback,
             std::initializer_list<int> allowed, bool required) {
  const Json* v = findMember(object, key);
  if (!v) {
    if (required) c.fail(pointer, std::string("missing required property '") + key + "'");
    return fallback;
  }
  int64_t i;
  if (!asInteger(*v, i)) c.fail(childPointer(pointer, key), "must be an integer");
  for (int a : allowed)
    if (a == i) return a;
  c.fail(childPointer(pointer, key), "invalid value " + std::to_string(i));
}

double readNumber(const JsonContext& c, const Json& object, const std::string& pointer, const char* key,
                  double fallback, double lo, double hi, bool required) {
  const Json* v = findMember(object, key);
  if (!v) {
    if (required) c.fail(pointer, std::string("missing required property '") + key + "'");
    return fallback;
  }
  if (!v->is_number()) c.fail(childPointer(pointer, key), "must be a number");
  const double d = v->get<double>();
  if (!std::isfinite(d) || d < lo || d > hi)
    c.fail(childPointer(pointer, key), "value " + v->dump() + " is out of range");
  return d;
}

std::string readString(const JsonContext& c, const Json& object, const std::string& pointer, const char* key,
                       const std::string& fallback, bool required) {
  const Json* v = findMember(object, key);
  if (!v) {
    if (required) c.fail(pointer, std::string("missing required property '") + key + "'");
    return fallback;
  }
  if (!v->is_string()) c.fail(childPointer(pointer, key), "must be a string");
  return v->get<std::string>();
}

bool readBool(const JsonContext& c, const Json& object, const std::string& pointer, const char* key, bool fallback) {
  const Json* v = findMember(object, key);
  if (!v) return fallback;
  if (!v->is_boolean()) c.fail(childPointer(pointer, key), "must be true or false");
  return v->get<bool>();
}

const Json& readArray(const JsonContext& c, const Json& object, const std::string& pointer, const char* key,
                      bool required) {
  static const Json kEmpty = Json::array();
  const Json* v = findMember(object, key);
  if (!v) {
    if (required) c.fail(pointer, std::string("missing required property '") + key + "'");
    return kEmpty;
  }
  if (!v->is_array()) c.fail(childPointer(pointer, key), "must be an array");
  return *v;
}

void requireObject(const JsonContext& c, const Json& value, const std::string& pointer) {
  if (!value.is_object()) c.fail(pointer, "must be a JSON object");
}

Json readExtensions(const JsonContext& c, const Json& object, const std::string& pointer) {
  const Json* v = findMember(object, "extensions");
  if (!v) return Json();
  if (!v->is_object()) c.fail(childPointer(pointer, "extensions"), "must be a JSON object");
  for (auto it = v->begin(); it != v->end(); ++it)
    if (!it.value().is_object())
      c.fail(childPointer(childPointer(pointer, "extensions"), it.key()), "must be a JSON object");
  return *v;
}

Json readExtras(const Json& object) {
  const Json* v = findMember(object, "extras");
  return v ? *v : Json();
}

}  // namespace toonbake
