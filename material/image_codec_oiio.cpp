// The image codec plugin (libtoonbake_imagecodec.so, see image_codec.h): the
// only file of toonbake that includes OpenImageIO. Decodes and encodes in
// memory (IOMemReader / IOVecOutput); resizing is ours (image_resample.h) and
// texture_resize.cpp decides what to do with the pixels.
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/oiioversion.h>

#include <memory>
#include <mutex>
#include <string>

#include "material/image_codec.h"

namespace toonbake {
namespace {

using namespace OIIO;

// OpenImageIO 2.4 parses a file's metadata while it opens it (for PNG the
// XMP packet in iTXt and the iCCP profile), and that parsing is not safe to
// run on two threads at once: decoding two such PNGs in parallel corrupted
// the heap (a worker died at its exit in tcache_thread_shutdown, or the
// process at exit, in a few bakes of VRMC_materials_mtoon_UV_Animation_Test
// out of 30; never with one thread). Opening is cheap; the pixels, which are
// the cost, are still decoded in parallel.
std::mutex gHeaderLock;

bool decodeImage(const uint8_t* data, size_t size, const char* format, DecodedImage* out, std::string* error) {
  Filesystem::IOMemReader mem(data, size);
  ImageSpec config;
  void* proxy = &mem;
  config.attribute("oiio:ioproxy", TypeDesc::PTR, &proxy);
  config.attribute("oiio:UnassociatedAlpha", 1);
  std::unique_ptr<ImageInput> in;
  ImageSpec sp;
  {
    // Header and metadata one image at a time: see gHeaderLock.
    std::lock_guard<std::mutex> lock(gHeaderLock);
    in = ImageInput::create(format, false, &config, &mem);
    if (!in) {
      *error = OIIO::geterror();
      return false;
    }
    if (!in->open(std::string("memory.") + format, sp, config)) {
      *error = in->geterror();
      return false;
    }
  }
  if (sp.width <= 0 || sp.height <= 0 || sp.nchannels <= 0 || sp.nchannels > 4) {
    *error = "unsupported dimensions or channel count";
    return false;
  }
  out->width = sp.width;
  out->height = sp.height;
  out->channels = sp.nchannels;
  out->alphaChannel = sp.alpha_channel;
  out->uint16Samples = sp.format == TypeDesc::UINT16;
  // The header's size is untrusted: a tiny file may claim 100000 x 100000.
  if (uint64_t(sp.width) * uint64_t(sp.height) * uint64_t(sp.nchannels) > (uint64_t(1) << 28)) {
    *error =
        "image is " + std::to_string(sp.width) + " x " + std::to_string(sp.height) + ", larger than toonbake decodes";
    return false;
  }
  out->pixels.resize(size_t(sp.width) * size_t(sp.height) * size_t(sp.nchannels));
  if (!in->read_image(0, 0, 0, sp.nchannels, TypeDesc::FLOAT, out->pixels.data())) {
    *error = in->geterror();
    return false;
  }
  in->close();
  return true;
}

bool encodeImage(const char* format, int w, int h, int nc, SampleType sampleType, const float* pixels,
                 std::vector<uint8_t>* result, std::string* error) {
  std::vector<unsigned char> bytes;
  Filesystem::IOVecOutput vec(bytes);
  auto out = ImageOutput::create(format);
  if (!out) {
    *error = OIIO::geterror();
    return false;
  }
  ImageSpec spec(w, h, nc, sampleType == SampleType::Uint16 ? TypeDesc::UINT16 : TypeDesc::UINT8);
  void* proxy = &vec;
  spec.attribute("oiio:ioproxy", TypeDesc::PTR, &proxy);
  spec.attribute("oiio:UnassociatedAlpha", 1);
  if (std::string(format) == "png") spec.attribute("png:compressionLevel", 6);
  else spec.attribute("Compression", std::string(format) + ":90");
  if (!out->open(std::string("memory.") + format, spec) || !out->write_image(TypeDesc::FLOAT, pixels) ||
      !out->close()) {
    *error = out->geterror();
    return false;
  }
  if (bytes.empty()) {
    *error = "the writer produced no bytes";
    return false;
  }
  result->assign(bytes.begin(), bytes.end());
  return true;
}

const ImageCodec kCodec = {
    kImageCodecAbi, sizeof(ImageCodec), "OpenImageIO " OIIO_VERSION_STRING, decodeImage, encodeImage,
};

}  // namespace
}  // namespace toonbake

extern "C" __attribute__((visibility("default"))) const toonbake::ImageCodec* toonbake_image_codec(int abi) {
  return abi == toonbake::kImageCodecAbi ? &toonbake::kCodec : nullptr;
}
