#include "navigation/Navigation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <unordered_set>

#include "camera/ConversionTable.hpp"
#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Geometry.hpp"
#include "core/Limits.hpp"
#include "mapping/MapIO.hpp"
#include "mapping/Projection.hpp"
#include "mapping/VoxelGrid.hpp"
#include "planning/Execution.hpp"
#include "sim/Simulator.hpp"

namespace rangenav {

const char* toString(PlannerKind p) {
  switch (p) {
    case PlannerKind::SensorAware: return "sensor-aware";
    case PlannerKind::Optimistic: return "optimistic";
    case PlannerKind::Conservative: return "conservative";
  }
  return "?";
}

PlannerKind plannerFromString(const std::string& s, const std::string& where) {
  if (s == "sensor-aware") return PlannerKind::SensorAware;
  if (s == "optimistic") return PlannerKind::Optimistic;
  if (s == "conservative") return PlannerKind::Conservative;
  throw InputError(where + ": unknown planner '" + s + "' (expected sensor-aware, optimistic or conservative)");
}

namespace {

/// a wrapped into [-pi, pi]; `a` must be finite (navigate checks the start yaw). Far-off angles
/// are reduced in one step first, so the loops run at most a few times for any finite angle.
double wrapAngle(double a) {
  if (std::abs(a) > 8 * kPi) a = std::remainder(a, 2 * kPi);
  while (a > kPi) a -= 2 * kPi;
  while (a < -kPi) a += 2 * kPi;
  return a;
}

std::string cellText(const Eigen::Vector2i& c) { return "(" + std::to_string(c.x()) + ", " + std::to_string(c.y()) + ")"; }

/// Offsets (dc, dr) of the cells whose centres lie within `radius_cells` (closed) of a centre.
std::vector<Eigen::Vector2i> discOffsets(double radius_cells, bool open) {
  std::vector<Eigen::Vector2i> out;
  const int m = static_cast<int>(std::ceil(radius_cells));
  const double r2 = radius_cells * radius_cells;
  for (int dr = -m; dr <= m; ++dr)
    for (int dc = -m; dc <= m; ++dc) {
      const double d2 = dc * dc + dr * dr;
      if (open ? d2 < r2 - 1e-9 : d2 <= r2 + 1e-9) out.emplace_back(dc, dr);
    }
  return out;
}

/// The closed loop of one run.
class Loop {
public:
  Loop(const World& world, const RobotConfig& robot, const NavigationConfig& cfg, NavigationResult& res)
      : world_(world),
        robot_(robot),
        cfg_(cfg),
        res_(res),
        camera_(robotCameraParams(robot)),
        sim_(camera_),
        table_(sharedConversionTable(camera_.params())),
        T_robot_sensor_(robotSensorMount(robot)),
        footprint_(sensorFootprint(camera_, T_robot_sensor_)),
        voxels_(voxelConfig(world.truth, robot)) {
    const double res_m = world.truth.resolution_m;
    projection_.z_min_m = std::max(res_m, std::ceil(robot.band_z_min_m / res_m - 1e-9) * res_m);
    projection_.z_max_m = robot.height_m;
    projection_.floor_band_m = 0.15;
    csc_.robot_radius_m = robot.radius_m;
    csc_.blind_radius_m = footprint_.blind_radius_m;
    csc_.clearance_cap_m = std::max(2.0, robot.radius_m + 1.0);
    truth_cs_ = classifyCSpace(world.truth, csc_);
    prior_ = Grid2D(world.truth.width, world.truth.height, res_m, Cell::Unknown);
    prior_.origin_m = world.truth.origin_m;
    robot_disc_ = discOffsets(robot.radius_m / res_m, true);
    blind_disc_ = discOffsets(footprint_.blind_radius_m / res_m, false);
    res_.blind_radius_m = footprint_.blind_radius_m;
  }

