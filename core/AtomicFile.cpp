#include "core/AtomicFile.hpp"

#include "core/Paths.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <set>
#include <limits>
#include <sstream>

#include "core/Error.hpp"
#include "core/Limits.hpp"

namespace rangenav {

namespace {

std::string cause() { return std::strerror(errno); }

/// The temporaries this process has created and not yet renamed or removed, for
/// removeTemporariesForExit(). Every temporary is registered before it is created.
struct LiveTemporaries {
  std::mutex mutex;
  std::set<std::string> paths;
};

LiveTemporaries& live() {
  static LiveTemporaries* l = new LiveTemporaries;  // never destroyed: usable until _exit
  return *l;
}

void registerTemporary(const std::string& path) {
  std::lock_guard<std::mutex> lock(live().mutex);
  live().paths.insert(path);
}

/// Removes a temporary and forgets it.
void discardTemporary(const std::string& path) {
  std::lock_guard<std::mutex> lock(live().mutex);
  std::remove(path.c_str());
  live().paths.erase(path);
}

bool allDigits(const std::string& s) {
  if (s.empty() || s.size() > 18) return false;
  for (const char c : s)
    if (c < '0' || c > '9') return false;
  return true;
}

/// "NAME.tmp.PID.N" -> NAME, PID; false when `s` does not end in ".tmp.PID.N" after a non-empty NAME.
bool splitTmpSuffix(const std::string& s, std::string& name, long& pid) {
  const auto dot_n = s.find_last_of('.');
  if (dot_n == std::string::npos || !allDigits(s.substr(dot_n + 1))) return false;
  const auto dot_pid = dot_n == 0 ? std::string::npos : s.find_last_of('.', dot_n - 1);
  if (dot_pid == std::string::npos || !allDigits(s.substr(dot_pid + 1, dot_n - dot_pid - 1))) return false;
  if (dot_pid < 4 || s.compare(dot_pid - 4, 4, ".tmp") != 0 || dot_pid - 4 == 0) return false;
  name = s.substr(0, dot_pid - 4);
  pid = std::stol(s.substr(dot_pid + 1, dot_n - dot_pid - 1));
  return true;
}

}  // namespace

std::string temporaryPathFor(const std::string& target) {
  static std::atomic<unsigned> counter{0};
  return target + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
}

void writeAtomically(const std::string& target, const std::function<void(const std::string&)>& write) {
  const std::string tmp = temporaryPathFor(target);
  registerTemporary(tmp);
  try {
    write(tmp);
  } catch (...) {
    discardTemporary(tmp);
    throw;
  }
  std::unique_lock<std::mutex> lock(live().mutex);
  if (std::rename(tmp.c_str(), target.c_str()) != 0) {
    const std::string why = cause();
    std::remove(tmp.c_str());
    live().paths.erase(tmp);
    throw IoError(target + ": cannot create file (" + why + ")");
  }
  live().paths.erase(tmp);
}

void writeFileBytes(const std::string& path, const std::string& bytes) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw IoError(path + ": cannot open for writing (" + cause() + ")");
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = n < 0 ? cause() : std::string("no progress");
      ::close(fd);
      throw IoError(path + ": write failed (" + why + ")");
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) throw IoError(path + ": write failed (" + cause() + ")");
}

void writeFileAtomically(const std::string& target, const std::string& bytes) {
  writeAtomically(target, [&](const std::string& tmp) {
    try {
      writeFileBytes(tmp, bytes);
    } catch (const IoError& e) {
      // Name the target (the temporary is an implementation detail), keep the cause.
      std::string what = e.what();
      if (what.compare(0, tmp.size(), tmp) == 0) what = target + what.substr(tmp.size());
      throw IoError(what);
    }
  });
}

void requireRegularFile(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT || errno == ENOTDIR) throw InputError(path + ": no such file");
    throw InputError(path + ": cannot read (" + cause() + ")");
  }
  if (S_ISDIR(st.st_mode)) throw InputError(path + ": is a directory, expected a file");
  if (!S_ISREG(st.st_mode)) throw InputError(path + ": not a regular file");
}

