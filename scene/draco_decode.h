// KHR_draco_mesh_compression decoding with Draco's core Decoder, after the
// buffer view holding the compressed bytes has been bounds-checked.
#pragma once

#include <span>

#include "scene/accessors.h"

namespace toonbake {

// Fills prim's indices and the attributes named in the extension's
// "attributes" map (semantic -> Draco unique id). `accessors` supplies each
// semantic's declared accessor, whose count must match the decoded points.
void decodeDracoPrimitive(const JsonContext& c, const std::string& pointer, const Json& primitiveJson,
                          const Json& extension, const BinaryData& data, const Accessors& accessors, Primitive& prim);

}  // namespace toonbake
