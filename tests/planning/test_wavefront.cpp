#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <queue>

#include "core/Error.hpp"
#include "planning/Wavefront.hpp"
#include "tests/planning/TestGrids.hpp"

using namespace rangenav;
using rangenav::test::drawGrid;
using rangenav::test::randomGrid;

namespace {

/// Independent reference: Dijkstra with a binary heap on doubles, 8-connected, no corner cutting,
/// edge cost len(a, b) * factor(b) into cell b. Distances from `goal` to every cell [cells].
std::vector<double> dijkstraFrom(const std::vector<std::uint8_t>& pass, int w, int h, Eigen::Vector2i goal,
                                 const std::function<double(int, int)>& factor) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> d(pass.size(), inf);
  auto idx = [w](int x, int y) { return static_cast<std::size_t>(y) * w + x; };
  auto ok = [&](int x, int y) { return x >= 0 && y >= 0 && x < w && y < h && pass[idx(x, y)]; };
  if (!ok(goal.x(), goal.y())) return d;
  using Item = std::pair<double, std::size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  d[idx(goal.x(), goal.y())] = 0.0;
  open.push({0.0, idx(goal.x(), goal.y())});
  while (!open.empty()) {
    const auto [dist, b] = open.top();
    open.pop();
    if (dist > d[b]) continue;
    const int bx = static_cast<int>(b % w), by = static_cast<int>(b / w);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (!dx && !dy) continue;
        const int ax = bx + dx, ay = by + dy;
        if (!ok(ax, ay)) continue;
        if (dx && dy && (!ok(ax, by) || !ok(bx, ay))) continue;
        // Moving from a into b costs len * factor(b).
        const double nd = dist + ((dx && dy) ? std::sqrt(2.0) : 1.0) * factor(bx, by);
        if (nd < d[idx(ax, ay)]) {
          d[idx(ax, ay)] = nd;
          open.push({nd, idx(ax, ay)});
        }
      }
  }
  return d;
}

/// A path is a chain of 8-neighbours over passable cells with no corner cutting.
void expectValidPath(const PlanResult& r, const CSpace& cs, Eigen::Vector2i start, Eigen::Vector2i goal) {
  ASSERT_FALSE(r.path.empty());
  EXPECT_EQ(r.path.front(), start);
  EXPECT_EQ(r.path.back(), goal);
  double len = 0.0;
  for (std::size_t k = 0; k < r.path.size(); ++k) {
    const Eigen::Vector2i c = r.path[k];
    ASSERT_TRUE(cs.inside(c.x(), c.y()));
    EXPECT_TRUE(cs.plannable[cs.index(c.x(), c.y())]) << c.transpose();
    if (k == 0) continue;
    const Eigen::Vector2i d = c - r.path[k - 1];
    ASSERT_EQ(d.cwiseAbs().maxCoeff(), 1);
    if (d.x() && d.y()) {
      EXPECT_TRUE(cs.plannable[cs.index(r.path[k - 1].x() + d.x(), r.path[k - 1].y())]) << "corner cut at " << c.transpose();
      EXPECT_TRUE(cs.plannable[cs.index(r.path[k - 1].x(), r.path[k - 1].y() + d.y())]) << "corner cut at " << c.transpose();
    }
    len += (d.x() && d.y()) ? std::sqrt(2.0) : 1.0;
  }
  EXPECT_NEAR(r.length_m, len * cs.resolution_m, 1e-9);
}

CSpace randomCSpace(std::mt19937& rng, int w, int h, double p_occ) {
  const Grid2D g = randomGrid(rng, w, h, p_occ, 0.05, 1, 1.0);
  CSpaceConfig cfg;
  cfg.robot_radius_m = 0.7;  // only the centre cell must be free of obstacles
  cfg.blind_radius_m = 3.0;
  cfg.clearance_cap_m = 3.0;
  return classifyCSpace(g, cfg);
}

}  // namespace

