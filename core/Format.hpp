#pragma once
/// \file Format.hpp
/// Numbers as people read them: the digits that carry meaning and no float noise.
#include <string>

namespace rangenav {

/// The shortest decimal text that reads back as exactly `v` ("0.1", "4095", "1000000", "1e-07",
/// "1e+20", "nan", "inf", "-inf"): a map YAML says `resolution: 0.1`, not 0.10000000000000001.
std::string formatNumber(double v);

/// A duration with three significant digits: milliseconds below one second ("0.123 ms",
/// "12.3 ms", "956 ms"), seconds from there on ("1.23 s", "71.3 s", "123 s", "4567 s").
std::string formatDuration(double seconds);

}  // namespace rangenav