  void run(const Eigen::Vector2i& start, double yaw, const Eigen::Vector2i& goal) {
    cell_ = start;
    yaw_ = yaw;
    goal_ = goal;
    res_.start = start;
    res_.goal = goal;
    res_.trajectory = {start};
    const PlanResult opt = shortestPathOctile(truth_cs_, start, goal);
    res_.goal_reachable = opt.reachable;
    res_.optimal_length_m = opt.reachable ? opt.length_m : 0.0;
    // The start is known to R_blind (the paper's robot starts vision safe).
    for (const auto& o : blind_disc_) {
      const Eigen::Vector2i c = start + o;
      if (prior_.inside(c.x(), c.y())) prior_.at(c.x(), c.y()) = world_.truth.at(c.x(), c.y());
    }
    image();
    res_.stop_reason = "cycle limit";
    for (int cycle = 0; cycle < cfg_.max_cycles; ++cycle) {
      if (cell_ == goal_) {
        res_.reached = true;
        res_.stop_reason = "reached";
        break;
      }
      if (res_.path_length_m > cfg_.max_travel_factor * res_.optimal_length_m + 10.0) {
        res_.stop_reason = "travel limit";
        break;
      }
      bool go = false;
      switch (cfg_.planner) {
        case PlannerKind::SensorAware: go = sensorAwareCycle(); break;
        case PlannerKind::Optimistic: go = optimisticCycle(); break;
        case PlannerKind::Conservative: go = conservativeCycle(); break;
      }
      if (!go) break;
    }
    res_.map = map_;
    res_.cspace = cs_;
    res_.replans = std::max(0, plans_ - 1);
  }

private:
  static VoxelGridConfig voxelConfig(const Grid2D& truth, const RobotConfig& robot) {
    const double r = truth.resolution_m;
    const double z_min = std::max(r, std::ceil(robot.band_z_min_m / r - 1e-9) * r);
    const double z0 = z_min - (std::ceil(0.15 / r - 1e-9) + 1.0) * r;
    VoxelGridConfig v;
    v.resolution_m = r;
    v.origin_m = Eigen::Vector3d(truth.origin_m.x(), truth.origin_m.y(), z0);
    v.size_m = Eigen::Vector3d((truth.width - 1e-6) * r, (truth.height - 1e-6) * r, robot.height_m + r - z0);
    return v;
  }

  Eigen::Vector2d centre(const Eigen::Vector2i& c) const { return world_.truth.cellCentre(c.x(), c.y()); }

  // ---- sensing -------------------------------------------------------------------------------

  void image() {
    const Eigen::Isometry3d T_world_sensor = robotPose(centre(cell_), yaw_) * T_robot_sensor_;
    SimOptions so;
    so.noise_m = robot_.noise_m;
    so.seed = cfg_.seed + static_cast<std::uint64_t>(res_.images) * 7919u;
    sim_.run(world_.scene, T_world_sensor, so, sim_out_);
    table_->convert(sim_out_.image, cloud_);
    ScanInsertOptions io;
    io.max_range_m = robot_.fuse_range_m;
    voxels_.insertScan(cloud_, table_->exitPoints(), T_world_sensor, io);
    ++res_.images;
    imaged_.insert(imageKey(cell_, yaw_));
    if (cfg_.record_events) {
      NavigationEvent e;
      e.kind = NavigationEvent::Image;
      e.cell = cell_;
      e.yaw_rad = yaw_;
      res_.events.push_back(e);
    }
    refresh();
  }

  /// Map = projection of the voxels, with the prior (start disc, bumper) where it knows more.
  void refresh() {
    const ProjectionResult pr = projectToGrid2D(voxels_, projection_);
    if (pr.grid.width != prior_.width || pr.grid.height != prior_.height)
      throw Error("navigation: projected grid " + std::to_string(pr.grid.width) + " x " + std::to_string(pr.grid.height) +
                  " does not match the world grid");
    map_ = pr.grid;
    map_.origin_m = prior_.origin_m;
    for (std::size_t i = 0; i < map_.cells.size(); ++i) {
      const Cell p = prior_.cells[i];
      if (p == Cell::Occupied || (p == Cell::Empty && map_.cells[i] == Cell::Unknown)) map_.cells[i] = p;
    }
    cs_ = classifyCSpace(map_, csc_);
    applyBlocked();
  }

