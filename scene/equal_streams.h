// Which vertex streams repeat an earlier one: what the writer stores once
// (equal accessors shared) and what the quantize pass quantizes once (an LOD
// level's copies of its LOD0's streams).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "scene/scene.h"

namespace toonbake {

inline constexpr size_t kNoEarlierStream = SIZE_MAX;

// Per stream, the first earlier one with the same semantic, shape, encoding
// and values bit for bit, and the same tag (a caller's extra condition, 0
// when it has none), or kNoEarlierStream. A null stream takes no part.
// Hashed in parallel, matched in order (the same answer for any thread
// count); equal hashes are confirmed byte by byte.
std::vector<size_t> earlierEqualStreams(const std::vector<const Attribute*>& streams,
                                        const std::vector<uint64_t>& tags, int threads);

}  // namespace toonbake
