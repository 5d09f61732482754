// BakeOptions as JSON: the canonical form that goes into cache keys, and the
// per-asset overrides a batch manifest may give ({"draco": true, ...}).
#pragma once

#include <string>

#include "bake/pipeline.h"

namespace toonbake {

// Every option that changes the output, in a fixed key order.
Json bakeOptionsToJson(const BakeOptions& options);

// `overrides` is an object of option names to values. Unknown keys and wrong
// types throw BatchUsageError naming `where` and the key.
BakeOptions applyOptionOverrides(const BakeOptions& base, const Json& overrides, const std::string& where);

}  // namespace toonbake
