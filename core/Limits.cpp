#include "core/Limits.hpp"

#include "core/Error.hpp"

namespace rangenav {

void checkImagePixels(long long rows, long long cols, const std::string& what) {
  const bool small = rows >= 0 && cols >= 0 && rows < (1LL << 31) && cols < (1LL << 31);
  if (small && rows * cols <= kMaxImagePixels) return;
  throw FormatError(what + ": " + std::to_string(rows) + " x " + std::to_string(cols) +
                    (small ? " = " + std::to_string(rows * cols) : std::string()) + " pixels, more than the limit of " +
                    std::to_string(kMaxImagePixels) + " (docs/limits.md)");
}

void checkGridCells(double width, double height, const std::string& what, long long max_cells) {
  if (width >= 1.0 && height >= 1.0 && width * height <= static_cast<double>(max_cells)) return;
  auto txt = [](double v) {
    return std::isfinite(v) && std::fabs(v) < 1e18 ? std::to_string(static_cast<long long>(v)) : std::to_string(v);
  };
  throw InputError(what + ": a grid of " + txt(width) + " x " + txt(height) + " cells, expected at least 1 x 1 and at most " +
                   std::to_string(max_cells) + " cells (docs/limits.md)");
}

double reduceAngle(double a) {
  constexpr double kTwoPi = 6.283185307179586476925286766559;
  return std::abs(a) <= kTwoPi ? a : std::remainder(a, kTwoPi);
}

}  // namespace rangenav
