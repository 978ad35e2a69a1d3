#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <set>

#include "core/Error.hpp"
#include "mapping/MapIO.hpp"
#include "planning/CSpace.hpp"
#include "tests/planning/TestGrids.hpp"

using namespace rangenav;
using rangenav::test::bruteVisible;
using rangenav::test::drawGrid;
using rangenav::test::randomGrid;
using rangenav::test::squareTouchesSegment;
using rangenav::test::Brute;
using rangenav::test::bruteClassify;

namespace {

void expectSame(const CSpace& a, const CSpace& b) {
  ASSERT_EQ(a.classes.size(), b.classes.size());
  for (std::size_t i = 0; i < a.classes.size(); ++i) {
    ASSERT_EQ(a.classes[i], b.classes[i]) << "cell " << i % a.width << "," << i / a.width;
    ASSERT_EQ(a.clearance_m[i], b.clearance_m[i]) << "cell " << i % a.width << "," << i / a.width;
    ASSERT_EQ(a.overlaps_unknown[i], b.overlaps_unknown[i]);
    ASSERT_EQ(a.plannable[i], b.plannable[i]);
  }
}

}  // namespace

TEST(LineRule, SupercoverEqualsSquaresTouchingTheSegment) {
  for (int dy = -9; dy <= 9; ++dy)
    for (int dx = -9; dx <= 9; ++dx) {
      const Eigen::Vector2i a(20, 20), b(20 + dx, 20 + dy);
      std::vector<Eigen::Vector2i> cells;
      forEachLineCell(a, b, [&](int x, int y) {
        cells.emplace_back(x, y);
        return true;
      });
      std::set<std::pair<int, int>> got, back, want;
      for (const auto& c : cells) got.insert({c.x(), c.y()});
      EXPECT_EQ(got.size(), cells.size()) << "a cell visited twice";
      forEachLineCell(b, a, [&](int x, int y) {
        back.insert({x, y});
        return true;
      });
      for (int y = 0; y <= 40; ++y)
        for (int x = 0; x <= 40; ++x)
          if (squareTouchesSegment(a, b, x, y)) want.insert({x, y});
      EXPECT_EQ(got, want) << "offset " << dx << "," << dy;
      EXPECT_EQ(back, want) << "offset " << dx << "," << dy;
      // In order from a to b, each step to a touching cell.
      EXPECT_EQ(cells.front(), a);
      EXPECT_EQ(cells.back(), b);
      for (std::size_t k = 1; k < cells.size(); ++k)
        EXPECT_LE((cells[k] - cells[k - 1]).cwiseAbs().maxCoeff(), 1);
    }
}

TEST(CSpace, DistanceTransformMatchesBruteForceOnRandomGrids) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 12; ++trial) {
    const double p_occ = trial % 3 == 0 ? 0.01 : (trial % 3 == 1 ? 0.1 : 0.4);
    const int w = 17 + trial * 3, h = 11 + trial * 2;
    Grid2D g = randomGrid(rng, w, h, p_occ, 0.05, 0, 0.5);
    if (trial == 5) std::fill(g.cells.begin(), g.cells.end(), Cell::Empty);  // no obstacle at all
    CSpaceConfig cfg;
    cfg.robot_radius_m = 0.5 * (1.0 + trial % 4);   // 1..4 cells
    cfg.blind_radius_m = 0.5 * 3.5;
    cfg.clearance_cap_m = 0.5 * 100.0;              // effectively unclamped
    const CSpace cs = classifyCSpace(g, cfg);
    const Brute b = bruteClassify(g, cfg.robot_radius_m / 0.5, 3.5, 100.0);
    for (std::size_t i = 0; i < g.cells.size(); ++i) {
      ASSERT_NEAR(cs.clearance_m[i], 0.5 * b.clearance_cells[i], 1e-5 * (1.0 + b.clearance_cells[i]))
          << "trial " << trial << " cell " << i;
      ASSERT_EQ(cs.plannable[i], b.plannable[i]) << "trial " << trial << " cell " << i;
      ASSERT_EQ(cs.overlaps_unknown[i], b.overlap[i]) << "trial " << trial << " cell " << i;
    }
  }
}