  /// Unknown cells the sensor-aware robot gave up imaging are impassable for its planning.
  void applyBlocked() {
    for (const auto& b : blocked_)
      for (const auto& o : robot_disc_) {
        const Eigen::Vector2i c = b + o;
        if (cs_.inside(c.x(), c.y())) cs_.plannable[cs_.index(c.x(), c.y())] = 0;
      }
  }

  long long imageKey(const Eigen::Vector2i& c, double yaw) const {
    const int bin = static_cast<int>(std::lround(wrapAngle(yaw) / deg2rad(10.0))) % 36;
    return (static_cast<long long>(c.y()) * world_.truth.width + c.x()) * 36 + (bin + 36) % 36;
  }

  void turnTo(double yaw) {
    res_.drive_time_s += std::abs(wrapAngle(yaw - yaw_)) / robot_.turn_rate_rad_s;
    yaw_ = wrapAngle(yaw);
  }

  /// Turns toward a world point and images it, unless that heading was imaged from here already.
  bool imageToward(const Eigen::Vector2d& p) {
    const Eigen::Vector2d d = p - centre(cell_);
    if (d.norm() < 1e-9) return false;
    const double yaw = std::atan2(d.y(), d.x());
    if (imaged_.count(imageKey(cell_, yaw))) return false;
    turnTo(yaw);
    image();
    return true;
  }

  // ---- motion --------------------------------------------------------------------------------

  /// Drives path[from+1 .. to] cell by cell. Returns false if a step collided (the robot stays).
  bool drive(const std::vector<Eigen::Vector2i>& path, int from, int to, int a = -1) {
    if (cfg_.record_events) {
      NavigationEvent e;
      e.kind = NavigationEvent::Move;
      e.cell = path[static_cast<std::size_t>(to)];
      e.a = a;
      e.b = to;
      e.path = path;
      res_.events.push_back(e);
    }
    for (int i = from + 1; i <= to; ++i) {  // committed now: count the unverified configurations
      const Eigen::Vector2i& c = path[static_cast<std::size_t>(i)];
      if (!cs_.followable(c.x(), c.y())) ++res_.blind_moves;
    }
    for (int i = from + 1; i <= to; ++i) {
      const Eigen::Vector2i next = path[static_cast<std::size_t>(i)];
      const Eigen::Vector2i step = next - cell_;
      turnTo(std::atan2(step.y(), step.x()));
      if (!truth_cs_.plannable[truth_cs_.index(next.x(), next.y())]) {
        ++res_.collisions;
        bump(next);
        return false;
      }
      const double len = step.cast<double>().norm() * world_.truth.resolution_m;
      res_.path_length_m += len;
      res_.drive_time_s += len / robot_.speed_m_s;
      cell_ = next;
      res_.trajectory.push_back(cell_);
    }
    return true;
  }

  /// A bumper: the true obstacle cells the disc at `c` touches become known.
  void bump(const Eigen::Vector2i& c) {
    for (const auto& o : robot_disc_) {
      const Eigen::Vector2i q = c + o;
      if (world_.truth.inside(q.x(), q.y()) && world_.truth.at(q.x(), q.y()) == Cell::Occupied)
        prior_.at(q.x(), q.y()) = Cell::Occupied;
    }
    refresh();
  }

  // ---- planning ------------------------------------------------------------------------------

  PlanResult plan(const Eigen::Vector2i& goal, bool weighted, bool allow_unknown) {
    WavefrontConfig w;
    w.allow_unknown = allow_unknown;
    if (weighted) {
      w.clearance_weight = cfg_.clearance_weight;
      w.preferred_clearance_m = std::min(cfg_.preferred_clearance_m, csc_.clearance_cap_m);
      w.vision_weight = cfg_.vision_weight;
    }
    computeNavigationFunction(cs_, goal, w, nf_);
    ++plans_;
    PlanResult p = descend(nf_, cell_);
    if (cfg_.record_events) {
      NavigationEvent e;
      e.kind = NavigationEvent::Replan;
      e.cell = cell_;
      e.path = p.path;
      res_.events.push_back(e);
    }
    return p;
  }

