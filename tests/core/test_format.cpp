// Numbers as the CLI and the files print them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>
#include <string>

#include "core/Format.hpp"

namespace rangenav {
namespace {

TEST(FormatNumber, ShortestTextThatReadsBackExactly) {
  EXPECT_EQ(formatNumber(0.1), "0.1");
  EXPECT_EQ(formatNumber(0.05), "0.05");
  EXPECT_EQ(formatNumber(4095), "4095");
  EXPECT_EQ(formatNumber(-3.25), "-3.25");
  EXPECT_EQ(formatNumber(0.1 + 0.2), "0.30000000000000004");  // not 0.3: that is another double
  EXPECT_EQ(formatNumber(1e6), "1000000");
  EXPECT_EQ(formatNumber(123456.5), "123456.5");
  EXPECT_EQ(formatNumber(1e-7), "1e-07");
  EXPECT_EQ(formatNumber(0.00012), "0.00012");
  EXPECT_EQ(formatNumber(1e20), "1e+20");
  EXPECT_EQ(formatNumber(0), "0");
  EXPECT_EQ(formatNumber(NAN), "nan");
  EXPECT_EQ(formatNumber(-INFINITY), "-inf");
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1e6, 1e6);
  for (int i = 0; i < 1000; ++i) {
    const double v = u(rng) * std::pow(10.0, static_cast<int>(rng() % 20) - 10);
    EXPECT_EQ(std::strtod(formatNumber(v).c_str(), nullptr), v) << formatNumber(v);
  }
}

TEST(FormatDuration, ThreeSignificantDigitsInMsOrS) {
  EXPECT_EQ(formatDuration(0.956018), "956 ms");
  EXPECT_EQ(formatDuration(0.0123456), "12.3 ms");
  EXPECT_EQ(formatDuration(0.000123456), "0.123 ms");
  EXPECT_EQ(formatDuration(1.23456), "1.23 s");
  EXPECT_EQ(formatDuration(71.349), "71.3 s");
  EXPECT_EQ(formatDuration(123.4), "123 s");
  EXPECT_EQ(formatDuration(4567.8), "4568 s");
  // Rounding that carries into the next decade keeps three digits and the right unit.
  EXPECT_EQ(formatDuration(0.99996), "1.00 s");
  EXPECT_EQ(formatDuration(0.0099996), "10.0 ms");
  EXPECT_EQ(formatDuration(9.996), "10.0 s");
  EXPECT_EQ(formatDuration(0), "0.00 ms");
}

}  // namespace
}  // namespace rangenav
