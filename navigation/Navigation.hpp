#pragma once
/// \file Navigation.hpp
/// Closed-loop navigation with a simulated range camera (paper §3.2, docs/camera-model.md §6, issue 5
/// parts 4 and 5). One loop for three planners on the same worlds:
///
/// Each image: simulate the range image at T_world_sensor = T_world_robot * T_robot_sensor ->
/// convert (ConversionTable) -> fuse into the VoxelGrid with every pixel's own exit point p_n ->
/// project to the 2-D grid for the robot's height band -> classify (CSpace) -> plan (Wavefront).
///
/// - `sensor-aware` (the paper): plan NF1 over plannable configurations (unknown allowed, the
///   favoured criteria clearance and vision safety as weights); walk the path forward to the first
///   configuration that overlaps unknown (a), back to the farthest vision-safe one (b); go to (b);
///   turn to image the unknown that made (a) illegal; replan. At (b) with nothing gained: image the
///   unknown that keeps the path cells between (b) and (a) from being vision safe; then the safe
///   map and an off-path vision-safe temporary goal with the greatest triangulation
///   (chooseTemporaryGoal), reached over followable cells; image from it; back to the task. If no
///   temporary goal sees the unknown of (a), the query widens to the unknown the rest of the path
///   overlaps; if still none, that unknown is taken as impassable and the robot replans (it never
///   drives into configurations it has not verified).
/// - `optimistic`: unknown treated as free, replanning on every scan (nav2, allow_unknown: true):
///   face the path, image when the turn exceeded half the FOV, drive scan_interval_m, image.
/// - `conservative`: plan as above but drive only through configurations at least R_blind (the
///   minimum sensing distance) from every unknown cell, visible or not; image ahead; replan.
///
/// Knowledge at the start: the disc of radius R_blind around the start is known (taken from the
/// truth, as the paper's robot starts from a vision-safe location); everything else is unknown.
/// A collision (the disc would overlap a TRUE obstacle) is counted, the robot stays where it was,
/// and the obstacle cells it touched become known (a bumper).
/// The robot moves from cell centre to cell centre (8-connected) and faces its direction of travel.
#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "mapping/Grid2D.hpp"
#include "navigation/Robot.hpp"
#include "navigation/World.hpp"
#include "planning/CSpace.hpp"
#include "planning/Wavefront.hpp"

namespace rangenav {

enum class PlannerKind { SensorAware, Optimistic, Conservative };
const char* toString(PlannerKind p);
/// "sensor-aware" | "optimistic" | "conservative"; InputError naming `where` otherwise.
PlannerKind plannerFromString(const std::string& s, const std::string& where);

struct NavigationConfig {
  PlannerKind planner = PlannerKind::SensorAware;
  int max_cycles = 400;               ///< planning cycles before giving up
  int max_temporary_goals = 25;       ///< temporary goals before giving up
  double max_travel_factor = 6.0;     ///< give up when driven more than this x optimal + 10 m
  double clearance_weight = 0.5;      ///< sensor-aware NF1 weight (see WavefrontConfig)
  double preferred_clearance_m = 0.7; ///< [m] sensor-aware NF1 (clamped to the CSpace cap)
  double vision_weight = 0.5;         ///< sensor-aware NF1 weight
  std::uint64_t seed = 1;             ///< camera noise seed (advanced per image)
  bool record_events = false;         ///< keep a step-by-step trace (tests)
};

/// One entry of the step-by-step trace.
struct NavigationEvent {
  enum Kind { Image, Move, TemporaryGoal, Replan, Stuck } kind = Image;
  Eigen::Vector2i cell{0, 0};   ///< robot cell (Image, Replan, Stuck), target cell (Move, TemporaryGoal)
  double yaw_rad = 0.0;         ///< [rad] heading of an image
  int a = -1;                   ///< Move: index (a) on the path it came from (-1: none)
  int b = -1;                   ///< Move: index moved to
  std::vector<Eigen::Vector2i> path;  ///< Move/Replan: the planned path (cells)
};

struct NavigationResult {
  bool reached = false;
  bool goal_reachable = false;  ///< a path exists with full knowledge
  std::string stop_reason;      ///< "reached", "no path", "stuck", "cycle limit", "travel limit"
  int collisions = 0;           ///< attempted steps whose disc overlapped a TRUE obstacle
  int blind_moves = 0;          ///< steps into configurations not followable in the map when committed
  double path_length_m = 0.0;   ///< [m] driven
  double optimal_length_m = 0.0;///< [m] octile shortest path with full knowledge (0 if unreachable)
  double drive_time_s = 0.0;    ///< [s] driving and turning at the robot's speeds
  int images = 0;
  int replans = 0;
  int temporary_goals = 0;
  double compute_s = 0.0;       ///< [s] wall time of the whole run (simulation included)
  double blind_radius_m = 0.0;  ///< [m] R_blind of the robot
  Eigen::Vector2i start{0, 0}, goal{0, 0};   ///< cells
  std::vector<Eigen::Vector2i> trajectory;   ///< cells visited, start first
  Grid2D map;                   ///< the robot's final 2-D map
  CSpace cspace;                ///< final classification (the safe map)
  std::vector<NavigationEvent> events;       ///< when record_events
};

/// Runs one navigation. Throws InputError when start or goal lie outside the world or in a
/// configuration that collides in the TRUE world (message names which, in metres and cells).
NavigationResult navigate(const World& world, const RobotConfig& robot, const Eigen::Vector2d& start_m,
                          double start_yaw_rad, const Eigen::Vector2d& goal_m, const NavigationConfig& config);

/// The trajectory over the true map as an RGB image (rows top-down): obstacles black, free white,
/// cells unknown to the robot at the end light grey, trajectory blue, start green, goal red.
/// The true map with the cells the robot never saw (unknown in its final map, free in truth)
/// marked unknown: what trajectory.ppm and trajectory.png draw under the path.
Grid2D trajectoryGrid(const World& world, const NavigationResult& r);
std::vector<std::uint8_t> trajectoryImage(const World& world, const NavigationResult& r, int& width, int& height);
/// Writes the trajectory image as PPM (atomically).
void writeTrajectoryPpm(const std::string& path, const World& world, const NavigationResult& r);

}  // namespace rangenav
