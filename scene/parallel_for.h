// The one thread pool of the bake, and its one convention for `threads`:
// 0 = all hardware threads, 1 = the calling thread only, N = up to N.
//
// Runs f(i) for i in [0, count) on up to `threads` threads (0: the hardware's),
// each thread taking the next index as it becomes free, so a few large items
// do not leave the other threads idle. Callers write results into slot i, so
// what they produce does not depend on the thread count. The first exception
// thrown by any f(i) is rethrown on the calling thread after all threads have
// stopped (the remaining indices are skipped).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace toonbake {

inline int hardwareThreads() { return int(std::max(1u, std::thread::hardware_concurrency())); }

template <class F>
void parallelFor(size_t count, int threads, F&& f) {
  if (threads <= 0) threads = hardwareThreads();
  const size_t workers = std::min(size_t(threads), count);
  if (workers <= 1) {
    for (size_t i = 0; i < count; ++i) f(i);
    return;
  }
  std::atomic<size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex errorLock;
  auto work = [&] {
    for (size_t i; !failed && (i = next++) < count;) {
      try {
        f(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(errorLock);
        if (!error) error = std::current_exception();
        failed = true;
      }
    }
  };
  std::vector<std::thread> pool;
  for (size_t w = 0; w < workers; ++w) pool.emplace_back(work);
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace toonbake