TEST(CSpace, ClassificationMatchesBruteForceVisibility) {
  std::mt19937 rng(2026);
  int vision_safe = 0, physical_only = 0, hidden_within_blind = 0;
  for (int trial = 0; trial < 24; ++trial) {
    const int w = 24 + trial % 5, h = 20 + trial % 7;
    const double p_occ = 0.05 + 0.03 * (trial % 6);
    Grid2D g = randomGrid(rng, w, h, p_occ, trial % 2 ? 0.02 : 0.0, 2 + trial % 3, 1.0);
    CSpaceConfig cfg;
    cfg.robot_radius_m = trial % 3 == 0 ? 0.5 : (trial % 3 == 1 ? 1.0 : 1.5);
    cfg.blind_radius_m = 3.0 + 0.75 * (trial % 5);  // 3 .. 6 cells, also non-integer
    cfg.clearance_cap_m = 4.0;
    const CSpace cs = classifyCSpace(g, cfg);
    const Brute b = bruteClassify(g, cfg.robot_radius_m, cfg.blind_radius_m, 4.0);
    for (std::size_t i = 0; i < g.cells.size(); ++i) {
      ASSERT_EQ(cs.classes[i], b.cls[i]) << "trial " << trial << " cell " << i % w << "," << i / w << ": "
                                         << toString(cs.classes[i]) << " vs brute " << toString(b.cls[i]);
      vision_safe += cs.classes[i] == ConfigClass::VisionSafe;
      physical_only += cs.classes[i] == ConfigClass::PhysicalSafe;
    }
    // Count vision-safe cells that do have an unknown cell within R_blind (hidden): the case the
    // occlusion rule exists for must actually occur in the data.
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        if (!cs.visionSafe(x, y)) continue;
        bool near = false;
        for (int v = 0; v < h && !near; ++v)
          for (int u = 0; u < w && !near; ++u)
            near = g.at(u, v) == Cell::Unknown && (u - x) * (u - x) + (v - y) * (v - y) <= cfg.blind_radius_m * cfg.blind_radius_m;
        hidden_within_blind += near;
      }
  }
  EXPECT_GT(vision_safe, 200);
  EXPECT_GT(physical_only, 200);
  EXPECT_GT(hidden_within_blind, 20);
}

