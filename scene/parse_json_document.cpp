#include "scene/parse_json_document.h"

#include <optional>
#include <string>
#include <vector>

#include "scene/parallel_for.h"

namespace toonbake {

namespace {

struct Member {
  std::string key;
  std::string_view value;
};

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

class TopLevelScan {
 public:
  explicit TopLevelScan(std::string_view text) : text_(text) {}

  // The root object's members, or nullopt for anything but a plain object.
  std::optional<std::vector<Member>> members() {
    std::vector<Member> out;
    skipSpace();
    if (!take('{')) return std::nullopt;
    skipSpace();
    if (peek() == '}') return std::nullopt;  // nothing to split
    for (;;) {
      skipSpace();
      const size_t keyStart = pos_;
      if (!skipString(true)) return std::nullopt;
      std::string key(text_.substr(keyStart + 1, pos_ - keyStart - 2));
      skipSpace();
      if (!take(':')) return std::nullopt;
      skipSpace();
      const size_t valueStart = pos_;
      if (!skipValue()) return std::nullopt;
      out.push_back({std::move(key), text_.substr(valueStart, pos_ - valueStart)});
      skipSpace();
      if (take(',')) continue;
      if (!take('}')) return std::nullopt;
      break;
    }
    skipSpace();
    if (pos_ != text_.size()) return std::nullopt;
    return out;
  }

 private:
  char peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }
  bool take(char c) {
    if (peek() != c) return false;
    ++pos_;
    return true;
  }
  void skipSpace() {
    while (pos_ < text_.size() && isSpace(text_[pos_])) ++pos_;
  }
  // A string from its opening quote past its closing one. A key must be
  // printable ASCII without escapes, so that its text is the key the parser
  // would read (anything else: the whole text is parsed, which checks it).
  bool skipString(bool isKey) {
    if (!take('"')) return false;
    while (pos_ < text_.size()) {
      const char c = text_[pos_++];
      if (c == '"') return true;
      if (isKey && (c == '\\' || c < 0x20 || c > 0x7e)) return false;
      if (c == '\\') ++pos_;
    }
    return false;
  }
  // A value, checked only for where it ends: the parser checks the rest.
  bool skipValue() {
    const char c = peek();
    if (c == '"') return skipString(false);
    if (c == '{' || c == '[') {
      int depth = 0;
      while (pos_ < text_.size()) {
        const char d = text_[pos_];
        if (d == '"') {
          if (!skipString(false)) return false;
          continue;
        }
        ++pos_;
        if (d == '{' || d == '[') ++depth;
        if (d == '}' || d == ']') {
          if (--depth == 0) return true;
        }
      }
      return false;
    }
    const size_t start = pos_;
    while (pos_ < text_.size() && !isSpace(text_[pos_]) && text_[pos_] != ',' && text_[pos_] != '}') ++pos_;
    return pos_ > start;
  }

  std::string_view text_;
  size_t pos_ = 0;
};

}  // namespace

Json parseJsonDocument(std::string_view text, int threads) {
  auto whole = [&] { return Json::parse(text.begin(), text.end()); };
  std::optional<std::vector<Member>> members = TopLevelScan(text).members();
  if (!members || members->size() < 2) return whole();
  std::vector<Json> values(members->size());
  std::vector<char> parsed(members->size(), 0);
  parallelFor(members->size(), threads, [&](size_t i) {
    const std::string_view value = (*members)[i].value;
    try {
      values[i] = Json::parse(value.begin(), value.end());
      parsed[i] = 1;
    } catch (const Json::exception&) {}
  });
  for (char ok : parsed)
    if (!ok) return whole();  // throws what parsing the whole text throws
  Json root = objectWithRoomFor(members->size());
  for (size_t i = 0; i < members->size(); ++i) root[(*members)[i].key] = std::move(values[i]);
  return root;
}

}  // namespace toonbake
