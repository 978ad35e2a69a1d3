// Regression tests for issue 12 (hardening) in mapping/: 2-D grid sizes from input (map images,
// MovingAI headers) are checked against the documented cell limit before anything is allocated.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/Error.hpp"
#include "core/Limits.hpp"
#include "mapping/Grid2D.hpp"
#include "mapping/MapIO.hpp"

using namespace rangenav;

namespace {
template <typename F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(GridLimits, CheckGridCellsNamesWhatAndRefusesBeforeAllocation) {
  EXPECT_NO_THROW(checkGridCells(8192, 8192, "x"));
  EXPECT_THROW(checkGridCells(8192, 8193, "x"), InputError);
  EXPECT_THROW(checkGridCells(0, 5, "x"), InputError);
  EXPECT_THROW(checkGridCells(1e300, 1e300, "x"), InputError);
  EXPECT_THROW(checkGridCells(NAN, 5, "x"), InputError);
  try {
    checkGridCells(20000, 20000, "map.yaml: resolution");
    FAIL();
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("map.yaml: resolution: a grid of 20000 x 20000 cells", 0), 0u) << m;
    EXPECT_NE(m.find(std::to_string(kMaxGridCells)), std::string::npos) << m;
  }
}

TEST(GridLimits, MovingAiAndMapPgmHeadersBeyondTheLimitAreRefusedNamingTheLine) {
  // Was: 100000 x 100000 passed the per-side check and allocated 10^10 cells (std::bad_alloc).
  std::string m = errorOf([] { parseMovingAiMap("type octile\nheight 100000\nwidth 100000\nmap\n..\n", "big.map", 0.25); });
  EXPECT_NE(m.find("big.map:2-3: MovingAI width x height: a grid of 100000 x 100000 cells"),
            std::string::npos) << m;
  m = errorOf([] { parsePgm("P5\n10000 10000\n255\n" + std::string(10, '\0'), "map.pgm"); });
  EXPECT_NE(m.find("PGM width x height: a grid of 10000 x 10000 cells"), std::string::npos) << m;
  // Within the limit both still read.
  EXPECT_EQ(parseMovingAiMap("type octile\nheight 1\nwidth 2\nmap\n.@\n", "ok.map", 0.25).cells.size(), 2u);
}