  std::vector<Eigen::Vector2i> unknownUnder(const Eigen::Vector2i& c) const {
    std::vector<Eigen::Vector2i> out;
    for (const auto& o : robot_disc_) {
      const Eigen::Vector2i q = c + o;
      if (map_.inside(q.x(), q.y()) && map_.at(q.x(), q.y()) == Cell::Unknown) out.push_back(q);
    }
    if (map_.inside(c.x(), c.y()) && map_.at(c.x(), c.y()) == Cell::Unknown && out.empty()) out.push_back(c);
    return out;
  }

  Eigen::Vector2d centroidOf(const std::vector<Eigen::Vector2i>& cells) const {
    Eigen::Vector2d s = Eigen::Vector2d::Zero();
    for (const auto& c : cells) s += centre(c);
    return s / static_cast<double>(cells.size());
  }

  bool isFrontier(const Eigen::Vector2i& u) const {
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc)
        if (map_.inside(u.x() + dc, u.y() + dr) && map_.at(u.x() + dc, u.y() + dr) == Cell::Empty) return true;
    return false;
  }

  /// At most `n` frontier cells of `cells`, evenly spread.
  std::vector<Eigen::Vector2i> frontierSample(const std::vector<Eigen::Vector2i>& cells, std::size_t n) const {
    std::vector<Eigen::Vector2i> f;
    for (const auto& c : cells)
      if (isFrontier(c)) f.push_back(c);
    if (f.size() <= n) return f;
    std::vector<Eigen::Vector2i> out;
    for (std::size_t i = 0; i < n; ++i) out.push_back(f[i * f.size() / n]);
    return out;
  }

  /// The unknown that keeps path[b+1 .. a-1] from being vision safe: frontier cells within
  /// R_blind of those configurations and directly visible from them.
  std::vector<Eigen::Vector2i> blockersBetween(const std::vector<Eigen::Vector2i>& path, int b, int a) const {
    std::unordered_set<long long> seen;
    std::vector<Eigen::Vector2i> out;
    for (int i = b + 1; i < a; ++i) {
      const Eigen::Vector2i p = path[static_cast<std::size_t>(i)];
      for (const auto& o : blind_disc_) {
        const Eigen::Vector2i u = p + o;
        if (!map_.inside(u.x(), u.y()) || map_.at(u.x(), u.y()) != Cell::Unknown) continue;
        if (!seen.insert(static_cast<long long>(u.y()) * map_.width + u.x()).second || !isFrontier(u)) continue;
        if (directlyVisible(map_, p, u)) out.push_back(u);
      }
    }
    return out;
  }

  /// Level 1 of §3.2: image the blockers of path[b+1 .. a-1] that can be imaged from here
  /// (beyond R_blind, within the fuse range, directly visible). True if an image was taken.
  bool imageBlockersBetween(const std::vector<Eigen::Vector2i>& blockers) {
    const double res = world_.truth.resolution_m;
    const double rb = footprint_.blind_radius_m / res, rmax = robot_.fuse_range_m / res;
    std::vector<double> headings;
    for (const auto& u : blockers) {
      const double d = (u - cell_).cast<double>().norm();
      if (d <= rb || d > rmax || !directlyVisible(map_, cell_, u)) continue;
      headings.push_back(std::atan2(u.y() - cell_.y(), u.x() - cell_.x()));
    }
    std::sort(headings.begin(), headings.end());
    for (double h : headings) {
      if (imaged_.count(imageKey(cell_, h))) continue;
      turnTo(h);
      image();
      return true;
    }
    return false;
  }

  /// Levels 2-3: a temporary goal from which `unknown` can be imaged; goes there and images it.
  bool temporaryGoal(const std::vector<Eigen::Vector2i>& path, const std::vector<Eigen::Vector2i>& unknown) {
    if (unknown.empty() || res_.temporary_goals >= cfg_.max_temporary_goals) return false;
    TemporaryGoalQuery q;
    q.robot = cell_;
    q.unknown = frontierSample(unknown, 24);
    if (q.unknown.empty()) return false;
    q.path = path;
    q.path.insert(q.path.end(), visited_goals_.begin(), visited_goals_.end());
    q.max_range_m = robot_.fuse_range_m;
    for (int attempt = 0; attempt < 6; ++attempt) {
      const TemporaryGoal t = chooseTemporaryGoal(map_, cs_, q);
      if (!t.found) return false;
      q.path.push_back(t.cell);
      visited_goals_.push_back(t.cell);
      const PlanResult p = plan(t.cell, false, false);
      if (!p.reachable) continue;
      ++res_.temporary_goals;
      if (cfg_.record_events) {
        NavigationEvent e;
        e.kind = NavigationEvent::TemporaryGoal;
        e.cell = t.cell;
        e.path = p.path;
        res_.events.push_back(e);
      }
      if (drive(p.path, 0, static_cast<int>(p.path.size()) - 1)) imageToward(centroidOf(q.unknown));
      return true;
    }
    return false;
  }