TEST(Wavefront, Nf1EqualsOctileDijkstraOnRandomGrids) {
  std::mt19937 rng(11);
  int reachable = 0, unreachable = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const CSpace cs = randomCSpace(rng, 25 + trial % 7, 20 + trial % 5, 0.15 + 0.01 * (trial % 10));
    std::uniform_int_distribution<int> ux(0, cs.width - 1), uy(0, cs.height - 1);
    Eigen::Vector2i goal(ux(rng), uy(rng));
    while (!cs.plannable[cs.index(goal.x(), goal.y())]) goal = Eigen::Vector2i(ux(rng), uy(rng));
    const NavigationFunction nf = computeNavigationFunction(cs, goal);
    const std::vector<double> ref = dijkstraFrom(cs.plannable, cs.width, cs.height, goal, [](int, int) { return 1.0; });
    for (int y = 0; y < cs.height; ++y)
      for (int x = 0; x < cs.width; ++x) {
        const double r = ref[cs.index(x, y)];
        ASSERT_EQ(nf.reached(x, y), std::isfinite(r)) << x << "," << y;
        if (!std::isfinite(r)) continue;
        // 1414/1000 for sqrt 2: at most 2.2e-4 relative.
        EXPECT_NEAR(nf.costToGoal_m(x, y), r, 2.2e-4 * r + 1e-12) << x << "," << y;
      }
    for (int k = 0; k < 5; ++k) {
      const Eigen::Vector2i start(ux(rng), uy(rng));
      const PlanResult p = descend(nf, start);
      const double r = ref[cs.index(start.x(), start.y())];
      ASSERT_EQ(p.reachable, std::isfinite(r));
      if (!p.reachable) {
        EXPECT_TRUE(p.path.empty());
        ++unreachable;
        continue;
      }
      ++reachable;
      expectValidPath(p, cs, start, goal);
      EXPECT_NEAR(p.length_m, r, 2.2e-4 * r + 1e-12);  // steepest descent follows a shortest path
      const PlanResult astar = shortestPathOctile(cs, start, goal);
      ASSERT_TRUE(astar.reachable);
      EXPECT_NEAR(astar.length_m, r, 1e-9);
      expectValidPath(astar, cs, start, goal);
    }
  }
  EXPECT_GT(reachable, 40);
  EXPECT_GT(unreachable, 5);
}

TEST(Wavefront, NoCornerCutting) {
  // Two free cells touching only diagonally, both side cells blocked: no path.
  const Grid2D g = drawGrid({
                                "####",
                                "#.##",
                                "##.#",
                                "####",
                            },
                            1.0);
  CSpaceConfig cfg;
  cfg.robot_radius_m = 0.5;
  cfg.blind_radius_m = 1.0;
  cfg.clearance_cap_m = 1.0;
  const CSpace cs = classifyCSpace(g, cfg);
  ASSERT_TRUE(cs.plannable[cs.index(1, 2)] && cs.plannable[cs.index(2, 1)]);
  EXPECT_FALSE(planWavefront(cs, {1, 2}, {2, 1}).reachable);
  EXPECT_FALSE(shortestPathOctile(cs, {1, 2}, {2, 1}).reachable);
  // One side cell open is still a corner cut: the path takes two straight steps (length 2).
  Grid2D g2 = g;
  g2.at(2, 2) = Cell::Empty;
  const CSpace cs2 = classifyCSpace(g2, cfg);
  const PlanResult p = planWavefront(cs2, {1, 2}, {2, 1});
  ASSERT_TRUE(p.reachable);
  EXPECT_NEAR(p.length_m, 2.0, 1e-12);
  ASSERT_EQ(p.path.size(), 3u);
  EXPECT_EQ(p.path[1], Eigen::Vector2i(2, 2));
  EXPECT_NEAR(shortestPathOctile(cs2, {1, 2}, {2, 1}).length_m, 2.0, 1e-12);
}

