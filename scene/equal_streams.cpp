// See equal_streams.h.
#include "scene/equal_streams.h"

#include <cstring>
#include <unordered_map>

#include "scene/fnv1a.h"
#include "scene/parallel_for.h"

namespace toonbake {

namespace {

bool sameStream(const Attribute& a, const Attribute& b) {
  return a.semantic == b.semantic && a.components == b.components && a.encoding == b.encoding &&
         a.encodingNormalized == b.encodingNormalized && a.data.size() == b.data.size() &&
         (a.data.empty() || std::memcmp(a.data.data(), b.data.data(), a.data.size() * sizeof(float)) == 0);
}

uint64_t streamHash(const Attribute& a, uint64_t tag) {
  uint64_t h = fnv1a64(a.semantic.data(), a.semantic.size());
  const uint32_t shape[3] = {uint32_t(a.components), uint32_t(a.encoding), uint32_t(a.encodingNormalized)};
  h = fnv1a64(shape, sizeof(shape), h);
  h = fnv1a64(&tag, sizeof(tag), h);
  return fnv1a64Words(a.data.data(), a.data.size() * sizeof(float), h);
}

}  // namespace

std::vector<size_t> earlierEqualStreams(const std::vector<const Attribute*>& streams,
                                        const std::vector<uint64_t>& tags, int threads) {
  auto tagOf = [&](size_t i) { return i < tags.size() ? tags[i] : uint64_t(0); };
  std::vector<uint64_t> hashes(streams.size(), 0);
  parallelFor(streams.size(), threads, [&](size_t i) {
    if (streams[i]) hashes[i] = streamHash(*streams[i], tagOf(i));
  });
  std::vector<size_t> sameAs(streams.size(), kNoEarlierStream);
  std::unordered_map<uint64_t, std::vector<size_t>> firstOf;
  for (size_t i = 0; i < streams.size(); ++i) {
    if (!streams[i]) continue;
    std::vector<size_t>& candidates = firstOf[hashes[i]];
    for (size_t j : candidates)
      if (tagOf(j) == tagOf(i) && sameStream(*streams[j], *streams[i])) {
        sameAs[i] = j;
        break;
      }
    if (sameAs[i] == kNoEarlierStream) candidates.push_back(i);
  }
  return sameAs;
}

}  // namespace toonbake