  bool sensorAwareCycle() {
    const PlanResult p = plan(goal_, true, true);
    if (!p.reachable) {
      res_.stop_reason = "no path";
      return false;
    }
    const ExecutionStep s = executionStep(p.path, cs_);
    const int last = static_cast<int>(p.path.size()) - 1;
    if (s.first_unknown_overlap < 0) {
      drive(p.path, 0, last);
      return true;
    }
    const int a = s.first_unknown_overlap;
    const std::vector<Eigen::Vector2i> unknown_a = unknownUnder(p.path[static_cast<std::size_t>(a)]);
    if (s.move_to > 0) {  // go to (b), then image the unknown that made (a) illegal
      if (drive(p.path, 0, s.move_to, a) && !unknown_a.empty()) imageToward(centroidOf(unknown_a));
      return true;
    }
    // Already at (b) (or nothing before (a) is vision safe).
    if (s.move_to == 0 && !unknown_a.empty() && imageToward(centroidOf(unknown_a))) return true;
    const std::vector<Eigen::Vector2i> blockers = blockersBetween(p.path, std::max(0, s.move_to), a);
    if (imageBlockersBetween(blockers)) return true;
    if (lookAround()) return true;  // turn in place: image the ring around (R_blind, fuse range]
    if (cfg_.record_events) {
      NavigationEvent e;
      e.kind = NavigationEvent::Stuck;
      e.cell = cell_;
      e.a = a;
      e.path = p.path;
      res_.events.push_back(e);
    }
    if (temporaryGoal(p.path, unknown_a)) return true;
    // Then the unknown that keeps the path between (b) and (a) from being vision safe.
    if (temporaryGoal(p.path, blockers)) return true;
    // Widen the query to the unknown the rest of the path overlaps.
    std::vector<Eigen::Vector2i> rest;
    std::unordered_set<long long> seen;
    for (int i = a; i <= last; ++i)
      for (const auto& u : unknownUnder(p.path[static_cast<std::size_t>(i)]))
        if (seen.insert(static_cast<long long>(u.y()) * map_.width + u.x()).second) rest.push_back(u);
    if (temporaryGoal(p.path, rest)) return true;
    // Nothing can image it: treat it as impassable and replan.
    if (unknown_a.empty()) {
      res_.stop_reason = "stuck";
      return false;
    }
    blocked_.insert(blocked_.end(), unknown_a.begin(), unknown_a.end());
    applyBlocked();
    return true;
  }

  bool optimisticCycle() {
    const PlanResult p = plan(goal_, false, true);
    if (!p.reachable) {
      res_.stop_reason = "no path";
      return false;
    }
    const Eigen::Vector2i d0 = p.path[1] - cell_;
    const double yaw0 = std::atan2(d0.y(), d0.x());
    if (std::abs(wrapAngle(yaw0 - yaw_)) > footprint_.fov_half_rad && !imaged_.count(imageKey(cell_, yaw0))) {
      turnTo(yaw0);  // a continuously sensing robot sees what it turns toward
      image();
      return true;
    }
    // Drive up to scan_interval_m, stopping where the path turns away by more than 45 degrees.
    const double res = world_.truth.resolution_m;
    double len = 0.0;
    int to = 0;
    for (int i = 1; i < static_cast<int>(p.path.size()); ++i) {
      const Eigen::Vector2i d = p.path[static_cast<std::size_t>(i)] - p.path[static_cast<std::size_t>(i - 1)];
      if (std::abs(wrapAngle(std::atan2(d.y(), d.x()) - yaw0)) > deg2rad(45.0) + 1e-9) break;
      len += d.cast<double>().norm() * res;
      to = i;
      if (len >= robot_.scan_interval_m) break;
    }
    drive(p.path, 0, to);
    image();
    return true;
  }

