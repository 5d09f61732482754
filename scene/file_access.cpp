#include "scene/file_access.h"

#include <cerrno>
#include <cstdio>
#include <memory>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "scene/error.h"
#include "scene/huge_pages.h"

namespace toonbake {

namespace fs = std::filesystem;

namespace {

// The whole of an open file; `path` only names it in errors.
ByteVector readOpenFile(FILE* f, const fs::path& path, const std::string& displayName, const std::string& pointer) {
  // Size the buffer from the file's size so a large asset is held once, then
  // keep reading in case the file grew (or is not a regular file).
  struct stat st {};
  const bool stated = fstat(fileno(f), &st) == 0;
  if (stated && S_ISDIR(st.st_mode))
    throw AssetError(displayName, pointer, "is a directory, not a file: " + path.string());
  const bool sized = stated && S_ISREG(st.st_mode);
  ByteVector bytes;
  reserveOnHugePages(bytes, sized ? size_t(st.st_size) : 0);
  bytes.resize(sized ? size_t(st.st_size) : 0);
  size_t used = bytes.empty() ? 0 : std::fread(bytes.data(), 1, bytes.size(), f);
  bytes.resize(used);
  uint8_t block[1 << 16];
  for (;;) {
    const size_t got = std::fread(block, 1, sizeof block, f);
    if (got == 0) break;
    bytes.insert(bytes.end(), block, block + got);
  }
  if (std::ferror(f)) throw AssetError(displayName, pointer, "read error on " + path.string());
  return bytes;
}

using File = std::unique_ptr<FILE, int (*)(FILE*)>;

}  // namespace

ByteVector readWholeFile(const fs::path& path, const std::string& displayName, const std::string& pointer) {
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw AssetError(displayName, pointer, "is a directory, not a file: " + path.string());
  File f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw AssetError(displayName, pointer, "cannot open " + path.string());
  return readOpenFile(f.get(), path, displayName, pointer);
}

ByteVector readResolvedAssetFile(const fs::path& resolved, const std::string& displayName, const std::string& pointer) {
  if (!resolved.is_absolute()) throw AssetError(displayName, pointer, "not a resolved path: " + resolved.string());
  // Walk the canonical path one component at a time, following no symlink:
  // the checked path has none, so one that appears now was swapped in after
  // the check and is refused instead of followed out of the directory.
  int dir = ::open("/", O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  std::vector<std::string> parts;
  for (const fs::path& part : resolved.relative_path()) parts.push_back(part.string());
  if (parts.empty()) {
    if (dir >= 0) ::close(dir);
    throw AssetError(displayName, pointer, "is a directory, not a file: " + resolved.string());
  }
  for (size_t i = 0; dir >= 0 && i + 1 < parts.size(); ++i) {
    const int next = ::openat(dir, parts[i].c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
    ::close(dir);
    dir = next;
  }
  const int fd = dir >= 0 ? ::openat(dir, parts.back().c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC) : -1;
  const int error = errno;
  if (dir >= 0) ::close(dir);
  if (fd < 0)
    throw AssetError(displayName, pointer,
                     std::string(error == ELOOP || error == ENOTDIR ? "a symlink appeared in " : "cannot open ") +
                         resolved.string());
  File f(::fdopen(fd, "rb"), &std::fclose);
  if (!f) {
    ::close(fd);
    throw AssetError(displayName, pointer, "cannot open " + resolved.string());
  }
  return readOpenFile(f.get(), resolved, displayName, pointer);
}

bool isDataUri(const std::string& uri) { return uri.rfind("data:", 0) == 0; }

namespace {

int base64Value(unsigned char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+' || c == '-') return 62;
  if (c == '/' || c == '_') return 63;
  return -1;
}

int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::string percentDecode(const std::string& s, const std::string& file, const std::string& pointer) {
  std::string out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '%') {
      out += s[i];
      continue;
    }
    const int hi = i + 1 < s.size() ? hexValue(s[i + 1]) : -1;
    const int lo = i + 2 < s.size() ? hexValue(s[i + 2]) : -1;
    if (hi < 0 || lo < 0) throw AssetError(file, pointer, "URI has an invalid percent escape");
    out += char(hi * 16 + lo);
    i += 2;
  }
  return out;
}

}  // namespace

DataUri decodeDataUri(const std::string& uri, const std::string& file, const std::string& pointer) {
  const size_t comma = uri.find(',');
  if (comma == std::string::npos) throw AssetError(file, pointer, "data URI has no ',' separator");
  std::string header = uri.substr(5, comma - 5);
  DataUri result;
  const std::string kBase64 = ";base64";
  const bool base64 =
      header.size() >= kBase64.size() && header.compare(header.size() - kBase64.size(), kBase64.size(), kBase64) == 0;
  if (!base64) {
    // Percent-encoded payload (RFC 2397 without ;base64).
    result.mimeType = header.substr(0, header.find(';'));
    const std::string payload = percentDecode(uri.substr(comma + 1), file, pointer);
    result.bytes.assign(payload.begin(), payload.end());
    return result;
  }
  result.mimeType = header.substr(0, header.size() - kBase64.size());
  const size_t n = uri.size() - comma - 1;
  result.bytes.reserve(n / 4 * 3 + 3);
  uint32_t acc = 0;
  int bits = 0;
  size_t padding = 0;
  for (size_t i = comma + 1; i < uri.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(uri[i]);
    if (c == '=') {
      ++padding;
      continue;
    }
    if (padding) throw AssetError(file, pointer, "data URI has base64 data after '=' padding");
    const int v = base64Value(c);
    if (v < 0)
      throw AssetError(file, pointer, "data URI has an invalid base64 character at offset " + std::to_string(i));
    acc = (acc << 6) | uint32_t(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      result.bytes.push_back(uint8_t((acc >> bits) & 0xFF));
    }
  }
  if (padding > 2) throw AssetError(file, pointer, "data URI has too much base64 padding");
  return result;
}

fs::path resolveAssetUri(const fs::path& assetDir, const std::string& uri, const std::string& file,
                         const std::string& pointer) {
  if (uri.empty()) throw AssetError(file, pointer, "empty URI");
  // A scheme is letters followed by ':' before any '/', '?' or '#'.
  const size_t colon = uri.find(':');
  const size_t slash = uri.find_first_of("/?#");
  if (colon != std::string::npos && (slash == std::string::npos || colon < slash))
    throw AssetError(file, pointer, "URI scheme not allowed (only relative paths and data URIs): " + uri.substr(0, 64));
  if (uri.find('?') != std::string::npos || uri.find('#') != std::string::npos)
    throw AssetError(file, pointer, "URI with a query or fragment is not a file reference");
  const std::string decoded = percentDecode(uri, file, pointer);
  if (decoded.find('\0') != std::string::npos) throw AssetError(file, pointer, "URI contains a NUL character");
  if (decoded.find('\\') != std::string::npos) throw AssetError(file, pointer, "URI contains a backslash");
  if (decoded.front() == '/') throw AssetError(file, pointer, "absolute URI paths are not allowed");
  // Reject any '..' segment outright, even one that would stay inside.
  size_t start = 0;
  while (start <= decoded.size()) {
    size_t end = decoded.find('/', start);
    if (end == std::string::npos) end = decoded.size();
    if (decoded.compare(start, end - start, "..") == 0)
      throw AssetError(file, pointer, "URI leaves the asset's directory ('..'): " + uri.substr(0, 128));
    start = end + 1;
  }
  const fs::path candidate = assetDir / fs::path(decoded);
  // Symlinks could still point out of the directory: compare canonical forms.
  std::error_code ec;
  const fs::path root = fs::weakly_canonical(assetDir.empty() ? fs::path(".") : assetDir, ec);
  if (ec || root.empty()) throw AssetError(file, pointer, "cannot resolve the asset's directory");
  const fs::path real = fs::weakly_canonical(candidate, ec);
  if (ec || real.empty()) throw AssetError(file, pointer, "cannot resolve URI " + uri.substr(0, 128));
  auto r = root.begin();
  auto p = real.begin();
  for (; r != root.end(); ++r, ++p)
    if (p == real.end() || *p != *r)
      throw AssetError(file, pointer, "URI resolves outside the asset's directory: " + uri.substr(0, 128));
  return real;  // the checked path, so opening it does not resolve links again
}

}  // namespace toonbake
