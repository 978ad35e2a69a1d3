// The text of `rangenav --version`.
#include <string>

#include "apps/Commands.hpp"
#include "apps/GeneratedVersion.hpp"

namespace rangenav::cli {

std::string versionText() {
  const std::string commit = RANGENAV_GIT_COMMIT;
  return std::string("rangenav ") + RANGENAV_VERSION + (commit.empty() ? "" : " (git " + commit + ")");
}

}  // namespace rangenav::cli