  /// Images the next heading (every 30 degrees) not yet imaged from here; false when all were.
  bool lookAround() {
    for (int k = 1; k < 12; ++k) {
      const double yaw = yaw_ + k * kPi / 6.0;
      if (imageToward(centre(cell_) + Eigen::Vector2d(std::cos(yaw), std::sin(yaw)))) return true;
    }
    return false;
  }

  bool farFromUnknown(const Eigen::Vector2i& c) const {
    for (const auto& o : blind_disc_) {
      const Eigen::Vector2i q = c + o;
      if (map_.inside(q.x(), q.y()) && map_.at(q.x(), q.y()) == Cell::Unknown) return false;
    }
    return true;
  }

  bool conservativeCycle() {
    const PlanResult p = plan(goal_, false, true);
    if (!p.reachable) {
      res_.stop_reason = "no path";
      return false;
    }
    const int last = static_cast<int>(p.path.size()) - 1;
    int k = 0;
    while (k < last) {
      const Eigen::Vector2i& c = p.path[static_cast<std::size_t>(k + 1)];
      if (!cs_.followable(c.x(), c.y()) || !farFromUnknown(c)) break;
      ++k;
    }
    if (k > 0) {
      if (drive(p.path, 0, k) && k < last) {
        const Eigen::Vector2i d = p.path[static_cast<std::size_t>(k + 1)] - cell_;
        const double yaw = std::atan2(d.y(), d.x());
        if (!imaged_.count(imageKey(cell_, yaw))) {
          turnTo(yaw);
          image();
        }
      }
      return true;
    }
    // Blocked at the start of the path: image along it, a little beyond R_blind.
    const double ahead = footprint_.blind_radius_m + 0.5;
    Eigen::Vector2i target = p.path.back();
    double len = 0.0;
    for (int i = 1; i <= last; ++i) {
      len += (p.path[static_cast<std::size_t>(i)] - p.path[static_cast<std::size_t>(i - 1)]).cast<double>().norm() *
             world_.truth.resolution_m;
      if (len >= ahead) {
        target = p.path[static_cast<std::size_t>(i)];
        break;
      }
    }
    if (imageToward(centre(target))) return true;
    if (imageToward(centre(p.path[1]))) return true;
    if (lookAround()) return true;  // before giving up
    res_.stop_reason = "stuck";
    return false;
  }

  const World& world_;
  RobotConfig robot_;
  NavigationConfig cfg_;
  NavigationResult& res_;
  ScannerModel camera_;
  Simulator sim_;
  std::shared_ptr<const ConversionTable> table_;  ///< shared per camera model (sharedConversionTable): conversion and exit points p_n
  Eigen::Isometry3d T_robot_sensor_;
  SensorFootprint footprint_;
  VoxelGrid voxels_;
  ProjectionConfig projection_;
  CSpaceConfig csc_;
  CSpace truth_cs_, cs_;
  Grid2D prior_, map_;
  std::vector<Eigen::Vector2i> robot_disc_, blind_disc_, blocked_, visited_goals_;
  std::unordered_set<long long> imaged_;
  SimResult sim_out_;
  OrganizedCloud cloud_;
  NavigationFunction nf_;
  Eigen::Vector2i cell_{0, 0}, goal_{0, 0};
  double yaw_ = 0.0;
  int plans_ = 0;
};

}  // namespace

