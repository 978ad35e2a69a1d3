/// \file stages_mapping.cpp
/// Mapping and planning stages: mapping.occupancy (cloud -> VoxelGrid -> Grid2D), planning.plan
/// (CSpace classification + NF1 wavefront), writers.grid (ROS map, safe map, path JSON).
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "camera/ScannerModel.hpp"
#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Geometry.hpp"
#include "core/Json.hpp"
#include "core/Limits.hpp"
#include "mapping/MapIO.hpp"
#include "mapping/Projection.hpp"
#include "mapping/VoxelGrid.hpp"
#include "pipeline/StageUtil.hpp"
#include "planning/CSpace.hpp"
#include "planning/Wavefront.hpp"

namespace rangenav::stages {
namespace {

bool allFinite(const std::vector<double>& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

// ---- mapping.occupancy ------------------------------------------------------------------------

class Occupancy final : public Stage {
public:
  StageInfo info() const override {
    return {"mapping.occupancy",
            "Fuses the organized sensor-frame cloud into a 3-D voxel grid (beams carved from each pixel's exit point "
            "p_n of the scanner model, else from the sensor origin; T_world_sensor from position_m + rpy_deg) and "
            "projects it to a 2-D occupancy grid for the height band [z_min_m, z_max_m)",
            1, 1};
  }
  void declare(ParamSet& ps) override {
    ps.add("position_m", position_, {0, 0, 0}, 3, "m", "translation of T_world_sensor");
    ps.add("rpy_deg", rpy_, {0, 0, 0}, 3, "deg", "roll, pitch, yaw of T_world_sensor: R = Rz(yaw) Ry(pitch) Rx(roll)");
    ps.add("resolution_m", resolution_m_, 0.05, "m", "voxel edge = 2-D cell size, > 0");
    ps.add("min_m", min_m_, {-5, -5, -0.5}, 3, "m", "world box, min corner (origin of voxel 0,0,0)");
    ps.add("max_m", max_m_, {5, 5, 2.5}, 3, "m", "world box, max corner (> min_m on every axis)");
    ps.add("z_min_m", z_min_m_, 0.05, "m", "bottom of the robot's height band, world z");
    ps.add("z_max_m", z_max_m_, 1.5, "m", "top of the robot's height band, world z (> z_min_m)");
    ps.add("floor_band_m", floor_band_m_, 0.15, "m", "floor band just below z_min_m (>= 0)");
    ps.add("require_floor", require_floor_, true, "Empty cells need the floor seen below them");
    ps.add("max_range_m", max_range_m_, std::numeric_limits<double>::infinity(), "m",
           "beams longer than this are carved up to it and give no hit (> 0)");
    ps.add("use_exit_points", use_exit_points_, true,
           "carve from each pixel's exit point p_n when the data carries the scanner model (false: sensor origin)");
    ps.add("insertion", insertion_, "exact",
           "exact: every beam is walked (OctoMap's full insertion); discretized: one ray per distinct endpoint voxel, "
           "to its centre (OctoMap's discretize: several times faster, carves less free space)");
  }
  void configure(const ParamSet& ps) override {
    T_world_sensor_ = poseFrom(position_, rpy_, {}, [&](const std::string& k, const std::string& w) { return ps.error(k, w); });
    if (!(resolution_m_ > 0) || !std::isfinite(resolution_m_))
      throw ConfigError(ps.error("resolution_m", "expected a finite number > 0"));
    if (!allFinite(min_m_)) throw ConfigError(ps.error("min_m", "expected three finite numbers"));
    if (!allFinite(max_m_)) throw ConfigError(ps.error("max_m", "expected three finite numbers"));
    for (int a = 0; a < 3; ++a)
      if (!(max_m_[a] > min_m_[a])) throw ConfigError(ps.error("max_m", "expected max_m > min_m on every axis"));
    if (!(z_max_m_ > z_min_m_)) throw ConfigError(ps.error("z_max_m", "expected z_max_m > z_min_m"));
    if (!(floor_band_m_ >= 0) || !std::isfinite(floor_band_m_))
      throw ConfigError(ps.error("floor_band_m", "expected a finite number >= 0"));
    if (!(max_range_m_ > 0)) throw ConfigError(ps.error("max_range_m", "expected a number > 0"));
    if (insertion_ == "exact") mode_ = InsertMode::Exact;
    else if (insertion_ == "discretized") mode_ = InsertMode::Discretized;
    else throw ConfigError(ps.error("insertion", "expected 'exact' or 'discretized', got '" + insertion_ + "'"));
    vcfg_ = VoxelGridConfig{};
    vcfg_.origin_m = Eigen::Vector3d(min_m_[0], min_m_[1], min_m_[2]);
    vcfg_.size_m = Eigen::Vector3d(max_m_[0] - min_m_[0], max_m_[1] - min_m_[1], max_m_[2] - min_m_[2]);
    vcfg_.resolution_m = resolution_m_;
    try {
      validate(vcfg_, "mapping.occupancy");
    } catch (const ConfigError& e) {
      throw ConfigError(ps.error("resolution_m", e.what()));
    }
    // The 2-D grid the projection makes (validate above bounds each axis): checked here so the
    // error names the key.
    const long long nx = static_cast<long long>(std::ceil(vcfg_.size_m.x() / resolution_m_ - 1e-9));
    const long long ny = static_cast<long long>(std::ceil(vcfg_.size_m.y() / resolution_m_ - 1e-9));
    if (nx * ny > kMaxGridCells)
      throw ConfigError(ps.error("resolution_m", "the 2-D grid over min_m..max_m would have " + std::to_string(nx) + " x " +
                                                     std::to_string(ny) + " cells, more than " +
                                                     std::to_string(kMaxGridCells) + " (docs/limits.md)"));
    pcfg_ = ProjectionConfig{z_min_m_, z_max_m_, floor_band_m_, require_floor_};
    try {
      validate(pcfg_, "mapping.occupancy");
    } catch (const ConfigError& e) {
      throw ConfigError(ps.error("z_min_m", e.what()));
    }
    const double band_lo = require_floor_ ? z_min_m_ - floor_band_m_ : z_min_m_;
    if (!(z_max_m_ > min_m_[2]) || !(band_lo < max_m_[2]))
      throw ConfigError(ps.error("z_min_m", "the height band (with the floor band) must overlap the box's z range [min_m.z, max_m.z)"));
  }
  DataPtr process(const std::vector<DataPtr>& in, StageContext&) override {
    const PipelineData& d = firstInput(in);
    const OrganizedCloud& cloud = requireCloud(d);
    if (d.frame != "sensor")
      throw InputError(d.source + ": mapping.occupancy needs the cloud in the sensor frame (got '" + d.frame +
                       "'): give the pose as position_m/rpy_deg here instead of filters.transform");
    // Beam origins: every pixel's exit point p_n, read from the model's shared conversion table
    // (filters.project's, or the process's table of that model), else the sensor origin.
    std::shared_ptr<const ConversionTable> table;
    if (use_exit_points_ && d.model && d.model->rows == cloud.rows && d.model->cols == cloud.cols)
      table = d.table && sameGeometry(d.table->params(), *d.model) ? d.table : sharedConversionTable(*d.model);
    const bool exit_points = table != nullptr;
    VoxelGrid voxels(vcfg_);
    ScanInsertOptions opts;
    opts.max_range_m = max_range_m_;
    opts.mode = mode_;
    const ScanInsertResult ins = exit_points ? voxels.insertScan(cloud, table->exitPoints(), T_world_sensor_, opts)
                                             : voxels.insertScan(cloud, std::vector<Eigen::Vector3d>(cloud.size(), Eigen::Vector3d::Zero()),
                                                                 T_world_sensor_, opts);
    ProjectionResult proj = projectToGrid2D(voxels, pcfg_);
    auto out = copyOf(d);
    out->results[tag()] = {{"beam_origins", exit_points ? "exit_points" : "sensor_origin"},
                           {"beams", ins.beams},
                           {"insertion", insertion_},
                           {"rays", ins.rays},
                           {"hits", ins.hits},
                           {"skipped_invalid", ins.skipped_invalid},
                           {"truncated", ins.truncated},
                           {"outside_box", ins.outside_box},
                           {"width", proj.grid.width},
                           {"height", proj.grid.height},
                           {"resolution_m", proj.grid.resolution_m},
                           {"origin_m", {proj.grid.origin_m.x(), proj.grid.origin_m.y()}},
                           {"occupied_cells", proj.occupied},
                           {"empty_cells", proj.empty},
                           {"unknown_cells", proj.unknown}};
    out->grid = std::move(proj.grid);
    out->cspace.reset();
    out->path.clear();
    return out;
  }

private:
  std::vector<double> position_, rpy_, min_m_, max_m_;
  double resolution_m_ = 0.05, z_min_m_ = 0.05, z_max_m_ = 1.5, floor_band_m_ = 0.15, max_range_m_ = 0;
  bool require_floor_ = true, use_exit_points_ = true;
  std::string insertion_ = "exact";
  InsertMode mode_ = InsertMode::Exact;
  VoxelGridConfig vcfg_;
  ProjectionConfig pcfg_;
  Eigen::Isometry3d T_world_sensor_ = Eigen::Isometry3d::Identity();
};

// ---- planning.plan ----------------------------------------------------------------------------

const Grid2D& requireGrid(const PipelineData& in, const std::string& stage) {
  if (!in.grid) throw InputError(in.source + ": " + stage + " needs a 2-D grid (put mapping.occupancy before it)");
  return *in.grid;
}

class Plan final : public Stage {
public:
  StageInfo info() const override {
    return {"planning.plan",
            "Classifies the 2-D grid's configuration space (collision / physical safe / vision safe / unknown) for a "
            "disc robot with a range camera and plans an NF1 wavefront path from start_m to goal_m",
            1, 1};
  }
  void declare(ParamSet& ps) override {
    ps.add("start_m", start_m_, {0, 0}, 2, "m", "start position (x, y), world frame");
    ps.add("goal_m", goal_m_, {1, 0}, 2, "m", "goal position (x, y), world frame");
    ps.add("robot_radius_m", robot_radius_m_, 0.3, "m", "robot disc radius, > 0");
    ps.add("blind_radius_m", blind_radius_m_, 1.5, "m", "R_blind, the sensor's footprint radius, > 0");
    ps.add("clearance_cap_m", clearance_cap_m_, 2.0, "m", "clearance is exact below this (>= robot_radius_m)");
    ps.add("clearance_weight", clearance_weight_, 0.0, "", "extra cost per metre at zero clearance, >= 0");
    ps.add("preferred_clearance_m", preferred_clearance_m_, 0.0, "m",
           "clearance below which the clearance cost rises (<= clearance_cap_m)");
    ps.add("vision_weight", vision_weight_, 0.0, "", "extra cost per metre in cells that are not vision safe, >= 0");
    ps.add("allow_unknown", allow_unknown_, true, "plan through configurations overlapping unknown cells");
    ps.add("require_path", require_path_, false, "fail the run when no path exists (false: report reachable = false)");
  }
  void configure(const ParamSet& ps) override {
    if (!allFinite(start_m_)) throw ConfigError(ps.error("start_m", "expected two finite numbers"));
    if (!allFinite(goal_m_)) throw ConfigError(ps.error("goal_m", "expected two finite numbers"));
    if (!(robot_radius_m_ > 0) || !std::isfinite(robot_radius_m_))
      throw ConfigError(ps.error("robot_radius_m", "expected a finite number > 0"));
    if (!(blind_radius_m_ > 0) || !std::isfinite(blind_radius_m_))
      throw ConfigError(ps.error("blind_radius_m", "expected a finite number > 0"));
    if (!(clearance_cap_m_ >= robot_radius_m_) || !std::isfinite(clearance_cap_m_))
      throw ConfigError(ps.error("clearance_cap_m", "expected a finite number >= robot_radius_m"));
    if (!(clearance_weight_ >= 0) || !std::isfinite(clearance_weight_))
      throw ConfigError(ps.error("clearance_weight", "expected a finite number >= 0"));
    if (!(preferred_clearance_m_ >= 0) || !(preferred_clearance_m_ <= clearance_cap_m_))
      throw ConfigError(ps.error("preferred_clearance_m", "expected a number in [0, clearance_cap_m]"));
    if (!(vision_weight_ >= 0) || !std::isfinite(vision_weight_))
      throw ConfigError(ps.error("vision_weight", "expected a finite number >= 0"));
  }
  DataPtr process(const std::vector<DataPtr>& in, StageContext&) override {
    const PipelineData& d = firstInput(in);
    const Grid2D& grid = requireGrid(d, "planning.plan");
    const Eigen::Vector2i start = grid.cellOf(Eigen::Vector2d(start_m_[0], start_m_[1]));
    const Eigen::Vector2i goal = grid.cellOf(Eigen::Vector2d(goal_m_[0], goal_m_[1]));
    auto outside = [&](const char* what, const std::vector<double>& p) {
      const Eigen::Vector2d hi = grid.origin_m + grid.resolution_m * Eigen::Vector2d(grid.width, grid.height);
      return InputError(d.source + ": planning.plan: " + what + " (" + std::to_string(p[0]) + ", " + std::to_string(p[1]) +
                        ") m lies outside the grid [" + std::to_string(grid.origin_m.x()) + ", " + std::to_string(hi.x()) +
                        ") x [" + std::to_string(grid.origin_m.y()) + ", " + std::to_string(hi.y()) + ") m");
    };
    if (!grid.inside(start.x(), start.y())) throw outside("start_m", start_m_);
    if (!grid.inside(goal.x(), goal.y())) throw outside("goal_m", goal_m_);
    auto cs = std::make_shared<CSpace>(classifyCSpace(grid, CSpaceConfig{robot_radius_m_, blind_radius_m_, clearance_cap_m_}));
    WavefrontConfig wc;
    wc.clearance_weight = clearance_weight_;
    wc.preferred_clearance_m = preferred_clearance_m_;
    wc.vision_weight = vision_weight_;
    wc.allow_unknown = allow_unknown_;
    const PlanResult plan = planWavefront(*cs, start, goal, wc);
    if (require_path_ && !plan.reachable)
      throw InputError(d.source + ": planning.plan: no path from start_m to goal_m (require_path is set)");
    std::size_t counts[4] = {0, 0, 0, 0};
    for (ConfigClass c : cs->classes) ++counts[static_cast<int>(c)];
    nlohmann::json cells = nlohmann::json::array(), points = nlohmann::json::array();
    for (const auto& c : plan.path) {
      cells.push_back({c.x(), c.y()});
      const Eigen::Vector2d p = grid.cellCentre(c.x(), c.y());
      points.push_back({p.x(), p.y()});
    }
    auto out = copyOf(d);
    out->results[tag()] = {{"reachable", plan.reachable},
                           {"start_cell", {start.x(), start.y()}},
                           {"goal_cell", {goal.x(), goal.y()}},
                           {"length_m", plan.length_m},
                           {"cost", plan.cost},
                           {"path_cells", std::move(cells)},
                           {"path_m", std::move(points)},
                           {"collision_cells", counts[0]},
                           {"physical_safe_cells", counts[1]},
                           {"vision_safe_cells", counts[2]},
                           {"unknown_cells", counts[3]}};
    out->cspace = std::move(cs);
    out->path = plan.path;
    return out;
  }

private:
  std::vector<double> start_m_, goal_m_;
  double robot_radius_m_ = 0.3, blind_radius_m_ = 1.5, clearance_cap_m_ = 2.0;
  double clearance_weight_ = 0, preferred_clearance_m_ = 0, vision_weight_ = 0;
  bool allow_unknown_ = true, require_path_ = false;
};

// ---- writers.grid -----------------------------------------------------------------------------

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

class GridWriter final : public Stage {
public:
  StageInfo info() const override {
    return {"writers.grid",
            "Writes the 2-D grid as a ROS map (YAML + trinary PGM beside it), and, after planning.plan, the safe map "
            "image (PGM grey levels or PPM colours) and the path as JSON",
            1, 1};
  }
  void declare(ParamSet& ps) override {
    ps.add("filename", filename_, "{stem}.map.yaml", "ROS map YAML, relative to --out; the PGM gets its stem + .pgm");
    ps.add("safe_map", safe_map_, "{stem}.safe.ppm", "safe map image (.pgm or .ppm; '' = none); needs planning.plan");
    ps.add("path", path_, "{stem}.path.json", "path JSON ('' = none); needs planning.plan");
  }
  void configure(const ParamSet& ps) override {
    if (!endsWith(filename_, ".yaml") || filename_.size() <= 5)
      throw ConfigError(ps.error("filename", "expected a file name ending in .yaml, got '" + filename_ + "'"));
    if (!safe_map_.empty() && !endsWith(safe_map_, ".pgm") && !endsWith(safe_map_, ".ppm"))
      throw ConfigError(ps.error("safe_map", "expected a file name ending in .pgm or .ppm (or ''), got '" + safe_map_ + "'"));
    givenSafe_ = ps.given("safe_map") && !safe_map_.empty();
    givenPath_ = ps.given("path") && !path_.empty();
  }
  DataPtr process(const std::vector<DataPtr>& in, StageContext& ctx) override {
    const PipelineData& d = firstInput(in);
    const Grid2D& grid = requireGrid(d, "writers.grid");
    const bool planned = d.cspace != nullptr;
    if (!planned && (!safe_map_.empty() || !path_.empty()) && (givenSafe_ || givenPath_))
      throw InputError(d.source + ": writers.grid: safe_map/path need planning.plan upstream");
    // The map: the YAML names the final PGM beside it; both are written to staged temporaries.
    const std::string yaml = ctx.resolveOutput(filename_);
    const std::string pgm = ctx.resolveOutput(pgmPattern());
    writeRosMap(ctx.stageOutput(yaml), grid, 0.0, std::filesystem::path(pgm).filename().string(), false,
                ctx.stageOutput(pgm));
    if (planned && !safe_map_.empty()) writeSafeMap(ctx.stageOutput(ctx.resolveOutput(safe_map_)), *d.cspace);
    if (planned && !path_.empty()) {
      nlohmann::json cells = nlohmann::json::array(), points = nlohmann::json::array();
      for (const auto& c : d.path) {
        cells.push_back({c.x(), c.y()});
        const Eigen::Vector2d p = grid.cellCentre(c.x(), c.y());
        points.push_back({p.x(), p.y()});
      }
      const nlohmann::json j = {{"frame", "world"},
                                {"resolution_m", grid.resolution_m},
                                {"origin_m", {grid.origin_m.x(), grid.origin_m.y()}},
                                {"reachable", !d.path.empty()},
                                {"cells", std::move(cells)},
                                {"points_m", std::move(points)}};
      writeFileAtomically(ctx.stageOutput(ctx.resolveOutput(path_)), dumpJson(j) + "\n");
    }
    return in.front();
  }
  /// The map YAML and its PGM always; the safe map and the path when named (written only after
  /// planning.plan, but declared either way so that clash checks and --resume see them).
  std::vector<OutputSpec> outputs() const override {
    std::vector<OutputSpec> out = {{"filename", filename_}, {"filename", pgmPattern()}};
    if (!safe_map_.empty()) out.push_back({"safe_map", safe_map_});
    if (!path_.empty()) out.push_back({"path", path_});
    return out;
  }

private:
  /// The PGM beside the map YAML: its pattern with .yaml replaced by .pgm.
  std::string pgmPattern() const {
    return (endsWith(filename_, ".yaml") ? filename_.substr(0, filename_.size() - 5) : filename_) + ".pgm";
  }

  std::string filename_, safe_map_, path_;
  bool givenSafe_ = false, givenPath_ = false;
};

}  // namespace

std::unique_ptr<Stage> makeOccupancy() { return std::make_unique<Occupancy>(); }
std::unique_ptr<Stage> makePlan() { return std::make_unique<Plan>(); }
std::unique_ptr<Stage> makeGridWriter() { return std::make_unique<GridWriter>(); }

}  // namespace rangenav::stages
