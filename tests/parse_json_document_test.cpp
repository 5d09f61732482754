// Tests for scene/parse_json_document: the same Json as Json::parse for
// documents of every shape the top-level scan meets, and the same exception
// (type, message, position) for invalid ones, for any thread count.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "fixtures/vr_level.h"
#include "scene/parse_json_document.h"
#include "scene/writer.h"

namespace toonbake {
namespace {

// Json::parse's outcome as text: the dump, or the exception's message.
std::string wholeParse(const std::string& text) {
  try {
    return Json::parse(text).dump();
  } catch (const Json::exception& e) {
    return std::string("error: ") + e.what();
  }
}

std::string splitParse(const std::string& text, int threads) {
  try {
    return parseJsonDocument(text, threads).dump();
  } catch (const Json::exception& e) {
    return std::string("error: ") + e.what();
  }
}

TEST(ParseJsonDocument, SameJsonAsParsingTheWholeText) {
  const std::vector<std::string> documents = {
      R"({"asset":{"version":"2.0"},"nodes":[{"name":"a"},{"children":[0]}],"scene":0})",
      // Whitespace of every kind between tokens, and trailing.
      " \t\r\n{ \"a\" :\n[1, 2.5e3, -0.0] ,\r\n\t\"b\": true , \"c\":null,\"d\":\"x\" }\n \t",
      // A repeated key keeps its first place and its last value.
      R"({"a":1,"b":[2],"a":{"x":3},"c":4})",
      // Braces, brackets, quotes and backslashes inside strings.
      R"({"s":"}]{[\"\\","o":{"k":"a\"b}","l":["]","{"]},"t":"\u00e9\ud83d\ude00"})",
      // Escapes and non-ASCII in top-level keys: parsed whole.
      R"({"a\u0062":1,"c":2})",
      "{\"caf\xc3\xa9\":1,\"d\":2}",
      // One member, an empty object, nested empties, scalars.
      R"({"only":[1,2,3]})",
      "{}",
      R"({"a":{},"b":[],"c":"","d":0,"e":-1.5E-7,"f":false})",
      // Not an object at the root.
      "[1,2]",
      "3",
      "\"text\"",
  };
  for (const std::string& text : documents)
    for (int threads : {1, 2, 4})
      EXPECT_EQ(splitParse(text, threads), wholeParse(text)) << text << " threads " << threads;
}

TEST(ParseJsonDocument, InvalidDocumentsThrowWhatParsingTheWholeTextThrows) {
  const std::vector<std::string> documents = {
      R"({"a":[1,2,"b":3})",              // a bracket that does not close
      R"({"a":[1,2],"b":tru})",           // a bad literal in a later member
      R"({"a":1,"b":2} x)",               // trailing garbage
      R"({"a":1,"b":2)",                  // unterminated root
      R"({"a":1,,"b":2})",                // two commas
      R"({"a":1 "b":2})",                 // no comma
      "{\"a\":\"line\nbreak\",\"b\":1}",  // a control character in a string
      "{\"k\x01\":1,\"b\":2}",            // a control character in a key
      "{\"a\":1,\"b\":\"\xff\"}",         // invalid UTF-8
      R"({"a":01,"b":2})",                // a leading zero
      R"({"a":[1,2]],"b":2})",            // one bracket too many
      R"({"a":1,"b":2,})",                // a trailing comma
      "",
      "   ",
      "{",
  };
  for (const std::string& text : documents) {
    const std::string expected = wholeParse(text);
    ASSERT_EQ(expected.rfind("error: ", 0), 0u) << text;
    for (int threads : {1, 2, 4}) EXPECT_EQ(splitParse(text, threads), expected) << text << " threads " << threads;
  }
}

TEST(ParseJsonDocument, TheVrLevelFixture) {
  const EncodedAsset glb = encodeAsset(makeVrLevel({}), OutputFormat::Gltf, "level.bin", {});
  const std::string text(glb.document.begin(), glb.document.end());
  const Json whole = Json::parse(text);
  ASSERT_GT(whole.size(), 10u);
  for (int threads : {1, 2, 4}) EXPECT_EQ(parseJsonDocument(text, threads), whole) << threads;
}

}  // namespace
}  // namespace toonbake
