#include <gtest/gtest.h>

#include <cmath>

#include "core/Error.hpp"
#include "planning/Execution.hpp"
#include "planning/Wavefront.hpp"
#include "tests/planning/TestGrids.hpp"

using namespace rangenav;
using rangenav::test::bruteVisible;
using rangenav::test::drawGrid;

namespace {

/// The corner of Figs. 4-6, 1 m cells: a one-configuration-wide corridor (centre column 4,
/// walls at columns 2 and 6) runs north and turns east at rows 9..11; the east leg beyond
/// column 6 is unknown, as is everything behind the walls. Row 15 is the first line.
Grid2D cornerMap() {
  std::vector<std::string> rows = {
      "????????????????",  // 15
      "????????????????",  // 14
      "????????????????",  // 13
      "??##############",  // 12
      "??#....?????????",  // 11
      "??#....?????????",  // 10
      "??#....?????????",  // 9
      "??#...##########",  // 8: (6,8) is the inner corner
  };
  for (int r = 7; r >= 0; --r) rows.push_back("??#...#?????????");
  return drawGrid(rows, 1.0);
}

CSpaceConfig cornerConfig() {
  CSpaceConfig c;
  c.robot_radius_m = 1.5;  // the disc covers the 3 x 3 block around its centre
  c.blind_radius_m = 5.0;
  c.clearance_cap_m = 3.0;
  return c;
}

/// The planned path: north along column 4 from row 1 to row 10, then east along row 10.
std::vector<Eigen::Vector2i> cornerPath() {
  std::vector<Eigen::Vector2i> p;
  for (int r = 1; r <= 10; ++r) p.emplace_back(4, r);
  for (int c = 5; c <= 15; ++c) p.emplace_back(c, 10);
  return p;
}

}  // namespace

TEST(Execution, CornerScenarioPointsAAndB) {
  const Grid2D g = cornerMap();
  const CSpace cs = classifyCSpace(g, cornerConfig());
  const auto path = cornerPath();
  // The path is plannable all the way (unknown overlap is allowed for planning) ...
  for (std::size_t i = 0; i < 12; ++i) EXPECT_TRUE(cs.plannable[cs.index(path[i].x(), path[i].y())]) << i;
  // ... and the planner finds it through the unknown east leg.
  EXPECT_TRUE(planWavefront(cs, {4, 1}, {15, 10}).reachable);

  // (a): (6,10), index 11, is the first configuration whose disc reaches the unknown (7, 9..11).
  const ExecutionStep step = executionStep(path, cs);
  EXPECT_EQ(step.first_unknown_overlap, 11);
  EXPECT_EQ(path[11], Eigen::Vector2i(6, 10));
  // Indices 7..10 see the frontier cells (7, 9..11) within R_blind = 5 m: physical safe only.
  for (int i = 7; i <= 10; ++i) EXPECT_EQ(cs.at(path[i].x(), path[i].y()), ConfigClass::PhysicalSafe) << i;
  // (b): (4,7), index 6, is vision safe although (7,9) and (7,10) are within 5 m: the inner
  // corner (6,8) hides them (and (7,11) lies behind (7,10)). That is where the robot may go.
  EXPECT_EQ(step.move_to, 6);
  EXPECT_EQ(path[6], Eigen::Vector2i(4, 7));
  EXPECT_FALSE(directlyVisible(g, {4, 7}, {7, 9}));
  EXPECT_FALSE(directlyVisible(g, {4, 7}, {7, 10}));
  EXPECT_TRUE(directlyVisible(g, {4, 8}, {7, 10}));
  EXPECT_EQ(farthestVisionSafeBefore(path, cs, 11), 6);
  EXPECT_EQ(farthestVisionSafeBefore(path, cs, 6), 5);
  EXPECT_EQ(farthestVisionSafeBefore(path, cs, 0), -1);

  // A path that stays in the known corridor is legal to its end.
  const std::vector<Eigen::Vector2i> short_path(path.begin(), path.begin() + 5);
  const ExecutionStep s2 = executionStep(short_path, cs);
  EXPECT_EQ(s2.first_unknown_overlap, -1);
  EXPECT_EQ(s2.move_to, 4);
  // A path that starts in the unknown can move nowhere.
  const ExecutionStep s3 = executionStep({{8, 10}, {9, 10}}, cs);
  EXPECT_EQ(s3.first_unknown_overlap, 0);
  EXPECT_EQ(s3.move_to, -1);
  EXPECT_THROW(firstUnknownOverlap({{40, 0}}, cs), InputError);
}

