// Crash-safe file output: write to a temporary file in the target's directory,
// fsync it, then rename it over the target. A reader sees either the old file
// or the complete new one, never a torn write, and a failure leaves no
// temporary file behind.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <span>

namespace toonbake {

// One file staged under a temporary name (".<name>.tmp-<pid>-XXXXXX", made by
// mkstemp next to the target), already written and fsynced, waiting for
// commit() to rename it over the target. Destroying it uncommitted removes the
// temporary file. Staging several files first and committing them last keeps
// a multi-file write (.gltf + .bin) from failing half-way for I/O reasons.
//
// The new file gets the mode of the file it replaces, or 0666 minus the umask.
// Every failure throws AssetError(target, "", message) and cleans up.
class StagedFile {
 public:
  StagedFile(std::filesystem::path target, const void* data, size_t size);
  // The file is the concatenation of `pieces` (so a GLB never needs one
  // contiguous copy of header, JSON and binary data).
  StagedFile(std::filesystem::path target, std::initializer_list<std::span<const uint8_t>> pieces);
  StagedFile(std::filesystem::path target, std::span<const std::span<const uint8_t>> pieces);
  ~StagedFile();
  StagedFile(const StagedFile&) = delete;
  StagedFile& operator=(const StagedFile&) = delete;

  // Renames the temporary file over the target and fsyncs the directory.
  void commit();
  // Removes the temporary file now (also done by the destructor).
  void discard();

  const std::filesystem::path& target() const { return target_; }

 private:
  std::filesystem::path target_;
  std::filesystem::path temp_;
  bool pending_ = false;
};

// Removes, in dir (empty: the current folder; and below it when recursive), the temporaries of StagedFile
// and of the writer's kept old files whose writing process no longer runs (a
// killed bake); returns how many. A .gltf + .bin pair killed between its two
// renames is completed first (the staged new .gltf renamed into place), so the
// pair on disk is whole again: old and old, or new and new.
size_t removeStaleTemporaries(const std::filesystem::path& dir, bool recursive = true);

// StagedFile + commit in one call. Throws AssetError(path, "", message).
void writeFileAtomically(const std::filesystem::path& path, const void* data, size_t size);

}  // namespace toonbake
