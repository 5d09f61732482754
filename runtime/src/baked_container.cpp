// See baked_container.h.
#include "baked_container.h"

#include <cstring>
#include <fstream>

namespace toonbake::rt {
namespace {

std::vector<uint8_t> readBytes(const std::filesystem::path& path, const JsonReader& reader,
                               const std::string& pointer) {
  std::ifstream in(path, std::ios::binary);
  if (!in) reader.fail(pointer, "cannot open " + path.string());
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) reader.fail(pointer, "cannot read " + path.string());
  if (uint64_t(size) > (uint64_t(4) << 30)) reader.fail(pointer, "file larger than 4 GiB: " + path.string());
  in.seekg(0);
  std::vector<uint8_t> bytes(static_cast<size_t>(size));
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), size))
    reader.fail(pointer, "cannot read " + path.string());
  return bytes;
}

uint32_t readU32(const uint8_t* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

// nlohmann's parser recurses per nesting level: a hostile "[[[[..." must not
// exhaust the stack, so depth is checked on the raw text first.
void checkNesting(const char* text, size_t size, const JsonReader& reader) {
  int depth = 0;
  bool inString = false;
  for (size_t i = 0; i < size; ++i) {
    const char c = text[i];
    if (inString) {
      if (c == '\\') ++i;
      else if (c == '"') inString = false;
      continue;
    }
    if (c == '"') inString = true;
    else if (c == '[' || c == '{') {
      if (++depth > 64) reader.fail("", "JSON nested deeper than 64 levels");
    } else if (c == ']' || c == '}') --depth;
  }
}

Json parseJson(const char* text, size_t size, const JsonReader& reader) {
  if (size >= 3 && std::memcmp(text, "\xEF\xBB\xBF", 3) == 0)
    reader.fail("", "JSON starts with a byte order mark (not allowed in glTF)");
  checkNesting(text, size, reader);
  Json doc = Json::parse(text, text + size, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) reader.fail("", "the JSON does not parse");
  if (!doc.is_object()) reader.fail("", "the JSON is not an object");
  return doc;
}

bool isMeshoptFallback(const Json& buffer) {
  const auto ext = buffer.find("extensions");
  if (ext == buffer.end() || !ext->is_object()) return false;
  const auto m = ext->find("EXT_meshopt_compression");
  return m != ext->end() && m->is_object() && m->value("fallback", false) == true;
}

}  // namespace

std::vector<uint8_t> readAssetFile(const std::filesystem::path& assetFile, const std::string& uri,
                                   const JsonReader& reader, const std::string& pointer) {
  if (uri.rfind("data:", 0) == 0) reader.fail(pointer, "data: URIs are not read by the runtime (bake the file first)");
  const std::filesystem::path rel(uri);
  if (uri.empty() || rel.is_absolute() || uri.find("..") != std::string::npos || uri.find('%') != std::string::npos ||
      uri.find(':') != std::string::npos)
    reader.fail(pointer, "URI must be a plain relative file name inside the asset's directory");
  return readBytes(assetFile.parent_path() / rel, reader, pointer);
}

Container readContainer(const std::filesystem::path& file, const JsonReader& reader) {
  std::vector<uint8_t> bytes = readBytes(file, reader, "");
  Container c;
  std::vector<uint8_t> glbBin;
  bool hasGlbBin = false;
  if (bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0) {
    if (bytes.size() < 20) reader.fail("", "GLB shorter than its 12-byte header and first chunk header");
    if (readU32(&bytes[4]) != 2) reader.fail("", "GLB version is not 2");
    const uint32_t length = readU32(&bytes[8]);
    if (length > bytes.size())
      reader.fail(
          "", "GLB header claims " + std::to_string(length) + " bytes, the file has " + std::to_string(bytes.size()));
    if (length % 4 != 0) reader.fail("", "GLB length " + std::to_string(length) + " is not a multiple of 4");
    size_t at = 12;
    bool first = true;
    int chunk = 0;
    while (at + 8 <= length) {
      const uint32_t chunkLength = readU32(&bytes[at]);
      const uint32_t type = readU32(&bytes[at + 4]);
      if (uint64_t(chunkLength) > length - at - 8)
        reader.fail("", "GLB chunk at byte " + std::to_string(at) + " runs past the end of the file");
      const uint8_t* data = &bytes[at + 8];
      if (first) {
        if (type != 0x4E4F534Au) reader.fail("", "the first GLB chunk is not JSON");
        c.document = parseJson(reinterpret_cast<const char*>(data), chunkLength, reader);
      } else if (type == 0x4E4F534Au) {
        reader.fail("", "GLB has more than one JSON chunk");
      } else if (type == 0x004E4942u) {
        if (chunk != 1) reader.fail("", "GLB BIN chunk must directly follow the JSON chunk");
        glbBin.assign(data, data + chunkLength);
        hasGlbBin = true;
      }
      first = false;
      ++chunk;
      at += 8 + size_t(chunkLength);
      at = (at + 3) & ~size_t(3);
    }
    if (first) reader.fail("", "GLB has no JSON chunk");
  } else {
    c.document = parseJson(reinterpret_cast<const char*>(bytes.data()), bytes.size(), reader);
  }

  size_t stored = bytes.size();  // bytes really on disk, for the fallback buffers' bound
  uint64_t fallbackTotal = 0;   // every fallback buffer together
  const Json& buffers = reader.optionalArray(c.document, "buffers", "");
  for (size_t i = 0; i < buffers.size(); ++i) {
    const std::string p = JsonReader::child("/buffers", i);
    const Json& b = reader.object(buffers[i], p);
    const int64_t byteLength = reader.requiredInteger(b, "byteLength", p, 1, int64_t(1) << 32);
    std::vector<uint8_t> data;
    if (const Json* uri = reader.member(b, "uri")) {
      if (!uri->is_string()) reader.fail(p + "/uri", "expected a string");
      data = readAssetFile(file, uri->get<std::string>(), reader, p + "/uri");
      stored += data.size();
    } else if (isMeshoptFallback(b)) {
      // EXT_meshopt_compression's fallback buffer: its views are decoded into
      // it (baked_accessors.cpp). A claim beyond 64 decoded bytes per stored
      // byte (meshopt's codecs stay far below) is refused before allocating.
      fallbackTotal += uint64_t(byteLength);
      if (fallbackTotal > 64 * uint64_t(stored) + (1u << 20))
        reader.fail(p + "/byteLength", "fallback buffers of " + std::to_string(fallbackTotal) + " bytes for " +
                                           std::to_string(stored) + " stored bytes");
      data.assign(size_t(byteLength), 0);
    } else {
      if (i != 0 || !hasGlbBin) reader.fail(p, "buffer has no uri and there is no GLB BIN chunk for it");
      data = std::move(glbBin);
    }
    if (uint64_t(byteLength) > data.size())
      reader.fail(p + "/byteLength", "claims " + std::to_string(byteLength) + " bytes, only " +
                                         std::to_string(data.size()) + " are there");
    data.resize(size_t(byteLength));
    c.buffers.push_back(std::move(data));
  }
  return c;
}

}  // namespace toonbake::rt
