// The C-space kernels (planning/CSpace.cpp: bit-run line tests, cached blockers, the candidate
// filter and clamped transforms, each as Scalar and, where the CPU has it, AVX2) against an
// independent per-cell brute force, and the incremental update against a full pass, for every
// kernel this CPU can run.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/Error.hpp"
#include "planning/CSpace.hpp"
#include "tests/planning/TestGrids.hpp"

using namespace rangenav;
using rangenav::test::Brute;
using rangenav::test::bruteClassify;
using rangenav::test::officeLikeGrid;
using rangenav::test::randomGrid;

namespace {

std::vector<CSpaceKernel> runnableKernels() {
  std::vector<CSpaceKernel> k{CSpaceKernel::Scalar};
  if (cspaceKernelSupported(CSpaceKernel::Avx2)) k.push_back(CSpaceKernel::Avx2);
  return k;
}

/// The straightforward classification of CSpace.hpp, cell by cell over the whole grid: squared
/// distances to every Occupied and Unknown cell, and EVERY Unknown cell within R_blind tested
/// with the square/segment rule (no frontier, no search bound, no window, no transform).
struct Reference {
  std::vector<ConfigClass> cls;
  std::vector<float> clearance;
  std::vector<std::uint8_t> plannable, overlap;
};

/// The shared brute force (TestGrids.hpp) in CSpace's units: clearance in metres as the float
/// product CSpace forms (the capped distance in cells, times the resolution).
Reference reference(const Grid2D& g, const CSpaceConfig& cfg) {
  const double res = g.resolution_m;
  const Brute b = bruteClassify(g, cfg.robot_radius_m / res, cfg.blind_radius_m / res, cfg.clearance_cap_m / res);
  Reference out;
  out.cls = b.cls;
  out.plannable = b.plannable;
  out.overlap = b.overlap;
  out.clearance.reserve(b.clearance_cells.size());
  for (const double c : b.clearance_cells) out.clearance.push_back(static_cast<float>(c) * static_cast<float>(res));
  return out;
}

std::string where(const Grid2D& g, std::size_t i, const std::string& what) {
  return what + " cell " + std::to_string(i % g.width) + "," + std::to_string(i / g.width);
}

void expectEqualsReference(const CSpace& cs, const Reference& ref, const Grid2D& g, const std::string& what) {
  ASSERT_EQ(cs.classes.size(), ref.cls.size());
  for (std::size_t i = 0; i < ref.cls.size(); ++i) {
    ASSERT_EQ(cs.classes[i], ref.cls[i]) << where(g, i, what) << ": " << toString(cs.classes[i]) << " vs reference "
                                         << toString(ref.cls[i]);
    ASSERT_EQ(cs.clearance_m[i], ref.clearance[i]) << where(g, i, what);
    ASSERT_EQ(cs.plannable[i], ref.plannable[i]) << where(g, i, what);
    ASSERT_EQ(cs.overlaps_unknown[i], ref.overlap[i]) << where(g, i, what);
  }
}

void expectSame(const CSpace& a, const CSpace& b, const Grid2D& g, const std::string& what) {
  ASSERT_EQ(a.classes.size(), b.classes.size());
  for (std::size_t i = 0; i < a.classes.size(); ++i) {
    ASSERT_EQ(a.classes[i], b.classes[i]) << where(g, i, what);
    ASSERT_EQ(a.clearance_m[i], b.clearance_m[i]) << where(g, i, what);
    ASSERT_EQ(a.plannable[i], b.plannable[i]) << where(g, i, what);
    ASSERT_EQ(a.overlaps_unknown[i], b.overlaps_unknown[i]) << where(g, i, what);
  }
}

/// Rings the grid with `border` (Empty: no ring).
void setBorder(Grid2D& g, Cell border) {
  if (border == Cell::Empty) return;
  for (int x = 0; x < g.width; ++x) g.at(x, 0) = g.at(x, g.height - 1) = border;
  for (int y = 0; y < g.height; ++y) g.at(0, y) = g.at(g.width - 1, y) = border;
}

struct Radii {
  double rho, blind, cap;  // [cells]
};

}  // namespace

