#include "bake_options_json.h"

#include "batch_inputs.h"

namespace toonbake {

Json bakeOptionsToJson(const BakeOptions& o) {
  Json j = Json::object();
  j["draco"] = o.write.draco;
  if (o.write.draco) {
    j["dracoBits"] = {o.write.dracoPositionBits, o.write.dracoNormalBits, o.write.dracoTexcoordBits,
                      o.write.dracoColorBits, o.write.dracoGenericBits};
    j["dracoSpeed"] = o.write.dracoSpeed;
  }
  return j;
}

BakeOptions applyOptionOverrides(const BakeOptions& base, const Json& overrides, const std::string& where) {
  BakeOptions o = base;
  if (overrides.is_null()) return o;
  for (auto it = overrides.begin(); it != overrides.end(); ++it) {
    const std::string key = it.key();
    const Json& v = it.value();
    auto fail = [&](const std::string& expected) {
      throw BatchUsageError(where + "/options/" + key + ": expected " + expected + ", got " + v.dump());
    };
    if (key == "draco") {
      if (!v.is_boolean()) fail("true or false");
      o.write.draco = v.get<bool>();
    } else {
      throw BatchUsageError(where + "/options/" + key + ": unknown option (known: draco)");
    }
  }
  return o;
}

}  // namespace toonbake