// The optimised classification (clamped windowed or envelope distance transforms, frontier
// search, pruned line tests) against a straightforward reference on office-like maps at a larger
// scale than the all-pairs brute force above: distances by scanning the disc of the cap, and
// every Unknown cell within R_blind tested with the independent square/segment rule. Both
// transform paths are exercised (cap below and above the windowed limit).
TEST(CSpace, OptimisedClassificationEqualsStraightforwardReferenceOnOfficeMaps) {
  std::mt19937 rng(515);
  int counts[4] = {0, 0, 0, 0};
  for (int trial = 0; trial < 6; ++trial) {
    const int w = 56 + 4 * trial, h = 52 + 2 * trial;
    const Grid2D g = rangenav::test::officeLikeGrid(rng, w, h, 14 + trial % 3, 18 + trial, 0.05);
    CSpaceConfig cfg;
    cfg.robot_radius_m = 0.05 * (1.5 + 0.5 * (trial % 3));         // 1.5 .. 2.5 cells
    cfg.blind_radius_m = 0.05 * (7.0 + 0.5 * trial);               // 7 .. 9.5 cells
    cfg.clearance_cap_m = 0.05 * (trial % 2 ? 60.0 : 5.0 + trial);  // envelope / windowed transform
    const CSpace cs = classifyCSpace(g, cfg);
    const double res = 0.05, rho = cfg.robot_radius_m / res, blind = cfg.blind_radius_m / res;
    const double cap = cfg.clearance_cap_m / res;
    const double rho2 = rho * rho - 1e-9, blind2 = blind * blind + 1e-9;
    const int reach = static_cast<int>(std::ceil(std::max({cap, rho, blind}))) + 1;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        double d_occ2 = 1e18, d_unk2 = 1e18;
        bool sees = false;
        for (int v = std::max(0, y - reach); v <= std::min(h - 1, y + reach); ++v)
          for (int u = std::max(0, x - reach); u <= std::min(w - 1, x + reach); ++u) {
            const double d2 = double(u - x) * (u - x) + double(v - y) * (v - y);
            if (g.at(u, v) == Cell::Occupied) d_occ2 = std::min(d_occ2, d2);
            if (g.at(u, v) == Cell::Unknown) {
              d_unk2 = std::min(d_unk2, d2);
              if (!sees && d2 <= blind2 && bruteVisible(g, {x, y}, {u, v})) sees = true;
            }
          }
        const Cell c = g.at(x, y);
        const bool plannable = c != Cell::Occupied && d_occ2 >= rho2;
        const bool overlap = c == Cell::Unknown || d_unk2 < rho2;
        ConfigClass k = ConfigClass::VisionSafe;
        if (c == Cell::Unknown) k = ConfigClass::Unknown;
        else if (!plannable || overlap) k = ConfigClass::Collision;
        else if (sees) k = ConfigClass::PhysicalSafe;
        const std::size_t i = g.index(x, y);
        // Clearance: the same float expression as the library documents (cells x resolution).
        const float clr = d_occ2 >= cap * cap ? static_cast<float>(cap) * static_cast<float>(res)
                                              : static_cast<float>(std::sqrt(d_occ2)) * static_cast<float>(res);
        ASSERT_EQ(cs.classes[i], k) << "trial " << trial << " cell " << x << "," << y << ": " << toString(cs.classes[i])
                                    << " vs reference " << toString(k);
        ASSERT_EQ(cs.clearance_m[i], clr) << "trial " << trial << " cell " << x << "," << y;
        ASSERT_EQ(cs.plannable[i], plannable) << "trial " << trial << " cell " << x << "," << y;
        ASSERT_EQ(cs.overlaps_unknown[i], overlap) << "trial " << trial << " cell " << x << "," << y;
        ++counts[static_cast<int>(k)];
      }
  }
  // Every class must occur often enough for the comparison to mean something.
  for (int k = 0; k < 4; ++k) EXPECT_GT(counts[k], 300) << toString(static_cast<ConfigClass>(k));
}

