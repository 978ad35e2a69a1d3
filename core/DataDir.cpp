#include "core/DataDir.hpp"

#include <cstdlib>
#include <filesystem>
#include <system_error>

#include "core/Error.hpp"

#ifndef RANGENAV_INSTALL_DATA_DIR
#define RANGENAV_INSTALL_DATA_DIR ""
#endif

namespace rangenav {
namespace fs = std::filesystem;

namespace {
std::string executableDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return "";
  return exe.parent_path().string();
}
}  // namespace

std::vector<std::string> dataDirCandidates() {
  std::vector<std::string> out;
  if (const char* env = std::getenv("RANGENAV_DATA_DIR"); env && *env) out.emplace_back(env);
  const std::string exe_dir = executableDir();
  if (!exe_dir.empty()) out.push_back((fs::path(exe_dir) / ".." / "share" / "rangenav").lexically_normal().string());
  const std::string compiled = RANGENAV_INSTALL_DATA_DIR;
  if (!compiled.empty()) out.push_back(compiled);
  return out;
}

std::string findDataDir() {
  for (const auto& d : dataDirCandidates()) {
    std::error_code ec;
    if (fs::is_directory(d, ec)) return d;
  }
  return "";
}

std::string dataPath(const std::string& relative, const std::string& what) {
  std::string searched;
  for (const auto& d : dataDirCandidates()) {
    std::error_code ec;
    const fs::path p = fs::path(d) / relative;
    if (fs::exists(p, ec)) return p.string();
    searched += (searched.empty() ? "" : ", ") + p.string();
  }
  throw InputError(what + ": '" + relative + "' not found in the data folders (searched " +
                   (searched.empty() ? std::string("none") : searched) + "; set RANGENAV_DATA_DIR)");
}

}  // namespace rangenav
