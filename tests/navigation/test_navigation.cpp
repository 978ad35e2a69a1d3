// The closed loop: execution policy step by step on the corner, the named worlds, random worlds.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/Error.hpp"
#include "navigation/Navigation.hpp"
#include "navigation/NavigationSuite.hpp"
#include "planning/Execution.hpp"

using namespace rangenav;

namespace {

std::string srcPath(const std::string& rel) { return std::string(RANGENAV_SOURCE_DIR) + "/" + rel; }

RobotConfig hermies() { return loadRobotFile(srcPath("configs/robots/hermies.yaml")); }

WorldOptions optionsFor(const RobotConfig& r) {
  WorldOptions o;
  o.band_z_min_m = r.band_z_min_m;
  o.band_z_max_m = r.height_m;
  return o;
}

Scenario named(const std::string& name, const RobotConfig& r) {
  const std::string path = srcPath("configs/worlds/" + name + ".yaml");
  return scenarioFromWorld(loadWorld(path, optionsFor(r)), path);
}

NavigationResult run(const Scenario& s, const RobotConfig& r, PlannerKind p, bool events = false) {
  NavigationConfig c;
  c.planner = p;
  c.record_events = events;
  return navigate(s.world, r, s.start_m, s.start_yaw_rad, s.goal_m, c);
}

/// Independent check of a trajectory against the truth: every step is one 8-connected move and
/// no visited configuration's disc (open, radius rho) contains the centre of a true obstacle cell.
int trueCollisions(const World& w, const std::vector<Eigen::Vector2i>& traj, double rho) {
  int bad = 0;
  const double rc = rho / w.truth.resolution_m;
  const int m = static_cast<int>(std::ceil(rc));
  for (std::size_t i = 0; i < traj.size(); ++i) {
    if (i > 0) {
      const Eigen::Vector2i d = traj[i] - traj[i - 1];
      EXPECT_LE(d.cwiseAbs().maxCoeff(), 1) << "step " << i;
    }
    for (int dr = -m; dr <= m; ++dr)
      for (int dc = -m; dc <= m; ++dc) {
        const int c = traj[i].x() + dc, r = traj[i].y() + dr;
        if (dc * dc + dr * dr < rc * rc - 1e-9 && w.truth.inside(c, r) && w.truth.at(c, r) == Cell::Occupied) {
          ++bad;
          dr = dc = m + 1;
        }
      }
  }
  return bad;
}

}  // namespace

// Figs. 6-8 on the corner world, event by event: the first move ends at (b), the farthest
// vision-safe configuration before (a), the first configuration overlapping unknown; near the
// corner the unknown of the east leg lies in the blind zone, the robot is stuck and takes an
// off-path temporary goal (Fig. 7), images the corner from there and reaches the goal (Fig. 8).
TEST(Navigation, CornerExecutionPolicyStepByStep) {
  const RobotConfig robot = hermies();
  const Scenario s = named("corner", robot);
  const NavigationResult r = run(s, robot, PlannerKind::SensorAware, true);
  ASSERT_TRUE(r.reached) << r.stop_reason;
  EXPECT_EQ(r.collisions, 0);
  EXPECT_EQ(r.blind_moves, 0);
  EXPECT_EQ(trueCollisions(s.world, r.trajectory, robot.radius_m), 0);
  ASSERT_FALSE(r.events.empty());
  EXPECT_EQ(r.events.front().kind, NavigationEvent::Image);  // the first look, from the start

  const Grid2D& g = s.world.truth;
  int moves_with_a = 0;
  bool stuck_near_corner = false, temp_goal_off_path = false;
  std::vector<Eigen::Vector2i> stuck_path;
  for (std::size_t i = 0; i < r.events.size(); ++i) {
    const NavigationEvent& e = r.events[i];
    if (e.kind == NavigationEvent::Move && e.a >= 0) {
      ++moves_with_a;
      // (b) comes before (a) on the path, and the move stops at (b).
      EXPECT_LT(e.b, e.a);
      EXPECT_EQ(e.cell, e.path[static_cast<std::size_t>(e.b)]);
      // While the robot drives up the vertical leg, (a) lies ahead of it in the same leg or at
      // the corner, never in the east leg it has not seen.
      const Eigen::Vector2d pa = g.cellCentre(e.path[static_cast<std::size_t>(e.a)].x(), e.path[static_cast<std::size_t>(e.a)].y());
      const Eigen::Vector2d pb = g.cellCentre(e.cell.x(), e.cell.y());
      if (pb.y() < 4.0) {
        EXPECT_LT(pa.x(), 2.6) << "(a) beyond the corner at event " << i;
        EXPECT_LT(pb.y(), pa.y());
      }
    }
    if (e.kind == NavigationEvent::Stuck) {
      const Eigen::Vector2d p = g.cellCentre(e.cell.x(), e.cell.y());
      // Stuck next to the inner corner (2.0, 4.4): the east leg's unknown is within R_blind.
      if ((p - Eigen::Vector2d(2.0, 4.4)).norm() < r.blind_radius_m + 0.3) {
        stuck_near_corner = true;
        stuck_path = e.path;
      }
    }
    if (e.kind == NavigationEvent::TemporaryGoal && stuck_near_corner) {
      bool on = false;
      for (const auto& c : stuck_path) on = on || c == e.cell;
      temp_goal_off_path = !on;
    }
  }
  EXPECT_GE(moves_with_a, 2);
  EXPECT_TRUE(stuck_near_corner);
  EXPECT_TRUE(temp_goal_off_path);
  EXPECT_GE(r.temporary_goals, 1);
  // The robot went round the corner: its trajectory ends in the east leg.
  EXPECT_GT(g.cellCentre(r.trajectory.back().x(), r.trajectory.back().y()).x(), 5.0);
  EXPECT_GE(r.path_length_m, r.optimal_length_m - 1e-9);
}