namespace {

/// Independent chooser: every cell, the same criteria written out directly.
TemporaryGoal bruteTemporaryGoal(const Grid2D& g, const CSpace& cs, const TemporaryGoalQuery& q) {
  TemporaryGoal best;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const auto& u : q.unknown) centroid += u.cast<double>();
  centroid /= static_cast<double>(q.unknown.size());
  const double blind = cs.config.blind_radius_m / cs.resolution_m, range = q.max_range_m / cs.resolution_m;
  double best_d = 0.0;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      if (cs.at(x, y) != ConfigClass::VisionSafe) continue;
      if (std::find(q.path.begin(), q.path.end(), Eigen::Vector2i(x, y)) != q.path.end()) continue;
      int seen = 0;
      for (const auto& u : q.unknown) {
        const double d = std::hypot(u.x() - x, u.y() - y);
        if (d > blind && d <= range && bruteVisible(g, {x, y}, u)) ++seen;
      }
      if (!seen) continue;
      const Eigen::Vector2d a = q.robot.cast<double>() - centroid, b = Eigen::Vector2d(x, y) - centroid;
      const double angle = std::atan2(std::abs(a.x() * b.y() - a.y() * b.x()), a.dot(b));
      const double d = (Eigen::Vector2d(x, y) - q.robot.cast<double>()).norm();
      if (!best.found || angle > best.angle_rad + 1e-9 || (std::abs(angle - best.angle_rad) <= 1e-9 && d < best_d - 1e-12)) {
        best.found = true;
        best.cell = {x, y};
        best.angle_rad = angle;
        best.visible_unknown = seen;
        best_d = d;
      }
    }
  return best;
}

}  // namespace