TEST(CSpaceKernels, NamesAndSupport) {
  EXPECT_STREQ(toString(CSpaceKernel::Auto), "auto");
  EXPECT_STREQ(toString(CSpaceKernel::Scalar), "scalar");
  EXPECT_STREQ(toString(CSpaceKernel::Avx2), "avx2");
  EXPECT_TRUE(cspaceKernelSupported(CSpaceKernel::Auto));
  EXPECT_TRUE(cspaceKernelSupported(CSpaceKernel::Scalar));
  EXPECT_TRUE(cspaceKernelSupported(cspaceKernelAuto()));
  EXPECT_NE(cspaceKernelAuto(), CSpaceKernel::Auto);
  CSpaceConfig cfg;
  cfg.kernel = CSpaceKernel::Avx2;
  const Grid2D g(9, 7, 0.1, Cell::Empty);
  if (cspaceKernelSupported(CSpaceKernel::Avx2)) EXPECT_NO_THROW(classifyCSpace(g, cfg));
  else EXPECT_THROW(classifyCSpace(g, cfg), ConfigError);
  ::testing::Test::RecordProperty("kernels_tested", runnableKernels().size() == 2 ? "scalar,avx2" : "scalar");
}

// Odd sizes (down to 1 x 1 and single rows / columns), Occupied / Unknown / no border rings,
// R_blind 0, 1, 1.5, non-integer and larger than the grid, caps on both transform paths
// (windowed up to 48 cells, exact envelope above).
TEST(CSpaceKernels, EveryKernelEqualsPerCellBruteForce) {
  std::mt19937 rng(20261221);
  const int sizes[][2] = {{1, 1}, {1, 23}, {19, 1}, {7, 5}, {31, 29}, {45, 17}, {37, 41}};
  const Radii radii[] = {{0.5, 0.0, 1.0}, {1.0, 1.0, 2.5}, {1.5, 1.5, 3.0}, {2.0, 7.3, 5.0}, {1.2, 40.0, 60.0}, {3.0, 13.0, 12.5}};
  const Cell borders[] = {Cell::Empty, Cell::Occupied, Cell::Unknown};
  const std::vector<CSpaceKernel> kernels = runnableKernels();
  int counts[4] = {0, 0, 0, 0};
  int trial = 0;
  for (const auto& sz : sizes)
    for (const Radii& rd : radii) {
      ++trial;
      const double p_occ = 0.04 + 0.04 * (trial % 4), p_unk = trial % 3 == 0 ? 0.0 : 0.03;
      Grid2D g = randomGrid(rng, sz[0], sz[1], p_occ, p_unk, 1 + trial % 3, 0.5);
      setBorder(g, borders[trial % 3]);
      CSpaceConfig cfg;
      cfg.robot_radius_m = 0.5 * rd.rho;
      cfg.blind_radius_m = 0.5 * rd.blind;
      cfg.clearance_cap_m = 0.5 * rd.cap;
      const Reference ref = reference(g, cfg);
      for (const CSpaceKernel k : kernels) {
        cfg.kernel = k;
        const CSpace cs = classifyCSpace(g, cfg);
        expectEqualsReference(cs, ref, g,
                              std::string(toString(k)) + " " + std::to_string(sz[0]) + "x" + std::to_string(sz[1]) +
                                  " R " + std::to_string(rd.blind));
        if (HasFatalFailure()) return;
      }
      for (const ConfigClass c : ref.cls) ++counts[static_cast<int>(c)];
    }
  // The comparison must cover every class, the occluded case included.
  for (int k = 0; k < 4; ++k) EXPECT_GT(counts[k], 400) << toString(static_cast<ConfigClass>(k));
}

// Office-like maps (long frontiers, walls and boxes as occluders): the cached blockers and the
// bit-run lines are exercised much more than on noise.
TEST(CSpaceKernels, EveryKernelEqualsPerCellBruteForceOnOfficeMaps) {
  std::mt19937 rng(77);
  const std::vector<CSpaceKernel> kernels = runnableKernels();
  int physical = 0, vision = 0;
  for (int trial = 0; trial < 4; ++trial) {
    const int w = 61 + 6 * trial, h = 47 + 4 * trial;
    const Grid2D g = officeLikeGrid(rng, w, h, 13 + trial, 15 + 2 * trial, 0.05);
    CSpaceConfig cfg;
    cfg.robot_radius_m = 0.05 * (1.0 + 0.5 * trial);
    cfg.blind_radius_m = 0.05 * (trial == 3 ? 30.0 : 6.0 + 3.5 * trial);
    cfg.clearance_cap_m = 0.05 * (trial % 2 ? 50.0 : 4.0 + trial);
    const Reference ref = reference(g, cfg);
    for (const CSpaceKernel k : kernels) {
      cfg.kernel = k;
      expectEqualsReference(classifyCSpace(g, cfg), ref, g, std::string(toString(k)) + " office " + std::to_string(trial));
      if (HasFatalFailure()) return;
    }
    for (const ConfigClass c : ref.cls) {
      physical += c == ConfigClass::PhysicalSafe;
      vision += c == ConfigClass::VisionSafe;
    }
  }
  EXPECT_GT(physical, 1000);
  EXPECT_GT(vision, 1000);
}