TEST(Wavefront, WeightsMatchWeightedDijkstraAndKeepClearOfWalls) {
  // Two rooms; a wall between them with a one-cell door near the straight line (column 7) and a
  // nine-cell door further right (columns 20..28).
  std::vector<std::string> rows;
  rows.push_back(std::string(30, '#'));
  for (int k = 0; k < 7; ++k) rows.push_back("#" + std::string(28, '.') + "#");
  for (int k = 0; k < 3; ++k) rows.push_back("#######.############.........#");
  for (int k = 0; k < 7; ++k) rows.push_back("#" + std::string(28, '.') + "#");
  rows.push_back(std::string(30, '#'));
  const Grid2D g = drawGrid(rows, 0.1);
  CSpaceConfig cfg;
  cfg.robot_radius_m = 0.05;
  cfg.blind_radius_m = 0.4;
  cfg.clearance_cap_m = 0.6;
  const CSpace cs = classifyCSpace(g, cfg);
  const Eigen::Vector2i start(5, 4), goal(5, 14);
  const PlanResult plain = planWavefront(cs, start, goal);
  ASSERT_TRUE(plain.reachable);
  EXPECT_NEAR(plain.cost, plain.length_m, 2.2e-4 * plain.length_m);
  WavefrontConfig wc;
  wc.clearance_weight = 20.0;
  wc.preferred_clearance_m = 0.3;
  wc.vision_weight = 0.5;
  const NavigationFunction nf = computeNavigationFunction(cs, goal, wc);
  const PlanResult weighted = descend(nf, start);
  ASSERT_TRUE(weighted.reachable);
  expectValidPath(weighted, cs, start, goal);
  // Plain NF1 squeezes through the narrow door; the clearance-weighted plan goes round.
  auto usesNarrowDoor = [](const PlanResult& r) {
    for (const auto& c : r.path)
      if (c.x() == 7 && c.y() >= 8 && c.y() <= 10) return true;
    return false;
  };
  EXPECT_TRUE(usesNarrowDoor(plain));
  EXPECT_FALSE(usesNarrowDoor(weighted));
  EXPECT_GT(weighted.length_m, plain.length_m + 2.0);
  // Potentials equal an independent weighted Dijkstra (each step cost is rounded to 1/1000 cell).
  const std::vector<double> ref = dijkstraFrom(cs.plannable, cs.width, cs.height, goal, [&](int x, int y) {
    const std::size_t i = cs.index(x, y);
    return 1.0 + wc.clearance_weight * std::max(0.0, 1.0 - cs.clearance_m[i] / wc.preferred_clearance_m) +
           (cs.classes[i] == ConfigClass::VisionSafe ? 0.0 : wc.vision_weight);
  });
  for (int y = 0; y < cs.height; ++y)
    for (int x = 0; x < cs.width; ++x) {
      const double r = ref[cs.index(x, y)];
      ASSERT_EQ(nf.reached(x, y), std::isfinite(r));
      if (std::isfinite(r)) {
        EXPECT_NEAR(nf.costToGoal_m(x, y) / cs.resolution_m, r, 1e-3 * r + 1e-9) << x << "," << y;
      }
    }
  const double r0 = ref[cs.index(start.x(), start.y())];
  EXPECT_NEAR(weighted.cost / cs.resolution_m, r0, 1e-3 * r0);
}

namespace {

/// Independent integer Dijkstra (binary heap) with each step cost rounded as documented in
/// Wavefront.hpp: round(1000 f) straight, round(1000 sqrt(2) f) diagonal, f the factor of the
/// cell entered; over the followable cells only when allow_unknown is false. Returns potentials
/// in units (-1: unreachable).
std::vector<long long> integerDijkstra(const CSpace& cs, Eigen::Vector2i goal, const WavefrontConfig& wc) {
  const int w = cs.width, h = cs.height;
  auto idx = [w](int x, int y) { return static_cast<std::size_t>(y) * w + x; };
  auto ok = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < w && y < h && cs.plannable[idx(x, y)] &&
           (wc.allow_unknown || !cs.overlaps_unknown[idx(x, y)]);
  };
  auto factor = [&](int x, int y) {
    const std::size_t i = idx(x, y);
    double f = 1.0;
    if (wc.clearance_weight > 0.0) f += wc.clearance_weight * std::max(0.0, 1.0 - cs.clearance_m[i] / wc.preferred_clearance_m);
    if (cs.classes[i] != ConfigClass::VisionSafe) f += wc.vision_weight;
    return f;
  };
  std::vector<long long> d(cs.classes.size(), -1);
  using Item = std::pair<long long, std::size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  if (!ok(goal.x(), goal.y())) return d;
  d[idx(goal.x(), goal.y())] = 0;
  open.push({0, idx(goal.x(), goal.y())});
  while (!open.empty()) {
    const auto [dist, b] = open.top();
    open.pop();
    if (dist != d[b]) continue;
    const int bx = static_cast<int>(b % w), by = static_cast<int>(b / w);
    const double f = factor(bx, by);
    const long long cs1 = std::llround(1000.0 * f), cs2 = std::llround(1000.0 * std::sqrt(2.0) * f);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (!dx && !dy) continue;
        const int ax = bx + dx, ay = by + dy;
        if (!ok(ax, ay) || (dx && dy && (!ok(ax, by) || !ok(bx, ay)))) continue;
        const long long nd = dist + ((dx && dy) ? cs2 : cs1);
        long long& da = d[idx(ax, ay)];
        if (da < 0 || nd < da) {
          da = nd;
          open.push({nd, idx(ax, ay)});
        }
      }
  }
  return d;
}

}  // namespace

