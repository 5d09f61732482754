// The image codec: decode / encode / resize steps for texture_resize.cpp,
// implemented with OpenImageIO in a plugin (image_codec_oiio.cpp, built as
// the module libtoonbake_imagecodec.so) that is dlopen()ed on first use.
// Linking OpenImageIO directly drags ~260 shared libraries into every
// process (0.3 s and 130 MB before main()); a bake that decodes no image
// never loads it.
//
// No OpenImageIO type appears here. The table carries C++ types (std::vector,
// std::string) across the boundary: the plugin is always built by this
// project with the same compiler, and kImageCodecAbi is checked on load.
// Bump kImageCodecAbi whenever this header changes in any way.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace toonbake {

inline constexpr int kImageCodecAbi = 2;  // 2: resizing left the plugin

struct DecodedImage {
  int width = 0, height = 0, channels = 0;
  int alphaChannel = -1;       // as the file declares it; -1: none declared
  bool uint16Samples = false;  // stored as 16-bit unsigned samples (16-bit PNG)
  std::vector<float> pixels;   // width*height*channels, interleaved, unassociated alpha, 0..1
};

enum class SampleType : int { Uint8 = 8, Uint16 = 16 };

// Every function returns false and sets *error (may be empty) on failure.
struct ImageCodec {
  int abi;           // kImageCodecAbi
  size_t size;       // sizeof(ImageCodec)
  const char* name;  // "OpenImageIO 2.4.x.y": the version the plugin was built with
  // format: "png", "jpeg" or "webp". Decodes to float, 1..4 channels.
  bool (*decode)(const uint8_t* data, size_t size, const char* format, DecodedImage* out, std::string* error);
  // Encodes w×h×channels float pixels (clamped by the writer) with fixed
  // settings: PNG zlib level 6, JPEG/WebP quality 90, no metadata.
  bool (*encode)(const char* format, int width, int height, int channels, SampleType type, const float* pixels,
                 std::vector<uint8_t>* out, std::string* error);
  // Resizing is ours (image_resample.h), not the plugin's.
};

// The plugin's one export: returns the table if it implements `abi`, else null.
// Declared in the plugin as extern "C" const ImageCodec* toonbake_image_codec(int abi).
using ImageCodecEntry = const ImageCodec* (*)(int abi);
inline constexpr const char* kImageCodecEntry = "toonbake_image_codec";

// The codec loaded from the plugin on first use (thread-safe). Looks for the
// module, in order: in $TOONBAKE_PLUGIN_DIR; in the build tree's output
// directory of the module; in <directory of /proc/self/exe>/../lib/toonbake/.
// Throws AssetError (toon_model.h) with an empty pointer, naming every
// path tried and why it failed; the failure is remembered, later calls throw
// the same error. (image_codec.cpp; this header stays free of the Scene
// model so that the plugin needs nothing but it and OpenImageIO.)
const ImageCodec& imageCodec();
// Whether imageCodec() has loaded the plugin in this process.
bool imageCodecLoaded();

namespace detail {
// The candidate module files in lookup order (see imageCodec()).
std::vector<std::string> imageCodecCandidates();
// Tries each file in order; returns the first table that loads and passes the
// ABI check, or null with *error listing every file and its failure.
const ImageCodec* openImageCodec(const std::vector<std::string>& files, std::string* error);
}  // namespace detail

}  // namespace toonbake
