// --config toon.json → ToonOptions.
//
//   { "defaults":  { <values> },
//     "materials": [ { "match": "Glass*", <values> }, ... ] }
//   <values>: bands (integer 2..16), bandSoftness (0..1), bandShift (-1..1),
//             ambientFloor (0..1), shadeColor / shadeTint ([r,g,b], 0..1 / 0..4),
//             rim { color [r,g,b], power (0..64), strength (0..4) },
//             outline { mode "none"|"screen"|"hull", width (0..1), color [r,g,b] }
//
// Changes nothing but the options it returns. Refuses (ConfigError naming
// the file and the JSON pointer of the key): unreadable file, bad JSON, an
// unknown key, a wrong type, a value out of range — one line each:
//   toon.json: /materials/1/outline/mode: expected one of "none", "screen", "hull", got "thick"
#include <charconv>
#include <fstream>
#include <sstream>

#include "material/toon_materials.h"

namespace toonbake {

namespace {
struct Ctx {
  std::string file;
  [[noreturn]] void fail(const std::string& pointer, const std::string& message) const {
    throw ConfigError(file, pointer, message);
  }
};

std::string typeName(const Json& j) {
  if (j.is_null()) return "null";
  if (j.is_boolean()) return "a boolean";
  if (j.is_number()) return "a number";
  if (j.is_string()) return "a string";
  if (j.is_array()) return "an array";
  return "an object";
}

std::string fmtNum(double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string shown(const Json& j) {
  std::string s = j.dump();
  return s.size() > 40 ? s.substr(0, 37) + "..." : s;
}

void requireObject(const Ctx& c, const Json& j, const std::string& p) {
  if (!j.is_object()) c.fail(p, "expected an object, got " + typeName(j));
}

void knownKeys(const Ctx& c, const Json& j, const std::string& p, std::initializer_list<const char*> keys) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool ok = false;
    std::string list;
    for (const char* k : keys) {
      ok = ok || it.key() == k;
      list += (list.empty() ? "" : ", ") + std::string(k);
    }
    if (!ok) c.fail(p + "/" + it.key(), "unknown key (known: " + list + ")");
  }
}

float number(const Ctx& c, const Json& j, const std::string& p, double lo, double hi) {
  if (!j.is_number()) c.fail(p, "expected a number in [" + fmtNum(lo) + ", " + fmtNum(hi) + "], got " + typeName(j));
  const double v = j.get<double>();
  if (v < lo || v > hi) c.fail(p, "expected a number in [" + fmtNum(lo) + ", " + fmtNum(hi) + "], got " + shown(j));
  return float(v);
}

std::array<float, 3> color(const Ctx& c, const Json& j, const std::string& p, double hi) {
  if (!j.is_array() || j.size() != 3)
    c.fail(p, "expected an array of 3 numbers in [0, " + fmtNum(hi) + "], got " +
                  (j.is_array() ? "an array of " + std::to_string(j.size()) : typeName(j)));
  std::array<float, 3> out{};
  for (size_t i = 0; i < 3; ++i) out[i] = number(c, j[i], p + "/" + std::to_string(i), 0, hi);
  return out;
}

ToonOverride values(const Ctx& c, const Json& j, const std::string& p, bool withMatch) {
  requireObject(c, j, p);
  if (withMatch)
    knownKeys(
        c, j, p,
        {"match", "bands", "bandSoftness", "bandShift", "ambientFloor", "shadeColor", "shadeTint", "rim", "outline"});
  else
    knownKeys(c, j, p,
              {"bands", "bandSoftness", "bandShift", "ambientFloor", "shadeColor", "shadeTint", "rim", "outline"});
  ToonOverride o;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string k = it.key(), q = p + "/" + k;
    const Json& v = it.value();
    if (k == "bands") {
      if (!v.is_number_integer()) c.fail(q, "expected an integer in [2, 16], got " + typeName(v));
      const int64_t b = v.get<int64_t>();
      if (b < 2 || b > 16) c.fail(q, "expected an integer in [2, 16], got " + shown(v));
      o.bands = int(b);
    } else if (k == "bandSoftness") {
      o.bandSoftness = number(c, v, q, 0, 1);
    } else if (k == "bandShift") {
      o.bandShift = number(c, v, q, -1, 1);
    } else if (k == "ambientFloor") {
      o.ambientFloor = number(c, v, q, 0, 1);
    } else if (k == "shadeColor") {
      o.shadeColor = color(c, v, q, 1);
    } else if (k == "shadeTint") {
      o.shadeTint = color(c, v, q, 4);
    } else if (k == "rim") {
      requireObject(c, v, q);
      knownKeys(c, v, q, {"color", "power", "strength"});
      if (v.contains("color")) o.rimColor = color(c, v["color"], q + "/color", 1);
      if (v.contains("power")) o.rimPower = number(c, v["power"], q + "/power", 0, 64);
      if (v.contains("strength")) o.rimStrength = number(c, v["strength"], q + "/strength", 0, 4);
    } else if (k == "outline") {
      requireObject(c, v, q);
      knownKeys(c, v, q, {"mode", "width", "color"});
      if (v.contains("mode")) {
        const Json& m = v["mode"];
        const std::string expected = R"(expected one of "none", "screen", "hull", got )";
        if (!m.is_string()) c.fail(q + "/mode", expected + typeName(m));
        const std::string s = m.get<std::string>();
        if (s == "none") o.outlineMode = OutlineMode::None;
        else if (s == "screen") o.outlineMode = OutlineMode::Screen;
        else if (s == "hull") o.outlineMode = OutlineMode::Hull;
        else c.fail(q + "/mode", expected + shown(m));
      }
      if (v.contains("width")) o.outlineWidth = number(c, v["width"], q + "/width", 0, 1);
      if (v.contains("color")) o.outlineColor = color(c, v["color"], q + "/color", 1);
    }
  }
  return o;
}
}  // namespace

ToonOptions parseToonConfigText(const std::string& text, const std::string& displayName) {
  const Ctx c{displayName};
  Json doc;
  try {
    doc = Json::parse(text);
  } catch (const Json::exception& e) {  // parse_error, and out_of_range for a number beyond double (1e999)
    c.fail("", std::string("not valid JSON: ") + e.what());
  }
  requireObject(c, doc, "");
  knownKeys(c, doc, "", {"defaults", "materials"});
  ToonOptions options;
  if (doc.contains("defaults")) options.defaults = values(c, doc["defaults"], "/defaults", false);
  if (doc.contains("materials")) {
    const Json& list = doc["materials"];
    if (!list.is_array()) c.fail("/materials", "expected an array, got " + typeName(list));
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string p = "/materials/" + std::to_string(i);
      ToonMaterialRule rule;
      rule.values = values(c, list[i], p, true);
      if (!list[i].contains("match")) c.fail(p, "missing key \"match\" (a glob over material names)");
      if (!list[i]["match"].is_string()) c.fail(p + "/match", "expected a string, got " + typeName(list[i]["match"]));
      rule.match = list[i]["match"].get<std::string>();
      options.rules.push_back(std::move(rule));
    }
  }
  return options;
}

ToonOptions parseToonConfig(const std::filesystem::path& file) {
  const std::string name = file.filename().string();
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ConfigError(name, "", "cannot open " + file.string());
  std::ostringstream s;
  s << in.rdbuf();
  return parseToonConfigText(s.str(), name);
}

}  // namespace toonbake
