// Shared by the libFuzzer targets in tests/fuzz (docs/fuzzing.md): private
// temporary directories, file writes, and the one rule every target follows —
// toonbake's documented errors are expected results and are swallowed by the
// target; anything else (another exception type, a crash, a sanitizer report)
// is a finding, so an unexpected exception is printed with its type and the
// process aborts for libFuzzer to record the input.
#pragma once

#include <cxxabi.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <system_error>
#include <typeinfo>

namespace toonbake::fuzz {

// A fresh directory under $TMPDIR (default /tmp), removed with everything in
// it when the object goes away.
class TempDir {
 public:
  explicit TempDir(const char* tag) {
    const char* base = std::getenv("TMPDIR");
    std::string tmpl = std::string(base && *base ? base : "/tmp") + "/toonbake-" + tag + "-XXXXXX";
    if (!mkdtemp(tmpl.data())) {
      std::perror("fuzz: mkdtemp");
      std::abort();
    }
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// The one directory of the process (made on the first call, with that call's
// tag; removed at exit).
inline const TempDir& processDir(const char* tag) {
  static const std::unique_ptr<TempDir> dir = std::make_unique<TempDir>(tag);
  return *dir;
}

inline void writeFile(const std::filesystem::path& path, const uint8_t* data, size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (size) out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  out.close();
  if (!out) {
    std::fprintf(stderr, "fuzz: cannot write %s (the harness, not the target)\n", path.c_str());
    std::abort();
  }
}

[[noreturn]] inline void unexpected(const std::exception& e) {
  int status = 0;
  const char* mangled = typeid(e).name();
  char* demangled = abi::__cxa_demangle(mangled, nullptr, nullptr, &status);
  std::fprintf(stderr, "==FUZZ== unexpected exception %s: %s\n", status == 0 && demangled ? demangled : mangled,
               e.what());
  std::free(demangled);
  std::abort();
}

}  // namespace toonbake::fuzz
