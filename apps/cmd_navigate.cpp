// navigate and navigate-suite: closed-loop navigation with the simulated range camera
// (issue 5 parts 5 and 6; docs/navigation.md).
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "apps/Commands.hpp"
#include "apps/Console.hpp"
#include "core/DataDir.hpp"
#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Format.hpp"
#include "core/Geometry.hpp"
#include "core/Paths.hpp"
#include "core/Json.hpp"
#include "mapping/MapIO.hpp"
#include "navigation/Navigation.hpp"
#include "navigation/NavigationSuite.hpp"
#include "viz/Render.hpp"

namespace rangenav::cli {

namespace {

/// "A,B" -> two numbers; InputError naming the option otherwise.
Eigen::Vector2d parsePair(const std::string& text, const std::string& option) {
  const auto comma = text.find(',');
  try {
    if (comma == std::string::npos) throw std::invalid_argument(text);
    std::size_t u1 = 0, u2 = 0;
    const std::string a = text.substr(0, comma), b = text.substr(comma + 1);
    const double x = std::stod(a, &u1), y = std::stod(b, &u2);
    if (u1 != a.size() || u2 != b.size() || !std::isfinite(x) || !std::isfinite(y)) throw std::invalid_argument(text);
    return {x, y};
  } catch (const std::exception&) {
    throw InputError(option + ": expected two numbers 'A,B', got '" + text + "'");
  }
}

Eigen::Vector2i parseCell(const std::string& text, const std::string& option) {
  const Eigen::Vector2d v = parsePair(text, option);
  if (v.x() != std::floor(v.x()) || v.y() != std::floor(v.y()))
    throw InputError(option + ": expected two whole cell indices 'COL,ROW', got '" + text + "'");
  return v.cast<int>();
}

/// Cell (col, row counted from the top, as in map images and MovingAI .scen files) to world [m].
Eigen::Vector2d cellToWorld(const World& w, const Eigen::Vector2i& c, const std::string& option) {
  if (c.x() < 0 || c.y() < 0 || c.x() >= w.map.width || c.y() >= w.map.height)
    throw InputError(option + ": cell (" + std::to_string(c.x()) + ", " + std::to_string(c.y()) +
                     ") is outside the map (" + std::to_string(w.map.width) + " columns x " +
                     std::to_string(w.map.height) + " rows)");
  const Eigen::Vector2i g = movingAiToGrid(c.x(), c.y(), w.map.height);
  return w.mapCellCentre(g.x(), g.y());
}

nlohmann::json cellJson(const Eigen::Vector2i& c) { return nlohmann::json::array({c.x(), c.y()}); }

nlohmann::json resultJson(const NavigationResult& r, const std::string& planner, const World& w) {
  nlohmann::json traj = nlohmann::json::array();
  for (const auto& c : r.trajectory) {
    const Eigen::Vector2d p = w.truth.cellCentre(c.x(), c.y());
    traj.push_back({p.x(), p.y()});
  }
  return {{"planner", planner},
          {"world", w.name},
          {"reached", r.reached},
          {"goal_reachable", r.goal_reachable},
          {"stop_reason", r.stop_reason},
          {"collisions", r.collisions},
          {"blind_moves", r.blind_moves},
          {"path_length_m", r.path_length_m},
          {"optimal_length_m", r.optimal_length_m},
          {"drive_time_s", r.drive_time_s},
          {"images", r.images},
          {"replans", r.replans},
          {"temporary_goals", r.temporary_goals},
          {"compute_s", r.compute_s},
          {"blind_radius_m", r.blind_radius_m},
          {"cell_m", w.truth.resolution_m},
          {"start_cell", cellJson(r.start)},
          {"goal_cell", cellJson(r.goal)},
          {"trajectory_m", traj}};
}

RobotConfig robotFrom(const std::string& path) { return path.empty() ? RobotConfig{} : loadRobotFile(path); }

}  // namespace

void addNavigateCommand(CLI::App& app) {
  struct Opts {
    std::string world, start, goal, start_cell, goal_cell, planner = "sensor-aware", robot, out;
    double cell_m = 0.05, map_cell_m = 0.25, wall_height_m = 1.5, start_yaw_deg = NAN;
    std::uint64_t seed = 1;
    bool png = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = app.add_subcommand("navigate", "Closed-loop navigation with the simulated range camera in a world");
  c->add_option("--world", o->world, "World: world YAML, scene YAML (z up), ROS map YAML or MovingAI .map")->required();
  c->add_option("--start", o->start, "Start X,Y [m] (default: the world file's start_m)");
  c->add_option("--goal", o->goal, "Goal X,Y [m] (default: the world file's goal_m)");
  c->add_option("--start-cell", o->start_cell, "Start as the map's cell COL,ROW (row from the top, as in .scen files)");
  c->add_option("--goal-cell", o->goal_cell, "Goal as the map's cell COL,ROW (row from the top)");
  CLI::Option* yaw_opt =
      c->add_option("--start-yaw-deg", o->start_yaw_deg, "Start heading [deg] (default: the world's, else facing the goal)");
  c->add_option("--planner", o->planner, "sensor-aware | optimistic | conservative")->capture_default_str();
  c->add_option("--robot", o->robot, "Robot YAML (default: the built-in HERMIES-like robot, configs/robots/hermies.yaml)");
  c->add_option("--cell-m", o->cell_m, "Grid cell [m] (voxels and 2-D map)")->capture_default_str();
  c->add_option("--map-cell-m", o->map_cell_m, "Cell size of a MovingAI map [m]")->capture_default_str();
  c->add_option("--wall-height-m", o->wall_height_m, "Height of walls extruded from a map [m]")->capture_default_str();
  c->add_option("--seed", o->seed, "Camera noise seed")->capture_default_str();
  c->add_option("-o,--out,--output", o->out, "Output folder: result.json, safe_map.ppm, safe_map.pgm, trajectory.ppm")->required();
  c->add_flag("--png", o->png, "Also render safe_map.png and trajectory.png (rangenav::viz, VTK offscreen; needs Xvfb)");
  c->callback([o, yaw_opt]() {
    if (yaw_opt->count() > 0 && !std::isfinite(o->start_yaw_deg))
      throw InputError("--start-yaw-deg: expected a finite angle [deg], got " + std::to_string(o->start_yaw_deg));
    const PlannerKind planner = plannerFromString(o->planner, "--planner");
    const RobotConfig robot = robotFrom(o->robot);
    WorldOptions wo;
    wo.cell_m = o->cell_m;
    wo.map_cell_m = o->map_cell_m;
    wo.wall_height_m = o->wall_height_m;
    wo.band_z_min_m = robot.band_z_min_m;
    wo.band_z_max_m = robot.height_m;
    if (!(o->cell_m > 0.0)) throw InputError("--cell-m: expected a positive cell size");
    const World world = loadWorld(o->world, wo);
    if (!o->start.empty() && !o->start_cell.empty()) throw InputError("--start and --start-cell: give one of them");
    if (!o->goal.empty() && !o->goal_cell.empty()) throw InputError("--goal and --goal-cell: give one of them");
    Eigen::Vector2d start, goal;
    bool start_from_world = false;
    if (!o->start.empty()) start = parsePair(o->start, "--start");
    else if (!o->start_cell.empty()) start = cellToWorld(world, parseCell(o->start_cell, "--start-cell"), "--start-cell");
    else if (world.start_m) start = *world.start_m, start_from_world = true;
    else throw InputError(o->world + ": the world names no start; give --start X,Y or --start-cell COL,ROW");
    if (!o->goal.empty()) goal = parsePair(o->goal, "--goal");
    else if (!o->goal_cell.empty()) goal = cellToWorld(world, parseCell(o->goal_cell, "--goal-cell"), "--goal-cell");
    else if (world.goal_m) goal = *world.goal_m;
    else throw InputError(o->world + ": the world names no goal; give --goal X,Y or --goal-cell COL,ROW");
    double yaw = std::atan2(goal.y() - start.y(), goal.x() - start.x());
    if (yaw_opt->count() > 0) yaw = deg2rad(o->start_yaw_deg);  // finite (checked above); navigate normalizes it
    else if (start_from_world && world.start_yaw_rad) yaw = *world.start_yaw_rad;
    NavigationConfig nc;
    nc.planner = planner;
    nc.seed = o->seed;
    const NavigationResult r = navigate(world, robot, start, yaw, goal, nc);

    CreatedDirectories created(o->out);  // removed again (if empty) when writing fails
    StagedOutputs outs;
    const std::string dir = o->out + "/";
    writeFileAtomically(outs.stage(dir + "result.json"), dumpJson(resultJson(r, o->planner, world)) + "\n");
    writeSafeMap(outs.stage(dir + "safe_map.ppm"), r.cspace);
    writeSafeMap(outs.stage(dir + "safe_map.pgm"), r.cspace);
    writeTrajectoryPpm(outs.stage(dir + "trajectory.ppm"), world, r);
    if (o->png) {
      std::vector<std::array<double, 2>> path;
      for (const auto& cell : r.trajectory) {
        const Eigen::Vector2d p = world.truth.cellCentre(cell.x(), cell.y());
        path.push_back({p.x(), p.y()});
      }
      viz::MapRenderOptions mo;
      mo.title = o->planner + " on " + world.name + ": final safe map";
      viz::renderSafeMap(r.map, r.cspace.classes, path, mo, outs.stage(dir + "safe_map.png"));
      mo.title = o->planner + " on " + world.name + ": trajectory (grey: never seen)";
      viz::renderGrid(trajectoryGrid(world, r), path, mo, outs.stage(dir + "trajectory.png"));
    }
    outs.commit();
    created.keep();
    std::ostringstream text;
    text << o->planner << " on " << world.name << ": " << (r.reached ? "reached" : "not reached") << " ("
         << r.stop_reason << "), collisions " << r.collisions << ", blind moves " << r.blind_moves << ", path "
         << fixed3(r.path_length_m) << " m (optimal " << fixed3(r.optimal_length_m) << " m), images " << r.images
         << ", temporary goals " << r.temporary_goals << ", " << formatDuration(r.compute_s) << "\n";
    printResult(text.str(), dumpJson(resultJson(r, o->planner, world)));
  });
}

void addNavigateSuiteCommand(CLI::App& app) {
  struct Opts {
    std::string worlds_dir, robot, out;
    std::vector<std::string> planners{"sensor-aware", "optimistic", "conservative"};
    int random = 50;
    std::uint64_t seed = 1;
    double cell_m = 0.05;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = app.add_subcommand("navigate-suite", "Every planner on the named worlds and seeded random worlds; one table");
  CLI::Option* worlds_opt = c->add_option(
      "--worlds-dir", o->worlds_dir,
      "Folder of world YAML files with start_m and goal_m ('' for none; default: the installed worlds, "
      "share/rangenav/worlds, or configs/worlds beside the binary in a build tree)");
  c->add_option("--random", o->random, "Number of seeded random worlds")->capture_default_str();
  c->add_option("--seed", o->seed, "Seed of the first random world")->capture_default_str();
  c->add_option("--planners", o->planners, "Planners to run")->capture_default_str();
  c->add_option("--robot", o->robot, "Robot YAML (default: the built-in HERMIES-like robot)");
  c->add_option("--cell-m", o->cell_m, "Grid cell [m]")->capture_default_str();
  c->add_option("-o,--out,--output", o->out, "Output folder: suite.md, suite.json")->required();
  c->callback([o, worlds_opt]() {
    if (worlds_opt->count() == 0) o->worlds_dir = dataPath("worlds", "--worlds-dir");
    std::vector<PlannerKind> planners;
    for (const auto& p : o->planners) planners.push_back(plannerFromString(p, "--planners"));
    const RobotConfig robot = robotFrom(o->robot);
    WorldOptions wo;
    wo.cell_m = o->cell_m;
    wo.band_z_min_m = robot.band_z_min_m;
    wo.band_z_max_m = robot.height_m;
    if (!(o->cell_m > 0.0)) throw InputError("--cell-m: expected a positive cell size");
    if (o->random < 0) throw InputError("--random: expected a count >= 0");
    std::vector<Scenario> scenarios;
    if (!o->worlds_dir.empty()) {
      if (!std::filesystem::is_directory(o->worlds_dir))
        throw InputError("--worlds-dir: '" + o->worlds_dir + "' is not a folder");
      std::vector<std::string> files;
      for (const auto& e : std::filesystem::directory_iterator(o->worlds_dir)) {
        const std::string p = e.path().string();
        if (e.is_regular_file() && e.path().extension() == ".yaml" && p.find(".scene.yaml") == std::string::npos)
          files.push_back(p);
      }
      std::sort(files.begin(), files.end());
      for (const auto& f : files) scenarios.push_back(scenarioFromWorld(loadWorld(f, wo), f));
    }
    RandomWorldConfig rc;
    rc.robot_radius_m = robot.radius_m;
    const std::vector<Scenario> rnd = randomScenarios(o->random, o->seed, rc, wo);
    scenarios.insert(scenarios.end(), rnd.begin(), rnd.end());
    if (scenarios.empty()) throw InputError("navigate-suite: no scenarios (empty --worlds-dir and --random 0)");
    const SuiteResult r = runSuite(scenarios, robot, planners, {}, progressPrinter("navigate-suite"));

    nlohmann::json j;
    j["summary"] = nlohmann::json::array();
    for (const auto& s : r.summary)
      j["summary"].push_back({{"planner", toString(s.planner)},
                              {"runs", s.runs},
                              {"reachable", s.reachable},
                              {"reached", s.reached},
                              {"success_rate", s.success_rate},
                              {"collisions", s.collisions},
                              {"runs_with_collisions", s.runs_with_collisions},
                              {"blind_moves", s.blind_moves},
                              {"runs_with_blind_moves", s.runs_with_blind_moves},
                              {"mean_relative_length", s.mean_relative_length},
                              {"mean_images", s.mean_images},
                              {"temporary_goals", s.temporary_goals},
                              {"compute_s", s.compute_s}});
    j["runs"] = nlohmann::json::array();
    for (const auto& run : r.runs) {
      const NavigationResult& n = run.result;
      j["runs"].push_back({{"scenario", run.scenario},
                           {"planner", toString(run.planner)},
                           {"reached", n.reached},
                           {"goal_reachable", n.goal_reachable},
                           {"stop_reason", n.stop_reason},
                           {"collisions", n.collisions},
                           {"blind_moves", n.blind_moves},
                           {"path_length_m", n.path_length_m},
                           {"optimal_length_m", n.optimal_length_m},
                           {"images", n.images},
                           {"replans", n.replans},
                           {"temporary_goals", n.temporary_goals},
                           {"compute_s", n.compute_s}});
    }
    const std::string md = suiteMarkdown(r);
    CreatedDirectories created(o->out);
    StagedOutputs outs;
    writeFileAtomically(outs.stage(o->out + "/suite.md"), md);
    writeFileAtomically(outs.stage(o->out + "/suite.json"), dumpJson(j) + "\n");
    outs.commit();
    created.keep();
    printResult(md, dumpJson(j));
  });
}

}  // namespace rangenav::cli
