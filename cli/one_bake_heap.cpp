#include "cli/one_bake_heap.h"

#include <malloc.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <optional>
#include <string>

#include "scene/sanitizer.h"

namespace toonbake {

namespace {

constexpr const char* kTunable = "glibc.malloc.hugetlb";
// Set for the restarted process: never restart twice (a secure-exec process
// has GLIBC_TUNABLES filtered, so its absence alone would loop).
constexpr const char* kRestarted = "TOONBAKE_HEAP_RESTARTED";

bool thpOnlyWhenAdvised() {
  std::ifstream in("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string line;
  return std::getline(in, line) && line.find("[madvise]") != std::string::npos;
}

}  // namespace

std::string hugePageTunables(const char* current) {
  const std::string before = current ? current : "";
  if (before.find(kTunable) != std::string::npos) return "";
  return (before.empty() ? "" : before + ":") + kTunable + "=1";
}

void restartWithHugePageHeap(char** argv) {
  if (kUnderSanitizer || std::getenv(kRestarted)) return;
  // A copy: setenv may free what getenv returned.
  const char* current = std::getenv("GLIBC_TUNABLES");
  const std::optional<std::string> before = current ? std::optional<std::string>(current) : std::nullopt;
  const std::string value = hugePageTunables(current);
  if (value.empty() || !thpOnlyWhenAdvised()) return;
  setenv("GLIBC_TUNABLES", value.c_str(), 1);
  setenv(kRestarted, "1", 1);
  execv("/proc/self/exe", argv);
  // No exec (no /proc, say): go on as we are.
  if (before) setenv("GLIBC_TUNABLES", before->c_str(), 1);
  else unsetenv("GLIBC_TUNABLES");
  unsetenv(kRestarted);
}

// The heap grows in 32 MiB steps and keeps what is freed (up to 256 MiB) for
// the next allocation instead of giving it back to the kernel. Memory given
// back and grown again is faulted in anew page by page, which on these VMs
// costs more than the work done in it (fixture scale 10 --no-lod: 0.363 ->
// 0.333 s, peak RSS +3 MiB; docs/benchmarks.md). Setting these turns off
// glibc's sliding mmap threshold, so it is fixed at that threshold's ceiling:
// blocks up to 32 MiB come from the heap and are reused too (at 128 KiB, the
// cel-LOD trials' buffers were mapped and unmapped one by one). Not for
// batch, a process that should give memory back.
void keepHeapForOneBake() {
  mallopt(M_TOP_PAD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
}

}  // namespace toonbake
