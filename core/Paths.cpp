#include "core/Paths.hpp"

#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/AtomicFile.hpp"
#include "core/Error.hpp"

namespace rangenav {

std::string stemOf(const std::string& path) {
  const std::string name = baseName(path);
  const auto dot = name.find_last_of('.');
  return dot == std::string::npos || dot == 0 ? name : name.substr(0, dot);
}

std::string withoutExtension(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const std::size_t name_start = slash == std::string::npos ? 0 : slash + 1;
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos || dot <= name_start) return path;
  return path.substr(0, dot);
}

std::string baseName(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

std::string extensionOf(const std::string& path) {
  const std::string name = baseName(path);
  const auto dot = name.find_last_of('.');
  return dot == std::string::npos || dot == 0 ? std::string() : name.substr(dot);
}

std::string resolveBeside(const std::string& anchor_file, const std::string& path) {
  if (path.empty() || path[0] == '/') return path;
  const auto slash = anchor_file.find_last_of('/');
  return slash == std::string::npos ? path : anchor_file.substr(0, slash + 1) + path;
}

std::string directoryOf(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

namespace {

/// True when `dir` holds nothing but temporaries of ours (which it removes first when stale).
bool emptyButOurTemporaries(const std::string& dir) {
  removeStaleTemporaries(dir);
  DIR* d = ::opendir(dir.c_str());
  if (!d) return false;
  bool empty = true;
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    if (name != "." && name != "..") empty = false;
  }
  ::closedir(d);
  return empty;
}

}  // namespace

void CreatedDirectories::make(const std::string& dir) {
  if (dir.empty() || dir == ".") return;
  // Every prefix ending before a '/', then the whole path.
  std::vector<std::string> prefixes;
  for (std::size_t pos = dir.find('/', 1); pos != std::string::npos; pos = dir.find('/', pos + 1))
    if (dir[pos - 1] != '/') prefixes.push_back(dir.substr(0, pos));
  prefixes.push_back(dir);
  for (const auto& p : prefixes) {
    if (::mkdir(p.c_str(), 0777) == 0) {
      created_.push_back(p);
      continue;
    }
    const int err = errno;
    struct stat st {};
    if (err == EEXIST && ::stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) continue;
    if (err == EEXIST) throw IoError(dir + ": cannot create the output directory (" + p + ": " + std::strerror(ENOTDIR) + ")");
    throw IoError(dir + ": cannot create the output directory (" + std::strerror(err) + ")");
  }
}

CreatedDirectories::~CreatedDirectories() {
  for (auto it = created_.rbegin(); it != created_.rend(); ++it)
    if (emptyButOurTemporaries(*it)) ::rmdir(it->c_str());
}

}  // namespace rangenav
