#pragma once
/// \file World.hpp
/// Worlds for the closed-loop navigation simulation: a sim Scene (world frame z up, floor at
/// z = 0) that the camera ray-casts, plus the TRUE 2-D occupancy grid of the robot's height band
/// (for collisions and the optimal path length).
///
/// Sources (loadWorld picks by content):
/// - a scene YAML (sim/Scene.hpp format, world z up): boxes (rotated about z only), vertical
///   cylinders, spheres and horizontal floor planes/discs at or below the band. The grid spans the
///   objects' footprints; a floor plane is added when there is none.
/// - a ROS map_server YAML (key `image`) or a MovingAI `.map` (first line `type ...`): Occupied
///   (and Unknown) cells are extruded to walls `wall_height_m` high, a floor plane is added. The
///   map's cell size (ROS `resolution`, MovingAI `map_cell_m`) must be a whole multiple of cell_m.
/// - a world YAML (key `world`) naming one of the above (relative to itself) with defaults:
///     name: corner                 # optional
///     world: corner.scene.yaml     # required
///     start_m: [x, y]              # optional [m]
///     goal_m: [x, y]               # optional [m]
///     start_yaw_deg: 90            # optional [deg]; default: facing the goal
///     map_cell_m: 0.25             # optional [m], MovingAI cell size
///     wall_height_m: 1.5           # optional [m], extruded map walls
/// Truth rule: a cell is Occupied when its open square meets the footprint of an object part
/// inside the band (band_z_min_m, band_z_max_m); everything else is Empty.
#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <string>

#include "mapping/Grid2D.hpp"
#include "sim/Scene.hpp"

namespace rangenav {

/// Most cells of a world's truth grid (docs/limits.md): the loop keeps several grids of this
/// size (truth, map, C-space at about 40 bytes per cell).
constexpr long long kMaxWorldCells = 16'000'000;

struct WorldOptions {
  double cell_m = 0.05;         ///< [m] planning / truth grid cell size
  double map_cell_m = 0.25;     ///< [m] cell size of a MovingAI map
  double wall_height_m = 1.5;   ///< [m] height of walls extruded from a map
  double band_z_min_m = 0.1;    ///< [m] robot height band, bottom
  double band_z_max_m = 1.0;    ///< [m] robot height band, top
};

enum class WorldSource { Scene, RosMap, MovingAi, Random };
const char* toString(WorldSource s);

struct World {
  std::string name;
  WorldSource source = WorldSource::Scene;
  Scene scene;                      ///< world frame, z up, floor at z = 0
  Grid2D truth;                     ///< Empty / Occupied at cell_m
  Grid2D map;                       ///< the map's own cells (scene worlds: = truth)
  std::optional<Eigen::Vector2d> start_m;  ///< [m] default start
  std::optional<Eigen::Vector2d> goal_m;   ///< [m] default goal
  std::optional<double> start_yaw_rad;     ///< [rad] default start heading

  /// World position [m] of the centre of the map's cell (col, row), row counted from the bottom
  /// (MovingAI callers convert with movingAiToGrid first). Throws InputError outside the map.
  Eigen::Vector2d mapCellCentre(int col, int row) const;
};

/// Loads a world file (see the file comment). Errors name the file (and line/key).
World loadWorld(const std::string& path, const WorldOptions& opts = {});
/// A world from a scene in z-up world coordinates.
World worldFromScene(const Scene& scene, const WorldOptions& opts, const std::string& where);
/// A world from a 2-D map (Occupied and Unknown cells become walls).
World worldFromMap(const Grid2D& map, WorldSource source, const WorldOptions& opts, const std::string& where);
/// The true grid of a scene over [lo, hi] (snapped outward to cell_m multiples). ConfigError
/// (naming `where` and the object's line) for an object the rule above does not cover.
Grid2D rasterizeScene(const Scene& scene, const Eigen::Vector2d& lo_m, const Eigen::Vector2d& hi_m,
                      const WorldOptions& opts, const std::string& where);

/// Parameters of the seeded random worlds of the scenario suite.
struct RandomWorldConfig {
  double size_m = 8.0;            ///< [m] square room, inner side
  int tall_boxes = 6;             ///< boxes taller than the robot
  int low_boxes = 4;              ///< boxes below the camera's view once near (0.2-0.35 m)
  double min_start_goal_m = 3.0;  ///< [m] least start-goal distance
  double robot_radius_m = 0.4;    ///< [m] start and goal keep this clearance (and must connect)
  double clear_start_m = 1.6;     ///< [m] no obstacle within this of the start
};

/// A room with walls, random tall and low boxes, a start (with heading) and a goal that are
/// connected for a disc of robot_radius_m. Deterministic in `seed`.
World randomWorld(std::uint64_t seed, const RandomWorldConfig& cfg, const WorldOptions& opts);

}  // namespace rangenav
