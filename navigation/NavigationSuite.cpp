#include "navigation/NavigationSuite.hpp"

#include <cmath>
#include <cstdio>

#include "core/Error.hpp"

namespace rangenav {

Scenario scenarioFromWorld(const World& world, const std::string& where) {
  if (!world.start_m || !world.goal_m)
    throw ConfigError(where + ": a suite world needs start_m and goal_m (a world YAML wrapper)");
  Scenario s;
  s.name = world.name;
  s.world = world;
  s.start_m = *world.start_m;
  s.goal_m = *world.goal_m;
  const Eigen::Vector2d d = s.goal_m - s.start_m;
  s.start_yaw_rad = world.start_yaw_rad ? *world.start_yaw_rad : std::atan2(d.y(), d.x());
  return s;
}

std::vector<Scenario> randomScenarios(int count, std::uint64_t seed, const RandomWorldConfig& cfg, const WorldOptions& opts) {
  if (count < 0) throw InputError("suite: the number of random worlds must not be negative");
  std::vector<Scenario> out;
  for (int i = 0; i < count; ++i) {
    const World w = randomWorld(seed + static_cast<std::uint64_t>(i), cfg, opts);
    out.push_back(scenarioFromWorld(w, w.name));
  }
  return out;
}

std::vector<PlannerSummary> summarize(const std::vector<SuiteRun>& runs, const std::vector<PlannerKind>& planners) {
  std::vector<PlannerSummary> out;
  for (PlannerKind p : planners) {
    PlannerSummary s;
    s.planner = p;
    double rel = 0.0, images = 0.0;
    for (const auto& r : runs) {
      if (r.planner != p) continue;
      const NavigationResult& n = r.result;
      ++s.runs;
      s.reachable += n.goal_reachable ? 1 : 0;
      if (n.goal_reachable && n.reached) {
        ++s.reached;
        if (n.optimal_length_m > 0.0) rel += n.path_length_m / n.optimal_length_m;
      }
      s.collisions += n.collisions;
      s.blind_moves += n.blind_moves;
      s.runs_with_collisions += n.collisions > 0 ? 1 : 0;
      s.runs_with_blind_moves += n.blind_moves > 0 ? 1 : 0;
      images += n.images;
      s.temporary_goals += n.temporary_goals;
      s.compute_s += n.compute_s;
    }
    s.success_rate = s.reachable > 0 ? static_cast<double>(s.reached) / s.reachable : 0.0;
    s.mean_relative_length = s.reached > 0 ? rel / s.reached : 0.0;
    s.mean_images = s.runs > 0 ? images / s.runs : 0.0;
    out.push_back(s);
  }
  return out;
}

SuiteResult runSuite(const std::vector<Scenario>& scenarios, const RobotConfig& robot,
                     const std::vector<PlannerKind>& planners, const NavigationConfig& base,
                     const ProgressCallback& progress) {
  SuiteResult out;
  const std::size_t total = scenarios.size() * planners.size();
  for (const auto& sc : scenarios)
    for (PlannerKind p : planners) {
      NavigationConfig cfg = base;
      cfg.planner = p;
      cfg.record_events = false;
      SuiteRun run;
      run.scenario = sc.name;
      run.planner = p;
      run.result = navigate(sc.world, robot, sc.start_m, sc.start_yaw_rad, sc.goal_m, cfg);
      run.result.map = Grid2D();
      run.result.cspace = CSpace();
      out.runs.push_back(std::move(run));
      report(progress, {"navigate-suite", out.runs.size(), total, sc.name + " / " + toString(p)});
    }
  out.summary = summarize(out.runs, planners);
  return out;
}

namespace {
std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}
}  // namespace

std::string suiteMarkdown(const SuiteResult& r) {
  std::string s;
  s += "| planner | runs | success (reached / reachable) | collisions (runs) | blind moves (runs) | path / optimal | images per run | temporary goals | compute [s] |\n";
  s += "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& p : r.summary) {
    s += std::string("| ") + toString(p.planner) + " | " + std::to_string(p.runs) + " | " +
         fmt("%.1f %%", 100.0 * p.success_rate) + " (" + std::to_string(p.reached) + " / " + std::to_string(p.reachable) +
         ") | " + std::to_string(p.collisions) + " (" + std::to_string(p.runs_with_collisions) + ") | " +
         std::to_string(p.blind_moves) + " (" + std::to_string(p.runs_with_blind_moves) + ") | " +
         fmt("%.3f", p.mean_relative_length) + " | " + fmt("%.1f", p.mean_images) + " | " +
         std::to_string(p.temporary_goals) + " | " + fmt("%.1f", p.compute_s) + " |\n";
  }
  s += "\n| scenario | planner | reached | stop | collisions | blind moves | path [m] | optimal [m] | images | replans | temporary goals |\n";
  s += "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& run : r.runs) {
    if (run.scenario.rfind("random-", 0) == 0) continue;
    const NavigationResult& n = run.result;
    s += "| " + run.scenario + " | " + toString(run.planner) + " | " + (n.reached ? "yes" : "no") + " | " + n.stop_reason +
         " | " + std::to_string(n.collisions) + " | " + std::to_string(n.blind_moves) + " | " + fmt("%.2f", n.path_length_m) +
         " | " + fmt("%.2f", n.optimal_length_m) + " | " + std::to_string(n.images) + " | " + std::to_string(n.replans) +
         " | " + std::to_string(n.temporary_goals) + " |\n";
  }
  return s;
}

}  // namespace rangenav