namespace {

/// Reads up to `max_bytes` from the start of `path` into a string sized from the file's length,
/// in chunks (std::ostringstream << rdbuf() stopped near 2^31 bytes: a 32-bit count).
std::string readUpTo(const std::string& path, std::uint64_t max_bytes) {
  const std::uint64_t size = fileSize(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open for reading (" + cause() + ")");
  const std::uint64_t want = std::min(size, max_bytes);
  std::string bytes;
  bytes.resize(static_cast<std::size_t>(want));
  std::uint64_t done = 0;
  constexpr std::uint64_t kChunk = 1ULL << 26;
  while (done < want) {
    const std::uint64_t n = std::min(kChunk, want - done);
    in.read(&bytes[static_cast<std::size_t>(done)], static_cast<std::streamsize>(n));
    const std::uint64_t got = static_cast<std::uint64_t>(in.gcount());
    done += got;
    if (got < n) break;
  }
  if (done < want)
    throw IoError(path + ": read " + std::to_string(done) + " of " + std::to_string(want) + " bytes (" +
                  (in.bad() ? std::string(std::strerror(errno)) : std::string("the file shrank while being read")) + ")");
  return bytes;
}

}  // namespace

std::uint64_t fileSize(const std::string& path) {
  requireRegularFile(path);
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw InputError(path + ": cannot read (" + std::strerror(errno) + ")");
  return static_cast<std::uint64_t>(st.st_size);
}

std::string readFile(const std::string& path) { return readUpTo(path, std::numeric_limits<std::uint64_t>::max()); }

std::string readFilePrefix(const std::string& path, std::size_t max_bytes) { return readUpTo(path, max_bytes); }

bool parseTemporaryName(const std::string& file_name, long& pid) {
  if (file_name.find('/') != std::string::npos) return false;
  std::string name;
  // .NAME.tmp.PID.N.EXT (StagedOutputs), EXT = NAME's extension.
  if (file_name.size() > 1 && file_name[0] == '.') {
    const std::string ext = extensionOf(file_name);
    if (!ext.empty() && file_name.size() > ext.size()) {
      const std::string body = file_name.substr(1, file_name.size() - 1 - ext.size());
      if (splitTmpSuffix(body, name, pid) && extensionOf(name) == ext) return true;
    }
    if (splitTmpSuffix(file_name.substr(1), name, pid) && extensionOf(name).empty()) return true;
  }
  // NAME.tmp.PID.N (writeAtomically).
  return splitTmpSuffix(file_name, name, pid);
}

std::size_t removeStaleTemporaries(const std::string& dir) {
  DIR* d = ::opendir(dir.empty() ? "." : dir.c_str());
  if (!d) return 0;
  std::vector<std::string> stale;
  const long self = static_cast<long>(::getpid());
  while (const dirent* e = ::readdir(d)) {
    long pid = 0;
    if (!parseTemporaryName(e->d_name, pid) || pid <= 0 || pid == self) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive (or not ours to judge)
    const std::string path = (dir.empty() ? std::string(".") : dir) + "/" + e->d_name;
    struct stat st {};
    if (::lstat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode)) stale.push_back(path);
  }
  ::closedir(d);
  std::size_t removed = 0;
  for (const auto& f : stale) removed += std::remove(f.c_str()) == 0;
  return removed;
}

std::size_t removeTemporariesForExit() noexcept {
  // Locked for good: a commit in progress finishes first, no writer registers a new temporary.
  live().mutex.lock();
  std::size_t n = 0;
  for (const auto& p : live().paths) n += ::unlink(p.c_str()) == 0;
  return n;
}

}  // namespace rangenav

namespace rangenav {

std::string StagedOutputs::stage(const std::string& target) {
  static std::atomic<unsigned> counter{0};
  const auto slash = target.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "" : target.substr(0, slash + 1);
  const std::string name = slash == std::string::npos ? target : target.substr(slash + 1);
  const std::string tmp = dir + "." + name + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++) + extensionOf(name);
  for (const auto& f : files_)
    if (f.second == target) throw InputError(target + ": named twice as an output");
  registerTemporary(tmp);
  files_.emplace_back(tmp, target);
  return tmp;
}

void StagedOutputs::commit() {
  // Under the registry's lock: a signal's clean-up waits until every output is in place.
  std::lock_guard<std::mutex> lock(live().mutex);
  for (const auto& f : files_) {
    struct stat st {};
    if (::stat(f.first.c_str(), &st) != 0) continue;  // a staged output that was not written
    if (std::rename(f.first.c_str(), f.second.c_str()) != 0)
      throw IoError(f.second + ": cannot create file (" + std::strerror(errno) + ")");
    live().paths.erase(f.first);
  }
  for (const auto& f : files_) live().paths.erase(f.first);
  committed_ = true;
}

std::string StagedOutputs::withTargetNames(std::string text) const {
  for (const auto& [tmp, target] : files_) {
    // The temporary itself, and temporaries made beside it (writeAtomically: TMP.tmp.PID.N).
    for (auto pos = text.find(tmp); pos != std::string::npos; pos = text.find(tmp, pos + target.size())) {
      std::size_t end = pos + tmp.size();
      long pid = 0;
      const auto stop = text.find_first_of(": ()", end);
      const std::string rest = text.substr(end, stop == std::string::npos ? std::string::npos : stop - end);
      if (!rest.empty() && parseTemporaryName("x" + rest, pid)) end += rest.size();
      text.replace(pos, end - pos, target);
    }
  }
  return text;
}

StagedOutputs::~StagedOutputs() {
  if (committed_) return;
  for (const auto& f : files_) discardTemporary(f.first);
}

}  // namespace rangenav