TEST(Execution, TemporaryGoalHasTheWidestTriangulation) {
  // Fig. 7 in a room: the robot at (10,4) is 3 m from an unknown cell (10,7), inside R_blind, so
  // it cannot image it; the goal must be a vision-safe cell off the path from which (10,7) is
  // seen between R_blind and the maximum range, with the widest angle at (10,7).
  std::vector<std::string> rows(15, "#" + std::string(19, '.') + "#");
  rows.front() = rows.back() = std::string(21, '#');
  Grid2D g = drawGrid(rows, 1.0);
  g.at(10, 7) = Cell::Unknown;
  CSpaceConfig cfg;
  cfg.robot_radius_m = 0.9;
  cfg.blind_radius_m = 3.0;
  cfg.clearance_cap_m = 2.0;
  const CSpace cs = classifyCSpace(g, cfg);
  TemporaryGoalQuery q;
  q.robot = {10, 4};
  q.unknown = {{10, 7}};
  q.max_range_m = 8.0;
  for (int r = 1; r <= 4; ++r) q.path.emplace_back(10, r);
  // Straight across the unknown from the robot: (10,11) is the nearest cell at angle pi that is
  // beyond R_blind (4 m from the unknown).
  TemporaryGoal t = chooseTemporaryGoal(g, cs, q);
  ASSERT_TRUE(t.found);
  EXPECT_EQ(t.cell, Eigen::Vector2i(10, 11));
  EXPECT_NEAR(t.angle_rad, M_PI, 1e-9);
  EXPECT_EQ(t.visible_unknown, 1);
  // The path continues north through column 10: those cells are excluded; the widest remaining
  // angle is at (9,13) or (11,13) (symmetric; the lower column wins the tie).
  for (int r = 5; r <= 13; ++r) q.path.emplace_back(10, r);
  t = chooseTemporaryGoal(g, cs, q);
  ASSERT_TRUE(t.found);
  EXPECT_EQ(t.cell, Eigen::Vector2i(9, 13));
  EXPECT_NEAR(t.angle_rad, M_PI - std::atan2(1.0, 6.0), 1e-9);
  const TemporaryGoal b = bruteTemporaryGoal(g, cs, q);
  EXPECT_EQ(b.cell, t.cell);
  EXPECT_NEAR(b.angle_rad, t.angle_rad, 1e-9);
  // A 6 m range drops (9,13) (6.08 m away): (9,12) at 5.10 m.
  q.max_range_m = 6.0;
  t = chooseTemporaryGoal(g, cs, q);
  ASSERT_TRUE(t.found);
  EXPECT_EQ(t.cell, Eigen::Vector2i(9, 12));
  EXPECT_EQ(bruteTemporaryGoal(g, cs, q).cell, t.cell);
  // A wall hiding the unknown from the north side moves the goal elsewhere; check with the brute force.
  for (int c = 5; c <= 15; ++c) g.at(c, 9) = Cell::Occupied;
  const CSpace cs2 = classifyCSpace(g, cfg);
  q.max_range_m = 8.0;
  t = chooseTemporaryGoal(g, cs2, q);
  const TemporaryGoal b2 = bruteTemporaryGoal(g, cs2, q);
  ASSERT_TRUE(t.found);
  // South of the wall the angle at (10,7) is atan2(|dx|, -dy); the widest beyond R_blind is
  // (7,8) (dx = -3, dy = 1, 3.16 m from the unknown), tied with (13,8).
  EXPECT_EQ(t.cell, Eigen::Vector2i(7, 8));
  EXPECT_NEAR(t.angle_rad, M_PI - std::atan(3.0), 1e-9);
  EXPECT_EQ(t.cell, b2.cell);
  EXPECT_NEAR(t.angle_rad, b2.angle_rad, 1e-9);
  // A whole unknown region (a 5 x 3 block around (10,7)): only its border can be seen; the
  // chooser agrees with the brute force that tests every cell of the region.
  Grid2D g3 = drawGrid(rows, 1.0);
  q.unknown.clear();
  for (int y = 6; y <= 8; ++y)
    for (int x = 8; x <= 12; ++x) {
      g3.at(x, y) = Cell::Unknown;
      q.unknown.emplace_back(x, y);
    }
  const CSpace cs3 = classifyCSpace(g3, cfg);
  q.robot = {10, 2};
  q.path.clear();
  const TemporaryGoal t3 = chooseTemporaryGoal(g3, cs3, q), b3 = bruteTemporaryGoal(g3, cs3, q);
  ASSERT_TRUE(t3.found);
  EXPECT_EQ(t3.cell, b3.cell);
  EXPECT_EQ(t3.visible_unknown, b3.visible_unknown);
  EXPECT_NEAR(t3.angle_rad, b3.angle_rad, 1e-9);
  EXPECT_GT(t3.cell.y(), 8);  // across the region from the robot
  // Nothing to image: not found.
  q.unknown.clear();
  EXPECT_FALSE(chooseTemporaryGoal(g3, cs3, q).found);
}

TEST(Execution, TemporaryGoalOnTheCornerScenario) {
  // Stuck at (b) = (4,7): the unknown that made (a) illegal is (7, 9..11). In this corridor no
  // vision-safe configuration off the path sees it from beyond R_blind: nothing is found, which
  // is the situation where the paper builds the full safe map of a larger area.
  const Grid2D g = cornerMap();
  const CSpace cs = classifyCSpace(g, cornerConfig());
  TemporaryGoalQuery q;
  q.robot = {4, 7};
  q.unknown = {{7, 9}, {7, 10}, {7, 11}};
  q.path = cornerPath();
  q.max_range_m = 10.0;
  EXPECT_FALSE(chooseTemporaryGoal(g, cs, q).found);
  EXPECT_FALSE(bruteTemporaryGoal(g, cs, q).found);
}