TEST(Wavefront, WeightedPotentialsEqualIntegerDijkstraExactly) {
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> uw(0.0, 6.0);
  for (int trial = 0; trial < 16; ++trial) {
    const Grid2D g = randomGrid(rng, 30 + trial % 4, 24, 0.12, 0.03, 2, 0.1);
    CSpaceConfig cfg;
    cfg.robot_radius_m = 0.1;
    cfg.blind_radius_m = 0.5;
    cfg.clearance_cap_m = 0.5;
    const CSpace cs = classifyCSpace(g, cfg);
    WavefrontConfig wc;
    wc.clearance_weight = trial % 4 == 3 ? 0.0 : uw(rng);
    wc.preferred_clearance_m = 0.4;
    wc.vision_weight = trial % 4 == 2 ? 0.0 : uw(rng);
    if (trial == 0) wc.clearance_weight = wc.vision_weight = 0.0;  // the uniform two-queue path
    Eigen::Vector2i goal(trial % 7 + 3, 12);
    while (!cs.plannable[cs.index(goal.x(), goal.y())]) goal.x() += 1;
    const NavigationFunction nf = computeNavigationFunction(cs, goal, wc);
    const std::vector<long long> ref = integerDijkstra(cs, goal, wc);
    for (int y = 0; y < cs.height; ++y)
      for (int x = 0; x < cs.width; ++x) {
        const long long r = ref[cs.index(x, y)];
        if (r < 0) {
          ASSERT_FALSE(nf.reached(x, y)) << "trial " << trial;
        } else {
          ASSERT_EQ(static_cast<long long>(nf.potentialAt(x, y)), r) << "trial " << trial << " cell " << x << "," << y;
        }
      }
  }
}

// The optimised wavefronts (move masks, two FIFOs, Dinitz buckets) against the integer Dijkstra
// reference on office-like maps large enough for long wavefronts through doors and many wraps
// of the bucket ring, with and without the weights and with unknown space forbidden.
TEST(Wavefront, OptimisedNf1EqualsIntegerDijkstraOnOfficeMaps) {
  std::mt19937 rng(808);
  std::uniform_real_distribution<double> uw(0.0, 4.0);
  long long reached = 0;
  for (int trial = 0; trial < 6; ++trial) {
    const Grid2D g = rangenav::test::officeLikeGrid(rng, 120 + 8 * trial, 96, 16, 60, 0.05);
    CSpaceConfig cfg;
    cfg.robot_radius_m = 0.05 * (1.0 + trial % 2);
    cfg.blind_radius_m = 0.4;
    cfg.clearance_cap_m = 0.5;
    const CSpace cs = classifyCSpace(g, cfg);
    WavefrontConfig wc;
    if (trial % 3 != 0) {
      wc.clearance_weight = uw(rng);
      wc.preferred_clearance_m = 0.35;
      wc.vision_weight = trial % 3 == 2 ? uw(rng) : 0.0;
    }
    wc.allow_unknown = trial != 4;
    Eigen::Vector2i goal(-1, -1);
    for (int i = static_cast<int>(cs.plannable.size()) / 2; i < static_cast<int>(cs.plannable.size()); ++i)
      if (cs.plannable[static_cast<std::size_t>(i)] && (wc.allow_unknown || !cs.overlaps_unknown[static_cast<std::size_t>(i)])) {
        goal = Eigen::Vector2i(i % cs.width, i / cs.width);
        break;
      }
    ASSERT_GE(goal.x(), 0);
    const NavigationFunction nf = computeNavigationFunction(cs, goal, wc);
    const std::vector<long long> ref = integerDijkstra(cs, goal, wc);
    for (int y = 0; y < cs.height; ++y)
      for (int x = 0; x < cs.width; ++x) {
        const long long r = ref[cs.index(x, y)];
        if (r < 0) {
          ASSERT_FALSE(nf.reached(x, y)) << "trial " << trial << " cell " << x << "," << y;
        } else {
          ASSERT_EQ(static_cast<long long>(nf.potentialAt(x, y)), r) << "trial " << trial << " cell " << x << "," << y;
          ++reached;
        }
      }
  }
  EXPECT_GT(reached, 20000);
}

TEST(Wavefront, ReusedNavigationFunctionEqualsAFreshOne) {
  std::mt19937 rng(5);
  const CSpace cs = randomCSpace(rng, 40, 30, 0.15);
  NavigationFunction reused;
  WavefrontConfig weighted;
  weighted.vision_weight = 2.0;
  const WavefrontConfig plain;
  const Eigen::Vector2i goals[] = {{3, 3}, {30, 20}, {12, 25}, {20, 5}};
  for (int k = 0; k < 8; ++k) {
    Eigen::Vector2i goal = goals[k % 4];
    if (k == 5) {  // a blocked goal reaches nothing, whatever the buffer held before
      for (int i = 0; i < 40 * 30; ++i)
        if (!cs.plannable[static_cast<std::size_t>(i)]) goal = Eigen::Vector2i(i % 40, i / 40);
    }
    const WavefrontConfig& wc = k % 2 ? weighted : plain;
    computeNavigationFunction(cs, goal, wc, reused);
    const NavigationFunction fresh = computeNavigationFunction(cs, goal, wc);
    ASSERT_TRUE(reused.potential == fresh.potential) << k;
    ASSERT_TRUE(reused.step_cost == fresh.step_cost) << k;
  }
}