TEST(Navigation, SensorAwareReachesTheNamedWorldsSafely) {
  const RobotConfig robot = hermies();
  for (const char* name : {"corner", "narrow-corridor", "blind-zone-room"}) {
    const Scenario s = named(name, robot);
    const NavigationResult r = run(s, robot, PlannerKind::SensorAware);
    EXPECT_TRUE(r.goal_reachable) << name;
    EXPECT_TRUE(r.reached) << name << ": " << r.stop_reason;
    EXPECT_EQ(r.collisions, 0) << name;
    EXPECT_EQ(r.blind_moves, 0) << name;
    EXPECT_EQ(trueCollisions(s.world, r.trajectory, robot.radius_m), 0) << name;
    EXPECT_EQ(r.trajectory.back(), r.goal) << name;
    EXPECT_GE(r.path_length_m, r.optimal_length_m - 1e-9) << name;
    EXPECT_GT(r.images, 1) << name;
  }
}

TEST(Navigation, OptimisticDrivesBlindInTheBlindZoneRoom) {
  const RobotConfig robot = hermies();
  const Scenario s = named("blind-zone-room", robot);
  const NavigationResult r = run(s, robot, PlannerKind::Optimistic);
  EXPECT_GT(r.blind_moves + r.collisions, 0);
  // Collisions are counted where the disc would have overlapped a true obstacle; the robot never
  // stands in one.
  EXPECT_EQ(trueCollisions(s.world, r.trajectory, robot.radius_m), 0);
}

TEST(Navigation, ConservativeCannotEnterTheNarrowCorridor) {
  // Inside a corridor narrower than 2 R_blind the unknown behind its walls is always nearer than
  // R_blind: the conservative rule forbids it, although the goal is reachable.
  const RobotConfig robot = hermies();
  const Scenario s = named("narrow-corridor", robot);
  const NavigationResult r = run(s, robot, PlannerKind::Conservative);
  EXPECT_TRUE(r.goal_reachable);
  EXPECT_FALSE(r.reached);
  EXPECT_EQ(r.blind_moves, 0);
  EXPECT_EQ(r.collisions, 0);
  for (const auto& c : r.trajectory) EXPECT_LT(s.world.truth.cellCentre(c.x(), c.y()).x(), 3.5);
}

TEST(Navigation, RandomWorldsSensorAwareIsSafe) {
  const RobotConfig robot = hermies();
  RandomWorldConfig rc;
  rc.robot_radius_m = robot.radius_m;
  const std::vector<Scenario> sc = randomScenarios(3, 101, rc, optionsFor(robot));
  const SuiteResult res = runSuite(sc, robot, {PlannerKind::SensorAware, PlannerKind::Optimistic});
  ASSERT_EQ(res.runs.size(), 6u);
  ASSERT_EQ(res.summary.size(), 2u);
  const PlannerSummary& sa = res.summary[0];
  EXPECT_EQ(sa.runs, 3);
  EXPECT_EQ(sa.reachable, 3);
  EXPECT_EQ(sa.reached, 3);
  EXPECT_EQ(sa.collisions, 0);
  EXPECT_EQ(sa.blind_moves, 0);
  EXPECT_GE(sa.mean_relative_length, 1.0 - 1e-9);
  // The summary is the runs added up.
  int blind = 0;
  for (const auto& run : res.runs)
    if (run.planner == PlannerKind::Optimistic) blind += run.result.blind_moves;
  EXPECT_EQ(res.summary[1].blind_moves, blind);
  const std::string md = suiteMarkdown(res);
  EXPECT_NE(md.find("| sensor-aware | 3 | 100.0 % (3 / 3) | 0 (0) | 0 (0) |"), std::string::npos) << md;
}

TEST(Navigation, BadStartAndGoal) {
  const RobotConfig robot = hermies();
  const Scenario s = named("corner", robot);
  NavigationConfig c;
  // Inside the inner wall, outside the world, and too near a wall for the disc.
  EXPECT_THROW(navigate(s.world, robot, {2.1, 2.0}, 0.0, s.goal_m, c), InputError);
  EXPECT_THROW(navigate(s.world, robot, s.start_m, 0.0, {30.0, 1.0}, c), InputError);
  EXPECT_THROW(navigate(s.world, robot, {0.2, 1.0}, 0.0, s.goal_m, c), InputError);
  try {
    navigate(s.world, robot, {2.1, 2.0}, 0.0, s.goal_m, c);
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("start"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("obstacle"), std::string::npos) << e.what();
  }
  EXPECT_THROW(plannerFromString("greedy", "--planner"), InputError);
}
