#include "core/Cloud.hpp"

#include <cmath>

namespace rangenav {

std::size_t OrganizedCloud::validCount() const {
  std::size_t n = 0;
  for (const auto& p : points) n += std::isfinite(p.x) ? 1 : 0;
  return n;
}

}  // namespace rangenav