// Larger map than the brute force can afford: the kernels against each other (bit for bit).
TEST(CSpaceKernels, KernelsAgreeOnALargeOfficeMap) {
  const std::vector<CSpaceKernel> kernels = runnableKernels();
  if (kernels.size() < 2) GTEST_SKIP() << "AVX2 not available: only the scalar kernel runs here";
  std::mt19937 rng(5);
  const Grid2D g = officeLikeGrid(rng, 301, 257, 40, 70, 0.05);
  CSpaceConfig cfg;
  cfg.robot_radius_m = 0.15;
  cfg.blind_radius_m = 1.25;  // 25 cells
  cfg.clearance_cap_m = 0.6;
  cfg.kernel = CSpaceKernel::Scalar;
  const CSpace a = classifyCSpace(g, cfg);
  cfg.kernel = CSpaceKernel::Avx2;
  const CSpace b = classifyCSpace(g, cfg);
  expectSame(a, b, g, "scalar vs avx2");
  int physical = 0;
  for (const ConfigClass c : a.classes) physical += c == ConfigClass::PhysicalSafe;
  EXPECT_GT(physical, 2000);
}

// Incremental updates (boxes at and across the borders, single cells, scattered lists) equal a
// full pass, for R_blind 0, 1, medium and larger than the grid, for every kernel; the final
// state also equals the brute force.
TEST(CSpaceKernels, IncrementalUpdateEqualsFullPassForEveryKernel) {
  const Radii radii[] = {{0.5, 0.0, 1.0}, {1.0, 1.0, 2.0}, {2.0, 9.5, 6.0}, {1.5, 60.0, 52.0}};
  for (const CSpaceKernel k : runnableKernels())
    for (const Radii& rd : radii) {
      std::mt19937 rng(1234);
      Grid2D g = randomGrid(rng, 53, 39, 0.07, 0.02, 4, 0.1);
      CSpaceConfig cfg;
      cfg.robot_radius_m = 0.1 * rd.rho;
      cfg.blind_radius_m = 0.1 * rd.blind;
      cfg.clearance_cap_m = 0.1 * rd.cap;
      cfg.kernel = k;
      CSpace cs = classifyCSpace(g, cfg);
      std::uniform_int_distribution<int> ux(-4, g.width + 3), uy(-4, g.height + 3), us(0, 9), uc(0, 2);
      const std::string what = std::string(toString(k)) + " R " + std::to_string(rd.blind);
      for (int step = 0; step < 24; ++step) {
        if (step % 4 == 3) {
          std::vector<Eigen::Vector2i> changed;
          for (int n = 0; n < 6; ++n) {
            const int x = std::clamp(ux(rng), 0, g.width - 1), y = std::clamp(uy(rng), 0, g.height - 1);
            g.at(x, y) = static_cast<Cell>(uc(rng));
            changed.emplace_back(x, y);
          }
          updateCSpace(cs, g, changed);
        } else {
          // Possibly partly outside the grid (the update clips it), or hugging a border.
          CellBox box{ux(rng), uy(rng), 0, 0};
          if (step % 4 == 1) box.col_min = step % 8 == 1 ? 0 : g.width - 3;
          box.col_max = box.col_min + us(rng);
          box.row_max = box.row_min + us(rng);
          for (int y = std::max(0, box.row_min); y <= std::min(g.height - 1, box.row_max); ++y)
            for (int x = std::max(0, box.col_min); x <= std::min(g.width - 1, box.col_max); ++x)
              g.at(x, y) = static_cast<Cell>(uc(rng));
          updateCSpace(cs, g, box);
        }
        expectSame(cs, classifyCSpace(g, cfg), g, what + " step " + std::to_string(step));
        if (HasFatalFailure()) return;
      }
      expectEqualsReference(cs, reference(g, cfg), g, what + " final");
      if (HasFatalFailure()) return;
    }
}
