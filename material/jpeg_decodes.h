// Whether a JPEG decodes, without the pixels: texture validation
// (texture_resize.cpp) only has to prove that an image that needs no resize
// is readable. libjpeg-turbo reads the whole entropy-coded stream, every scan
// of a baseline or progressive file, but at 1/8 scale, so the inverse DCT,
// upsampling and colour conversion run on the DC terms only: the asset
// yard's seven JPEGs (23 Mpx) in 130 ms where stb_image's full decode took
// 276 ms.
// Any libjpeg error or warning (corrupt or truncated data, which it would
// otherwise paper over) is a failure: the caller then asks the decoders that
// had the word before.
#pragma once

#include <cstddef>
#include <cstdint>

namespace toonbake {

bool jpegDecodes(const uint8_t* data, size_t size);

}  // namespace toonbake
