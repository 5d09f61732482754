// The heap of a process that runs one bake and exits: a bake allocates a few
// hundred MiB in large blocks, fills each once and exits, so what costs is
// the kernel faulting pages in, not malloc's bookkeeping.
#pragma once

#include <string>

namespace toonbake {

// GLIBC_TUNABLES for the restart: `current` (may be null) with
// glibc.malloc.hugetlb=1 appended; empty when `current` sets that tunable
// already (the caller chose, or this is the restarted process).
std::string hugePageTunables(const char* current);

// Where transparent huge pages are given only to memory that asks for them
// (THP "madvise", as on Debian's and these VMs' kernels), runs this program
// again with glibc's `glibc.malloc.hugetlb=1` tunable, under which malloc asks
// for huge pages for every heap it maps. The tunable is read only at process
// start, hence the exec. Returns without doing anything when the tunable is
// set already, when THP is "always" or "never", under a sanitizer (its own
// allocator) or after one restart; returns, with the environment as it was,
// when the exec fails. argv is main's.
void restartWithHugePageHeap(char** argv);

// Grow the heap in 32 MiB steps and keep what is freed (see the .cpp).
void keepHeapForOneBake();

}  // namespace toonbake
