// Loads the image codec plugin (image_codec.h) on first use: dlopen() of
// libtoonbake_imagecodec.so from $TOONBAKE_PLUGIN_DIR, the build tree, or
// <exe dir>/../lib/toonbake, in that order. The handle is never closed.
#include "material/image_codec.h"

#include <dlfcn.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <mutex>
#include <system_error>

#include "material/toon_model.h"

#ifndef TOONBAKE_IMAGECODEC_FILE
#error "TOONBAKE_IMAGECODEC_FILE (the plugin's file name) must be defined by the build"
#endif

namespace toonbake {

namespace {

std::once_flag gOnce;
const ImageCodec* gCodec = nullptr;
std::string gError;
std::atomic<bool> gLoaded{false};

}  // namespace

namespace detail {

std::vector<std::string> imageCodecCandidates() {
  namespace fs = std::filesystem;
  const std::string file = TOONBAKE_IMAGECODEC_FILE;
  std::vector<std::string> out;
  auto add = [&](const fs::path& dir) {
    const std::string f = (dir / file).lexically_normal().string();
    if (std::find(out.begin(), out.end(), f) == out.end()) out.push_back(f);  // build tree = <exe>/../lib/toonbake
  };
  if (const char* dir = std::getenv("TOONBAKE_PLUGIN_DIR"); dir && *dir) add(dir);
#ifdef TOONBAKE_BUILD_PLUGIN_DIR
  add(TOONBAKE_BUILD_PLUGIN_DIR);
#endif
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) add(exe.parent_path().parent_path() / "lib" / "toonbake");
  return out;
}

const ImageCodec* openImageCodec(const std::vector<std::string>& files, std::string* error) {
  std::string tried;
  auto note = [&](const std::string& file, const std::string& why) {
    tried += (tried.empty() ? "" : "; ") + file + " (" + why + ")";
  };
  for (const std::string& file : files) {
    std::error_code ec;
    if (!std::filesystem::exists(file, ec)) {
      note(file, "not found");
      continue;
    }
    void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* why = dlerror();
      note(file, why ? why : "dlopen failed");
      continue;
    }
    auto entry = reinterpret_cast<ImageCodecEntry>(dlsym(handle, kImageCodecEntry));
    if (!entry) {
      note(file, std::string("no ") + kImageCodecEntry + " entry");
      dlclose(handle);
      continue;
    }
    const ImageCodec* codec = entry(kImageCodecAbi);
    if (!codec || codec->abi != kImageCodecAbi || codec->size != sizeof(ImageCodec)) {
      note(file,
           "built for another codec ABI than " + std::to_string(kImageCodecAbi) + ": rebuild it with this toonbake");
      dlclose(handle);
      continue;
    }
    return codec;  // stays loaded for the life of the process
  }
  if (error) *error = files.empty() ? std::string("no location to look in") : tried;
  return nullptr;
}

}  // namespace detail

const ImageCodec& imageCodec() {
  std::call_once(gOnce, [] {
    std::string tried;
    gCodec = detail::openImageCodec(detail::imageCodecCandidates(), &tried);
    if (gCodec) gLoaded.store(true, std::memory_order_release);
    else
      gError = "cannot load the image codec plugin " TOONBAKE_IMAGECODEC_FILE
               " (OpenImageIO), needed to decode, resize or encode textures; tried: " +
               tried + ". Set TOONBAKE_PLUGIN_DIR to the directory that holds it (installed: <prefix>/lib/toonbake)";
  });
  if (!gCodec) throw AssetError("", gError);
  return *gCodec;
}

bool imageCodecLoaded() { return gLoaded.load(std::memory_order_acquire); }

}  // namespace toonbake
