#include "core/Format.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <system_error>

namespace rangenav {

std::string formatNumber(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (v == 0) return std::signbit(v) ? "-0" : "0";
  // The shortest digits that read back exactly, as d.ddde±x, then written out in fixed notation
  // unless the exponent is far from 0 (1e+20, 1e-07 stay scientific; 1000000 does not).
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, std::fabs(v), std::chars_format::scientific);
  const std::string sci(buf, r.ec == std::errc() ? r.ptr : buf);
  const std::size_t e = sci.find('e');
  std::string digits = sci.substr(0, e);
  digits.erase(std::remove(digits.begin(), digits.end(), '.'), digits.end());
  const int exp = std::stoi(sci.substr(e + 1));
  const std::string sign = v < 0 ? "-" : "";
  if (exp < -5 || exp > 16) return sign + sci;
  const auto n = static_cast<int>(digits.size());
  if (exp < 0) return sign + "0." + std::string(static_cast<std::size_t>(-exp - 1), '0') + digits;
  if (n <= exp + 1) return sign + digits + std::string(static_cast<std::size_t>(exp + 1 - n), '0');
  return sign + digits.substr(0, static_cast<std::size_t>(exp + 1)) + "." + digits.substr(static_cast<std::size_t>(exp + 1));
}

namespace {

/// `v` (>= 0) with three significant digits and no exponent ("0.123", "12.3", "956", "4567").
std::string threeDigits(double v) {
  int decimals = 2;
  if (v > 0) {
    int p = static_cast<int>(std::floor(std::log10(v)));
    if (std::round(v / std::pow(10.0, p - 2)) >= 1000.0) ++p;  // 9.996 rounds to 10.0
    decimals = p >= 2 ? 0 : 2 - p;
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

}  // namespace

std::string formatDuration(double seconds) {
  if (!std::isfinite(seconds)) return formatNumber(seconds) + " s";
  const double a = std::fabs(seconds);
  const std::string sign = seconds < 0 ? "-" : "";
  if (a * 1000.0 < 999.5) return sign + threeDigits(a * 1000.0) + " ms";
  return sign + threeDigits(a) + " s";
}

}  // namespace rangenav
