#include "tests/test_util.h"

#include <sys/wait.h>
#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>

namespace toonbake::test {

namespace fs = std::filesystem;

fs::path assetsDir() {
  std::error_code ec;
  const fs::path dir = TOONBAKE_ASSETS_DIR;
  return fs::is_directory(dir, ec) ? fs::canonical(dir) : fs::path();
}

std::vector<fs::path> findAssets(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string ext = e.path().extension().string();
    if (ext == ".gltf" || ext == ".glb" || ext == ".vrm") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<uint8_t> makeGlb(const std::string& json, const std::vector<uint8_t>& bin) {
  std::string j = json;
  while (j.size() % 4) j += ' ';
  std::vector<uint8_t> b = bin;
  while (b.size() % 4) b.push_back(0);
  std::vector<uint8_t> out;
  auto u32 = [&](uint32_t v) {
    for (int k = 0; k < 4; ++k) out.push_back(uint8_t(v >> (8 * k)));
  };
  const uint32_t total = uint32_t(12 + 8 + j.size() + (bin.empty() ? 0 : 8 + b.size()));
  u32(0x46546C67);
  u32(2);
  u32(total);
  u32(uint32_t(j.size()));
  u32(0x4E4F534A);
  out.insert(out.end(), j.begin(), j.end());
  if (!bin.empty()) {
    u32(uint32_t(b.size()));
    u32(0x004E4942);
    out.insert(out.end(), b.begin(), b.end());
  }
  return out;
}

fs::path freshDir(const std::string& name) {
  // The Vk11.* copies of the runtime tests run beside the originals (ctest -j):
  // their own directories.
  const char* api = std::getenv("TOONBAKE_VULKAN_API");
  const fs::path dir = fs::path(TOONBAKE_TEST_OUT) / (api && *api ? name + "_vulkan" + api : name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void writeBytes(const fs::path& path, const std::vector<uint8_t>& bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

void writeText(const fs::path& path, const std::string& text) {
  writeBytes(path, std::vector<uint8_t>(text.begin(), text.end()));
}

std::vector<uint8_t> readBytes(const fs::path& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

int runCommand(const std::string& command, std::string* output) {
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return -1;
  std::array<char, 4096> buf;
  std::string out;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  const int status = pclose(p);
  if (output) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace toonbake::test
