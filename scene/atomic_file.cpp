#include "scene/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <string>
#include <system_error>
#include <vector>

#include "scene/error.h"

namespace toonbake {

namespace fs = std::filesystem;

namespace {

std::string errnoMessage(int err) { return std::generic_category().message(err); }

// The process umask without changing it (umask(2) can only be read by setting
// it, which races with other threads creating files). Linux reports it in
// /proc/self/status since 4.7; fall back to the usual 022.
mode_t currentUmask() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("Umask:", 0) == 0) {
      try {
        return mode_t(std::stoul(line.substr(6), nullptr, 8) & 0777);
      } catch (const std::exception&) {
        break;
      }
    }
  }
  return 022;
}

mode_t modeForNewFile(const fs::path& target) {
  struct stat st {};
  if (::stat(target.c_str(), &st) == 0 && S_ISREG(st.st_mode)) return st.st_mode & 07777;
  return 0666 & ~currentUmask();
}

// Best effort: makes the rename durable. A failure here cannot be undone (the
// new file is already in place), so it is not reported.
void fsyncDirectory(const fs::path& dir) {
  int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

fs::path directoryOf(const fs::path& target) {
  fs::path dir = target.parent_path();
  return dir.empty() ? fs::path(".") : dir;
}

}  // namespace

StagedFile::StagedFile(fs::path target, const void* data, size_t size)
    : StagedFile(std::move(target), {std::span<const uint8_t>(static_cast<const uint8_t*>(data), size)}) {}

StagedFile::StagedFile(fs::path target, std::initializer_list<std::span<const uint8_t>> pieces)
    : target_(std::move(target)) {
  const std::string targetName = target_.string();
  const std::string fileName = target_.filename().string();
  if (fileName.empty() || fileName == "." || fileName == "..") throw AssetError(targetName, "", "not a file name");
  const fs::path dir = directoryOf(target_);

  // The pid in the name lets a later run tell a dead writer's leftovers
  // (removeStaleTemporaries) from a live writer's work in progress.
  std::string pattern = (dir / ("." + fileName + ".tmp-" + std::to_string(::getpid()) + "-XXXXXX")).string();
  std::vector<char> buffer(pattern.begin(), pattern.end());
  buffer.push_back('\0');
  int fd = ::mkstemp(buffer.data());
  if (fd < 0) {
    int err = errno;
    throw AssetError(targetName, "", "cannot create a temporary file in " + dir.string() + ": " + errnoMessage(err));
  }
  temp_ = fs::path(buffer.data());
  pending_ = true;

  auto fail = [&](const std::string& what, int err) {
    if (fd >= 0) ::close(fd);
    ::unlink(temp_.c_str());
    pending_ = false;
    throw AssetError(targetName, "", what + " " + temp_.string() + ": " + errnoMessage(err));
  };

  for (const std::span<const uint8_t>& piece : pieces) {
    const unsigned char* bytes = piece.data();
    const size_t size = piece.size();
    size_t written = 0;
    while (written < size) {
      ssize_t n = ::write(fd, bytes + written, size - written);
      if (n < 0) {
        if (errno == EINTR) continue;
        fail("cannot write", errno);
      }
      written += size_t(n);
    }
  }
  if (::fchmod(fd, modeForNewFile(target_)) != 0) fail("cannot set the mode of", errno);
  if (::fsync(fd) != 0) fail("cannot fsync", errno);
  int closeResult = ::close(fd);
  fd = -1;
  if (closeResult != 0) fail("cannot close", errno);
}

StagedFile::~StagedFile() { discard(); }

void StagedFile::discard() {
  if (!pending_) return;
  ::unlink(temp_.c_str());
  pending_ = false;
}

void StagedFile::commit() {
  if (!pending_) throw AssetError(target_.string(), "", "internal error: nothing staged to commit");
  if (::rename(temp_.c_str(), target_.c_str()) != 0) {
    int err = errno;
    discard();
    throw AssetError(target_.string(), "", "cannot rename " + temp_.string() + ": " + errnoMessage(err));
  }
  pending_ = false;
  fsyncDirectory(directoryOf(target_));
}

void writeFileAtomically(const fs::path& path, const void* data, size_t size) {
  StagedFile staged(path, data, size);
  staged.commit();
}

size_t removeStaleTemporaries(const fs::path& dir) {
  size_t removed = 0;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const size_t mark = name.rfind(".tmp-");
    if (name.empty() || name[0] != '.' || mark == std::string::npos) continue;
    const std::string rest = name.substr(mark + 5);  // "<pid>-XXXXXX"
    const size_t dash = rest.find('-');
    if (dash == std::string::npos || rest.size() - dash - 1 != 6) continue;
    const long pid = std::strtol(rest.substr(0, dash).c_str(), nullptr, 10);
    if (pid <= 0 || (::kill(pid_t(pid), 0) == 0 || errno != ESRCH)) continue;
    std::error_code rm;
    if (fs::remove(it->path(), rm)) ++removed;
  }
  return removed;
}

}  // namespace toonbake