NavigationResult navigate(const World& world, const RobotConfig& robot, const Eigen::Vector2d& start_m,
                          double start_yaw_rad, const Eigen::Vector2d& goal_m, const NavigationConfig& config) {
  const auto t0 = std::chrono::steady_clock::now();
  validate(robot, "robot");
  if (config.max_cycles <= 0 || config.max_temporary_goals < 0 || !(config.max_travel_factor > 0.0))
    throw ConfigError("navigation: max_cycles, max_temporary_goals and max_travel_factor must be positive");
  if (!std::isfinite(start_yaw_rad))
    throw InputError("navigate: start yaw " + std::to_string(start_yaw_rad) + " rad, expected a finite angle");
  start_yaw_rad = reduceAngle(start_yaw_rad);
  const Grid2D& g = world.truth;
  auto check = [&](const Eigen::Vector2d& p, const char* what) {
    const Eigen::Vector2i c = g.cellOf(p);
    const std::string where = std::string("navigate: ") + what + " (" + std::to_string(p.x()) + ", " +
                              std::to_string(p.y()) + ") m, cell " + cellText(c);
    if (!p.allFinite() || !g.inside(c.x(), c.y()))
      throw InputError(where + " is outside the world [" + std::to_string(g.origin_m.x()) + ", " +
                       std::to_string(g.origin_m.x() + g.width * g.resolution_m) + "] x [" +
                       std::to_string(g.origin_m.y()) + ", " + std::to_string(g.origin_m.y() + g.height * g.resolution_m) +
                       "] m");
    return c;
  };
  const Eigen::Vector2i s = check(start_m, "start"), q = check(goal_m, "goal");
  CSpaceConfig cc;
  cc.robot_radius_m = robot.radius_m;
  cc.blind_radius_m = robot.radius_m;
  cc.clearance_cap_m = robot.radius_m + 0.5;
  const CSpace truth = classifyCSpace(g, cc);
  auto free = [&](const Eigen::Vector2i& c, const Eigen::Vector2d& p, const char* what) {
    if (!truth.plannable[truth.index(c.x(), c.y())])
      throw InputError(std::string("navigate: ") + what + " (" + std::to_string(p.x()) + ", " + std::to_string(p.y()) +
                       ") m, cell " + cellText(c) + " is inside an obstacle or nearer than the robot radius (" +
                       std::to_string(robot.radius_m) + " m) to one");
  };
  free(s, start_m, "start");
  free(q, goal_m, "goal");
  NavigationResult res;
  Loop loop(world, robot, config, res);
  loop.run(s, start_yaw_rad, q);
  res.compute_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

Grid2D trajectoryGrid(const World& world, const NavigationResult& r) {
  Grid2D out = world.truth;
  const bool has_map = r.map.width == out.width && r.map.height == out.height;
  if (!has_map) return out;
  for (int row = 0; row < out.height; ++row)
    for (int col = 0; col < out.width; ++col)
      if (out.at(col, row) != Cell::Occupied && r.map.at(col, row) == Cell::Unknown) out.at(col, row) = Cell::Unknown;
  return out;
}

std::vector<std::uint8_t> trajectoryImage(const World& world, const NavigationResult& r, int& width, int& height) {
  const Grid2D& g = world.truth;
  width = g.width;
  height = g.height;
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(width) * height * 3, 255);
  auto put = [&](int col, int row, std::uint8_t R, std::uint8_t G, std::uint8_t B) {
    if (!g.inside(col, row)) return;
    const std::size_t i = (static_cast<std::size_t>(height - 1 - row) * width + col) * 3;
    rgb[i] = R, rgb[i + 1] = G, rgb[i + 2] = B;
  };
  const bool has_map = r.map.width == g.width && r.map.height == g.height;
  for (int row = 0; row < height; ++row)
    for (int col = 0; col < width; ++col) {
      if (g.at(col, row) == Cell::Occupied) put(col, row, 0, 0, 0);
      else if (has_map && r.map.at(col, row) == Cell::Unknown) put(col, row, 200, 200, 200);
    }
  for (const auto& c : r.trajectory) put(c.x(), c.y(), 30, 60, 230);
  for (int dr = -1; dr <= 1; ++dr)
    for (int dc = -1; dc <= 1; ++dc) {
      put(r.start.x() + dc, r.start.y() + dr, 0, 210, 230);  // viz::kStartColour
      put(r.goal.x() + dc, r.goal.y() + dr, 210, 0, 210);    // viz::kGoalColour
    }
  return rgb;
}

void writeTrajectoryPpm(const std::string& path, const World& world, const NavigationResult& r) {
  int w = 0, h = 0;
  const std::vector<std::uint8_t> rgb = trajectoryImage(world, r, w, h);
  writeFileAtomically(path, encodePpm(w, h, rgb));
}

}  // namespace rangenav