// Fig. 5 drawn by hand (1 m cells, robot radius 1.5 m: the disc covers the 3 x 3 block around
// its centre; R_blind 4 m). An unknown pocket sits on top of a wall.
TEST(CSpace, HandMadeCasesOfFigure5) {
  std::map<char, Eigen::Vector2i> m;
  const Grid2D g = drawGrid({
                                "#################",  // row 10
                                "#...............#",
                                "#...............#",
                                "#......c...g....#",  // row 7
                                "#.....???.......#",  // row 6: the unknown pocket
                                "#....#####......#",  // row 5: the wall under it
                                "#...............#",
                                "#.......f.......#",  // row 3
                                "#...........e...#",
                                "#d..............#",  // row 1
                                "#################",
                            },
                            1.0, &m);
  CSpaceConfig cfg;
  cfg.robot_radius_m = 1.5;
  cfg.blind_radius_m = 4.0;
  cfg.clearance_cap_m = 2.5;
  const CSpace cs = classifyCSpace(g, cfg);
  auto at = [&](char k) { return cs.index(m.at(k).x(), m.at(k).y()); };
  // (d): the border wall 1 m away: a collision for planning and following.
  EXPECT_EQ(cs.classes[at('d')], ConfigClass::Collision);
  EXPECT_FALSE(cs.plannable[at('d')]);
  // (b)/(c): the disc overlaps the pocket (1 m below the robot's centre), no obstacle nearer than
  // 2 m: allowed for planning, a collision for path following.
  EXPECT_EQ(cs.classes[at('c')], ConfigClass::Collision);
  EXPECT_TRUE(cs.plannable[at('c')]);
  EXPECT_TRUE(cs.overlaps_unknown[at('c')]);
  EXPECT_FALSE(cs.followable(m['c'].x(), m['c'].y()));
  // (f): pocket cell (8,6) is 3 m straight up, within R_blind, but the wall hides every pocket
  // cell: vision safe.
  EXPECT_EQ(cs.classes[at('f')], ConfigClass::VisionSafe);
  // (g): pocket cell (8,6) is sqrt(10) m away and in view over the wall's right end: physical
  // safe, not vision safe.
  EXPECT_EQ(cs.classes[at('g')], ConfigClass::PhysicalSafe);
  EXPECT_TRUE(directlyVisible(g, m['g'], {8, 6}));
  EXPECT_FALSE(directlyVisible(g, m['f'], {8, 6}));
  // (e): nearest pocket cell 5.66 m away: vision safe; clearance 2 m (the bottom wall).
  EXPECT_EQ(cs.classes[at('e')], ConfigClass::VisionSafe);
  EXPECT_FLOAT_EQ(cs.clearance_m[at('e')], 2.0f);
  EXPECT_FLOAT_EQ(cs.clearance_m[cs.index(12, 3)], 2.5f);  // 3 m from the bottom wall: clamped to the cap
  EXPECT_EQ(cs.at(7, 6), ConfigClass::Unknown);
  // And the whole map agrees with the brute force.
  const Brute b = bruteClassify(g, 1.5, 4.0, 2.5);
  for (std::size_t i = 0; i < g.cells.size(); ++i) EXPECT_EQ(cs.classes[i], b.cls[i]) << i;
}

TEST(CSpace, IncrementalUpdateEqualsFullRecomputation) {
  std::mt19937 rng(99);
  Grid2D g = randomGrid(rng, 140, 110, 0.08, 0.0, 6, 0.1);
  CSpaceConfig cfg;
  cfg.robot_radius_m = 0.25;
  cfg.blind_radius_m = 0.8;
  cfg.clearance_cap_m = 0.6;
  CSpace cs = classifyCSpace(g, cfg);
  std::uniform_int_distribution<int> ux(0, g.width - 1), uy(0, g.height - 1), us(0, 12), uc(0, 2);
  for (int step = 0; step < 30; ++step) {
    // A "scan": a random box of cells takes new states; sometimes a scattered list of cells.
    if (step % 3 == 2) {
      std::vector<Eigen::Vector2i> changed;
      const int cx = ux(rng), cy = uy(rng);
      for (int k = 0; k < 15; ++k) {
        const int x = std::clamp(cx + us(rng) - 6, 0, g.width - 1), y = std::clamp(cy + us(rng) - 6, 0, g.height - 1);
        g.at(x, y) = static_cast<Cell>(uc(rng));
        changed.emplace_back(x, y);
      }
      updateCSpace(cs, g, changed);
    } else {
      CellBox box;
      box.col_min = ux(rng);
      box.row_min = uy(rng);
      box.col_max = std::min(g.width - 1, box.col_min + us(rng));
      box.row_max = std::min(g.height - 1, box.row_min + us(rng));
      for (int y = box.row_min; y <= box.row_max; ++y)
        for (int x = box.col_min; x <= box.col_max; ++x) g.at(x, y) = static_cast<Cell>(uc(rng));
      updateCSpace(cs, g, box);
    }
    const CSpace full = classifyCSpace(g, cfg);
    expectSame(cs, full);
    if (HasFatalFailure()) return;
  }
  // The window is bounded by the change, not by the grid: max(R_blind + 1, rho, cap) + 1 cells.
  const CellBox one = affectedBox(cs, CellBox{70, 50, 70, 50});
  const int margin = std::max({8 + 1, 3, 6}) + 1;
  EXPECT_EQ(one.col_max - one.col_min + 1, 2 * margin + 1);
  EXPECT_EQ(one.row_max - one.row_min + 1, 2 * margin + 1);
}

