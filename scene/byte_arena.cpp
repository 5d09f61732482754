#include "scene/byte_arena.h"

#include <algorithm>
#include <new>
#include <utility>

#include <sys/mman.h>

#include "scene/huge_pages.h"

namespace toonbake {

namespace {
constexpr size_t kAlignment = 16;
constexpr size_t kMinimumMapping = size_t(1) << 20;

size_t alignUp(size_t n, size_t a) { return (n + a - 1) / a * a; }
}  // namespace

ByteArena::ByteArena(ByteArena&& other) noexcept
    : lock_(std::move(other.lock_)), mappings_(std::move(other.mappings_)), used_(other.used_) {
  other.lock_ = std::make_unique<std::mutex>();
  other.mappings_.clear();
  other.used_ = 0;
}

ByteArena& ByteArena::operator=(ByteArena&& other) noexcept {
  std::swap(lock_, other.lock_);
  std::swap(mappings_, other.mappings_);
  std::swap(used_, other.used_);
  return *this;
}

ByteArena::~ByteArena() {
  for (const Mapping& m : mappings_) ::munmap(m.data, m.size);
}

void ByteArena::map(size_t bytes) {
  const size_t size = alignUp(std::max(bytes, kMinimumMapping), size_t(4096));
  void* data = ::mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (data == MAP_FAILED) throw std::bad_alloc();
  adviseHugePages(data, size);
  mappings_.push_back({static_cast<uint8_t*>(data), size});
  used_ = 0;
}

void ByteArena::reserve(size_t bytes) {
  std::lock_guard<std::mutex> guard(*lock_);
  if (mappings_.empty() || mappings_.back().size - used_ < bytes) map(bytes);
}

std::span<uint8_t> ByteArena::allocate(size_t bytes) {
  std::lock_guard<std::mutex> guard(*lock_);
  const size_t size = alignUp(bytes, kAlignment);
  if (mappings_.empty() || mappings_.back().size - used_ < size) map(std::max(size, kMinimumMapping));
  uint8_t* data = mappings_.back().data + used_;
  used_ += size;
  return {data, bytes};
}

}  // namespace toonbake
