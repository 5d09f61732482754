// Zeroed bytes for the writer's encoded streams, handed out from a few large
// anonymous mappings advised for huge pages, and never reused or freed one
// by one. Why: on the VMs this runs on, a fresh 4 KiB page costs more than
// encoding into it. The streams were one heap vector each (20 MB at fixture
// scale 10, mostly in 4 KiB pages); from here they cost a few 2 MiB faults.
// allocate() is thread-safe; the bytes live until the arena is destroyed,
// and a move keeps them where they are.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <vector>

namespace toonbake {

class ByteArena {
 public:
  ByteArena() = default;
  ByteArena(ByteArena&& other) noexcept;
  ByteArena& operator=(ByteArena&& other) noexcept;
  ~ByteArena();

  // Room for `bytes` more before another mapping is needed (a hint).
  void reserve(size_t bytes);
  // `bytes` zeroed bytes, 16-byte aligned. Throws std::bad_alloc.
  std::span<uint8_t> allocate(size_t bytes);

 private:
  struct Mapping {
    uint8_t* data = nullptr;
    size_t size = 0;
  };
  void map(size_t bytes);  // a new current mapping; the caller holds lock_

  std::unique_ptr<std::mutex> lock_ = std::make_unique<std::mutex>();
  std::vector<Mapping> mappings_;
  size_t used_ = 0;  // of mappings_.back()
};

}  // namespace toonbake
