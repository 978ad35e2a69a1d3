#pragma once
/// \file Median.hpp
/// Internal to rangenav_calibration: the median of a non-empty list (the mean of the two middle
/// values for an even count), shared by the range fit and the target refinement.
#include <algorithm>
#include <cstddef>
#include <vector>

namespace rangenav::calibration_detail {

inline double medianOf(std::vector<double> v) {
  const std::size_t n = v.size();
  const std::size_t mid = n / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  const double hi = v[mid];
  if (n % 2 == 1) return hi;
  const double lo = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5 * (lo + hi);
}

}  // namespace rangenav::calibration_detail
