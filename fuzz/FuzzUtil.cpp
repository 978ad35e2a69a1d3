#include "fuzz/FuzzUtil.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <set>
#include <stdexcept>

namespace rangenav::fuzz {
namespace {

// Never destroyed (removeScratch runs at exit, after static destructors may have run).
std::set<std::string>& written() {
  static auto* names = new std::set<std::string>;
  return *names;
}

/// Removes the scratch files and folder at a normal exit (libFuzzer's -runs / -max_total_time).
void removeScratch() {
  for (const auto& p : written()) ::unlink(p.c_str());
  ::rmdir(scratchDir().c_str());
}

}  // namespace

const std::string& scratchDir() {
  static const std::string* dir = new std::string([] {
    // tmpfs when there is one: rewriting a file on ext4 flushes it on close (auto_da_alloc),
    // which made every execution wait for the disk.
    const char* tmp = std::getenv("RANGENAV_FUZZ_TMPDIR");
    if (!tmp || !*tmp) tmp = ::access("/dev/shm", W_OK) == 0 ? "/dev/shm" : std::getenv("TMPDIR");
    std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/rangenav-fuzz-XXXXXX";
    if (!::mkdtemp(pattern.data())) throw std::runtime_error("fuzz: cannot create a scratch folder");
    written();
    std::atexit(removeScratch);
    return pattern;
  }());
  return *dir;
}

std::string writeScratch(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::string path = scratchDir() + "/" + name;
  written().insert(path);
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  if (fd < 0) throw std::runtime_error("fuzz: cannot write " + path);
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd, data + done, size - done);
    if (n <= 0) {
      ::close(fd);
      throw std::runtime_error("fuzz: cannot write " + path);
    }
    done += static_cast<std::size_t>(n);
  }
  ::close(fd);
  return path;
}

std::string writeScratch(const std::string& name, const std::string& bytes) {
  return writeScratch(name, reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
}

void fail(const std::string& what) {
  std::fprintf(stderr, "rangenav fuzz: %s\n", what.c_str());
  std::abort();
}

Split splitAt(const std::uint8_t* data, std::size_t size, const std::string& marker) {
  const std::string all(reinterpret_cast<const char*>(data), size);
  const std::size_t at = all.find(marker);
  if (at == std::string::npos) return {all, ""};
  return {all.substr(0, at), all.substr(at + marker.size())};
}

}  // namespace rangenav::fuzz
