#include "scene/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <optional>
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
    : StagedFile(std::move(target), std::span<const std::span<const uint8_t>>(pieces.begin(), pieces.size())) {}

StagedFile::StagedFile(fs::path target, std::span<const std::span<const uint8_t>> pieces) : target_(std::move(target)) {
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

  // writev, up to kBatch pieces a call (the writer's binary is ~1 piece
  // per accessor); `done` bytes of pieces[next] are written already.
  constexpr size_t kBatch = 256;
  size_t next = 0, done = 0;
  while (next < pieces.size()) {
    iovec batch[kBatch];
    size_t count = 0;
    for (size_t i = next; i < pieces.size() && count < kBatch; ++i) {
      const size_t skip = i == next ? done : 0;
      batch[count++] = {const_cast<uint8_t*>(pieces[i].data()) + skip, pieces[i].size() - skip};
    }
    const ssize_t n = ::writev(fd, batch, int(count));
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("cannot write", errno);
    }
    size_t left = size_t(n);
    while (next < pieces.size() && left >= pieces[next].size() - done) {
      left -= pieces[next].size() - done;
      done = 0;
      ++next;
    }
    done += left;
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

namespace {
// A temporary of StagedFile or PreviousFile: ".<target>.tmp-<pid>-<6 chars>".
struct Temporary {
  fs::path path;
  std::string target;  // the file name it stands for
  long pid = 0;
  bool previous = false;  // PreviousFile's "-before" link (the old file), not a staged new one
};

std::optional<Temporary> parseTemporary(const fs::path& path) {
  const std::string name = path.filename().string();
  const size_t mark = name.rfind(".tmp-");
  if (name.empty() || name[0] != '.' || mark == std::string::npos || mark < 2) return std::nullopt;
  const std::string rest = name.substr(mark + 5);  // "<pid>-XXXXXX"
  const size_t dash = rest.find('-');
  if (dash == std::string::npos || rest.size() - dash - 1 != 6) return std::nullopt;
  const long pid = std::strtol(rest.substr(0, dash).c_str(), nullptr, 10);
  if (pid <= 0) return std::nullopt;
  return Temporary{path, name.substr(1, mark - 1), pid, rest.substr(dash + 1) == "before"};
}

// Gone, or a zombie: killed, but not yet reaped by its parent (or, when the
// parent died too, by init, which in a container may take long or never happen).
bool processIsGone(long pid) {
  if (::kill(pid_t(pid), 0) != 0) return errno == ESRCH;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return false;
  const size_t close = line.rfind(')');  // "pid (comm) state ...": comm may hold spaces and parentheses
  return close != std::string::npos && close + 2 < line.size() && line[close + 2] == 'Z';
}

// A .gltf + .bin write (writer.cpp) killed between its two renames left the
// new .bin beside the old .gltf: the old .bin is still linked as
// ".<stem>.bin.tmp-<pid>-before" and the new .gltf, complete and fsynced, is
// still staged. Renaming it into place completes the new pair. While the new
// .bin is still staged too, neither rename happened and the old pair is whole.
void completeInterruptedPairs(const std::vector<Temporary>& stale) {
  for (const Temporary& kept : stale) {
    if (!kept.previous || kept.target.size() < 5 || kept.target.compare(kept.target.size() - 4, 4, ".bin") != 0)
      continue;
    const std::string stem = kept.target.substr(0, kept.target.size() - 4);
    const fs::path dir = kept.path.parent_path();
    auto staged = [&](const std::string& target) -> const Temporary* {
      for (const Temporary& t : stale)
        if (!t.previous && t.pid == kept.pid && t.target == target && t.path.parent_path() == dir) return &t;
      return nullptr;
    };
    if (staged(stem + ".bin")) continue;  // the .bin was not renamed yet: nothing to complete
    if (const Temporary* document = staged(stem + ".gltf")) {
      std::error_code ec;
      fs::rename(document->path, dir / (stem + ".gltf"), ec);
    }
  }
}
}  // namespace

size_t removeStaleTemporaries(const fs::path& dir, bool recursive) {
  std::vector<Temporary> stale;
  auto consider = [&](const fs::directory_entry& entry) {
    if (std::optional<Temporary> t = parseTemporary(entry.path()); t && processIsGone(t->pid))
      stale.push_back(std::move(*t));
  };
  std::error_code ec;
  const fs::path folder = dir.empty() ? fs::path(".") : dir;  // the parent_path() of a bare file name
  if (recursive)
    for (fs::recursive_directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) consider(*it);
  else
    for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) consider(*it);
  completeInterruptedPairs(stale);
  size_t removed = 0;
  for (const Temporary& t : stale) {
    std::error_code rm;
    if (fs::remove(t.path, rm)) ++removed;
  }
  return removed;
}

}  // namespace toonbake
