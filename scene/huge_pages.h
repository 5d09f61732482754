// Large buffers (a whole asset, its vertex streams, the output) are touched
// once, page by page; on the VMs this runs on every 4 KiB page fault is
// expensive. Asking for transparent huge pages before the first touch was the
// largest part of taking a 27 MiB load + write from 0.57 s to 0.29 s here
// (docs/benchmarks.md, Load and write).
#pragma once

#include <cstddef>
#include <cstdint>

#include <sys/mman.h>

namespace toonbake {

// Advises the kernel to back [data, data + bytes) with huge pages. A hint
// only: harmless where THP is off or the range is small.
inline void adviseHugePages(const void* data, size_t bytes) {
  constexpr size_t kPage = 4096;
  constexpr size_t kWorthIt = size_t(2) << 20;  // one huge page
  if (bytes < kWorthIt || data == nullptr) return;
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(data) + kPage - 1) & ~uintptr_t(kPage - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(data) + bytes) & ~uintptr_t(kPage - 1);
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

// v.reserve(n), the new storage advised for huge pages before anything touches it.
template <class Vector>
void reserveOnHugePages(Vector& v, size_t n) {
  v.reserve(n);
  adviseHugePages(v.data(), v.capacity() * sizeof(*v.data()));
}

}  // namespace toonbake
