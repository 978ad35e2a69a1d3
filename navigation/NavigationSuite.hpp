#pragma once
/// \file NavigationSuite.hpp
/// The scenario suite of issue 5 part 6: named worlds (configs/worlds/*.yaml with start and goal)
/// plus seeded random worlds, every planner on every scenario, one summary table.
#include <cstdint>
#include <string>
#include <vector>

#include "core/Progress.hpp"
#include "navigation/Navigation.hpp"

namespace rangenav {

struct Scenario {
  std::string name;
  World world;
  Eigen::Vector2d start_m = Eigen::Vector2d::Zero();  ///< [m]
  Eigen::Vector2d goal_m = Eigen::Vector2d::Zero();   ///< [m]
  double start_yaw_rad = 0.0;                         ///< [rad]
};

/// A scenario from a loaded world with its own start and goal (ConfigError naming the world when
/// it has none); the heading defaults to facing the goal.
Scenario scenarioFromWorld(const World& world, const std::string& where);
/// `count` random scenarios with seeds seed, seed+1, ...
std::vector<Scenario> randomScenarios(int count, std::uint64_t seed, const RandomWorldConfig& cfg, const WorldOptions& opts);

struct SuiteRun {
  std::string scenario;
  PlannerKind planner = PlannerKind::SensorAware;
  NavigationResult result;  ///< map and cspace dropped (kept small)
};

/// Per planner, over all scenarios.
struct PlannerSummary {
  PlannerKind planner = PlannerKind::SensorAware;
  int runs = 0;
  int reachable = 0;            ///< runs whose goal is reachable with full knowledge
  int reached = 0;              ///< reachable runs that reached the goal
  double success_rate = 0.0;    ///< reached / reachable
  int collisions = 0;           ///< summed
  int blind_moves = 0;          ///< summed
  int runs_with_collisions = 0;
  int runs_with_blind_moves = 0;
  double mean_relative_length = 0.0;  ///< mean path_length / optimal over reached runs (0 if none)
  double mean_images = 0.0;     ///< per run
  int temporary_goals = 0;      ///< summed
  double compute_s = 0.0;       ///< summed
};

struct SuiteResult {
  std::vector<SuiteRun> runs;
  std::vector<PlannerSummary> summary;
};

/// Runs every planner on every scenario (serially; deterministic).
/// `progress` is called after every run (done/total runs, "scenario / planner").
SuiteResult runSuite(const std::vector<Scenario>& scenarios, const RobotConfig& robot,
                     const std::vector<PlannerKind>& planners, const NavigationConfig& base = {},
                     const ProgressCallback& progress = {});
/// Summaries of a list of runs.
std::vector<PlannerSummary> summarize(const std::vector<SuiteRun>& runs, const std::vector<PlannerKind>& planners);
/// The summary table (and one line per named, i.e. non-random, scenario) as markdown.
std::string suiteMarkdown(const SuiteResult& r);

}  // namespace rangenav