TEST(CSpace, BadConfigurationIsRejected) {
  const Grid2D g(10, 10, 0.1, Cell::Empty);
  CSpaceConfig cfg;
  cfg.robot_radius_m = 0.0;
  EXPECT_THROW(classifyCSpace(g, cfg), ConfigError);
  cfg.robot_radius_m = 0.5;
  cfg.clearance_cap_m = 0.4;
  EXPECT_THROW(classifyCSpace(g, cfg), ConfigError);
  cfg.clearance_cap_m = 1.0;
  cfg.blind_radius_m = -1.0;
  EXPECT_THROW(classifyCSpace(g, cfg), ConfigError);
  EXPECT_THROW(classifyCSpace(Grid2D(), CSpaceConfig{}), ConfigError);
  cfg.blind_radius_m = 20.1;  // 201 cells: the line table would be too large
  EXPECT_THROW(classifyCSpace(g, cfg), ConfigError);
  CSpace cs = classifyCSpace(g, CSpaceConfig{});
  EXPECT_THROW(updateCSpace(cs, Grid2D(11, 10, 0.1), CellBox{0, 0, 1, 1}), InputError);
}

TEST(CSpace, SafeMapImageHasFourLevelsTopDown) {
  std::map<char, Eigen::Vector2i> m;
  const Grid2D g = drawGrid({
                                "??????????",
                                "..........",
                                "..........",
                                "..........",
                                "..........",
                                ".........v",
                                "#.........",
                            },
                            1.0, &m);
  CSpaceConfig cfg;
  cfg.robot_radius_m = 1.0;
  cfg.blind_radius_m = 3.0;
  cfg.clearance_cap_m = 2.0;
  const CSpace cs = classifyCSpace(g, cfg);
  const std::string dir = ::testing::TempDir();
  writeSafeMap(dir + "/safe.pgm", cs);
  const PgmImage img = readPgm(dir + "/safe.pgm");
  ASSERT_EQ(img.width, 10);
  ASSERT_EQ(img.height, 7);
  EXPECT_EQ(img.pixels[0], safeMapGrey(ConfigClass::Unknown));           // top-left: unknown row
  EXPECT_EQ(img.pixels[6 * 10 + 0], safeMapGrey(ConfigClass::Collision));  // bottom-left: obstacle
  EXPECT_EQ(img.pixels[5 * 10 + 9], safeMapGrey(ConfigClass::VisionSafe)); // (v), 5 rows below the unknown
  EXPECT_EQ(img.pixels[3 * 10 + 5], safeMapGrey(ConfigClass::PhysicalSafe)); // 3 rows below unknown, in view
  std::set<int> levels(img.pixels.begin(), img.pixels.end());
  EXPECT_EQ(levels.size(), 4u);
  writeSafeMap(dir + "/safe.ppm", cs);
  {
    std::ifstream in(dir + "/safe.ppm", std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string header = "P6\n10 7\n255\n";
    ASSERT_EQ(bytes.size(), header.size() + 10 * 7 * 3);
    EXPECT_EQ(bytes.substr(0, header.size()), header);
    // Top-left pixel: unknown (grey); bottom-left: collision (red).
    EXPECT_EQ(static_cast<unsigned char>(bytes[header.size()]), 128);
    EXPECT_EQ(static_cast<unsigned char>(bytes[header.size() + 6 * 10 * 3]), 200);
    EXPECT_EQ(static_cast<unsigned char>(bytes[header.size() + 6 * 10 * 3 + 1]), 30);
  }
  EXPECT_THROW(writeSafeMap(dir + "/safe.png", cs), InputError);
  std::remove((dir + "/safe.pgm").c_str());
  std::remove((dir + "/safe.ppm").c_str());
}