TEST(Wavefront, UnknownAllowedForPlanningOnly) {
  const Grid2D g = drawGrid({
                                "##########",
                                "#........#",
                                "#????????#",
                                "#........#",
                                "##########",
                            },
                            1.0);
  CSpaceConfig cfg;
  cfg.robot_radius_m = 0.5;
  cfg.blind_radius_m = 1.0;
  cfg.clearance_cap_m = 1.0;
  const CSpace cs = classifyCSpace(g, cfg);
  EXPECT_TRUE(planWavefront(cs, {1, 1}, {1, 3}).reachable);
  WavefrontConfig known_only;
  known_only.allow_unknown = false;
  EXPECT_FALSE(planWavefront(cs, {1, 1}, {1, 3}, known_only).reachable);
  EXPECT_FALSE(shortestPathOctile(cs, {1, 1}, {1, 3}, false).reachable);
}

TEST(Wavefront, BadArgumentsAreRejected) {
  const CSpace cs = classifyCSpace(Grid2D(6, 6, 0.1, Cell::Empty), CSpaceConfig{0.05, 0.2, 0.3});
  EXPECT_THROW(computeNavigationFunction(cs, {6, 0}), InputError);
  EXPECT_THROW(planWavefront(cs, {-1, 0}, {1, 1}), InputError);
  WavefrontConfig wc;
  wc.clearance_weight = -1.0;
  EXPECT_THROW(computeNavigationFunction(cs, {1, 1}, wc), ConfigError);
  wc.clearance_weight = 1.0;
  wc.preferred_clearance_m = 0.5;  // above the 0.3 m clearance cap
  EXPECT_THROW(computeNavigationFunction(cs, {1, 1}, wc), ConfigError);
  EXPECT_THROW(shortestPathOctile(std::vector<std::uint8_t>(3, 1), 2, 2, 1.0, {0, 0}, {1, 1}), InputError);
  // An occupied goal reaches nothing.
  Grid2D g(6, 6, 0.1, Cell::Empty);
  g.at(3, 3) = Cell::Occupied;
  const CSpace cs2 = classifyCSpace(g, CSpaceConfig{0.05, 0.2, 0.3});
  EXPECT_FALSE(planWavefront(cs2, {0, 0}, {3, 3}).reachable);
}

// Potentials are 32-bit: a weighted wavefront whose potentials would not fit throws instead of
// silently leaving the far cells unreached; one that just fits reaches every cell.
TEST(Wavefront, WeightedPotentialBeyond32BitsThrows) {
  WavefrontConfig wc;
  wc.vision_weight = 99.0;  // the corridors are unknown, so not vision safe: 100000 units a step
  // A serpentine: 1-cell corridors on even rows, walls on odd rows with the gap at alternate ends;
  // the path is about width x corridors steps.
  auto serpentine = [](int corridors) {
    const int w = 1000, h = 2 * corridors - 1;
    Grid2D g(w, h, 0.1, Cell::Unknown);
    for (int r = 1; r < h; r += 2)
      for (int c = 0; c < w; ++c)
        if (c != ((r / 2) % 2 == 0 ? w - 1 : 0)) g.at(c, r) = Cell::Occupied;
    return classifyCSpace(g, CSpaceConfig{0.05, 0.2, 0.3});
  };
  const CSpace fits = serpentine(40);  // about 40 000 steps: 4.0e9 units
  const NavigationFunction nf = computeNavigationFunction(fits, {0, 0}, wc);
  std::size_t plannable = 0, reached = 0;
  for (int r = 0; r < fits.height; ++r)
    for (int c = 0; c < fits.width; ++c) {
      plannable += fits.plannable[fits.index(c, r)] != 0;
      reached += nf.reached(c, r);
    }
  EXPECT_EQ(reached, plannable);
  EXPECT_GT(nf.potentialAt(fits.width - 1, fits.height - 1), 3'900'000'000u);
  const CSpace too_long = serpentine(45);  // about 45 000 steps: 4.5e9 > 2^32
  try {
    computeNavigationFunction(too_long, {0, 0}, wc);
    ADD_FAILURE() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("32 bits"), std::string::npos) << e.what();
  }
}
