// Triangle strips and fans become triangle lists at load time so that every
// pass handles one triangle topology. Points and lines stay as they are.
#pragma once

#include "scene/scene.h"

namespace toonbake {

// `mode` is the glTF primitive mode (0..6). Rewrites prim.indices for modes 5
// and 6 (making the primitive indexed) and returns the mode to store.
PrimitiveMode toListTopology(int mode, Primitive& prim);

}  // namespace toonbake
