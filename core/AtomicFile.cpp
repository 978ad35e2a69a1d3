#include "core/AtomicFile.hpp"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

#include "core/Error.hpp"
#include "core/Limits.hpp"

namespace rangenav {

std::string temporaryPathFor(const std::string& target) {
  static std::atomic<unsigned> counter{0};
  return target + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
}

void writeAtomically(const std::string& target, const std::function<void(const std::string&)>& write) {
  const std::string tmp = temporaryPathFor(target);
  try {
    write(tmp);
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  if (std::rename(tmp.c_str(), target.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw IoError(target + ": cannot create file (" + why + ")");
  }
}

void writeFileAtomically(const std::string& target, const std::string& bytes) {
  writeAtomically(target, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError(target + ": cannot open for writing (" + std::strerror(errno) + ")");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw IoError(target + ": write failed");
  });
}

void requireRegularFile(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw InputError(path + ": no such file");
  if (S_ISDIR(st.st_mode)) throw InputError(path + ": is a directory, expected a file");
  if (!S_ISREG(st.st_mode)) throw InputError(path + ": not a regular file");
}

namespace {

/// Reads up to `max_bytes` from the start of `path` into a string sized from the file's length,
/// in chunks (std::ostringstream << rdbuf() stopped near 2^31 bytes: a 32-bit count).
std::string readUpTo(const std::string& path, std::uint64_t max_bytes) {
  const std::uint64_t size = fileSize(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open for reading");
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

}  // namespace rangenav

namespace rangenav {

std::string StagedOutputs::stage(const std::string& target) {
  static std::atomic<unsigned> counter{0};
  const auto slash = target.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "" : target.substr(0, slash + 1);
  const std::string name = slash == std::string::npos ? target : target.substr(slash + 1);
  const auto dot = name.find_last_of('.');
  const std::string ext = (dot == std::string::npos || dot == 0) ? "" : name.substr(dot);
  const std::string tmp = dir + "." + name + ".tmp." + std::to_string(::getpid()) + "." +
                          std::to_string(counter++) + ext;
  for (const auto& f : files_)
    if (f.second == target) throw InputError(target + ": named twice as an output");
  files_.emplace_back(tmp, target);
  return tmp;
}

void StagedOutputs::commit() {
  for (const auto& f : files_) {
    struct stat st {};
    if (::stat(f.first.c_str(), &st) != 0) continue;  // a staged output that was not written
    if (std::rename(f.first.c_str(), f.second.c_str()) != 0)
      throw IoError(f.second + ": cannot create file (" + std::strerror(errno) + ")");
  }
  committed_ = true;
}

StagedOutputs::~StagedOutputs() {
  if (committed_) return;
  for (const auto& f : files_) std::remove(f.first.c_str());
}

}  // namespace rangenav
