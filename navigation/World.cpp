#include "navigation/World.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "core/Paths.hpp"
#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Geometry.hpp"
#include "core/Limits.hpp"
#include "core/Yaml.hpp"
#include "mapping/MapIO.hpp"
#include "planning/CSpace.hpp"
#include "planning/Wavefront.hpp"

namespace rangenav {

const char* toString(WorldSource s) {
  switch (s) {
    case WorldSource::Scene: return "scene";
    case WorldSource::RosMap: return "ros-map";
    case WorldSource::MovingAi: return "movingai";
    case WorldSource::Random: return "random";
  }
  return "?";
}

Eigen::Vector2d World::mapCellCentre(int col, int row) const {
  if (!map.inside(col, row))
    throw InputError("world '" + name + "': cell (" + std::to_string(col) + ", " + std::to_string(row) +
                     ") is outside the map (" + std::to_string(map.width) + " x " + std::to_string(map.height) + ")");
  return map.cellCentre(col, row);
}

namespace {

constexpr double kEps = 1e-9;

std::string objectPlace(const std::string& where, const SceneObject& o) {
  return where + (o.line > 0 ? ":" + std::to_string(o.line) : "") + ": " + toString(o.type) + " id " + std::to_string(o.id);
}

bool isVertical(const Eigen::Vector3d& v) { return std::abs(std::abs(v.normalized().z()) - 1.0) < 1e-9; }

/// xy bounds [lo, hi] of an object's footprint; false for objects without one (planes).
bool footprintBounds(const SceneObject& o, Eigen::Vector2d& lo, Eigen::Vector2d& hi) {
  const Eigen::Vector3d c = o.T_world_object.translation();
  double rx = 0, ry = 0;
  switch (o.type) {
    case ShapeType::Plane: return false;
    case ShapeType::Disc: return false;
    case ShapeType::Box: {
      const Eigen::Matrix3d R = o.T_world_object.linear();
      for (int a = 0; a < 3; ++a) {
        rx += std::abs(R(0, a)) * 0.5 * o.size_m[a];
        ry += std::abs(R(1, a)) * 0.5 * o.size_m[a];
      }
      break;
    }
    case ShapeType::Sphere:
    case ShapeType::Cylinder: rx = ry = o.radius_m; break;
  }
  lo = c.head<2>() - Eigen::Vector2d(rx, ry);
  hi = c.head<2>() + Eigen::Vector2d(rx, ry);
  return true;
}

/// A box's footprint rectangle (a box rotated about z only): its unit axes u, v in the plane
/// and its corners.
void boxFootprint(const SceneObject& o, Eigen::Vector2d& u, Eigen::Vector2d& v, Eigen::Vector2d rc[4]) {
  const Eigen::Matrix3d R = o.T_world_object.linear();
  u = R.col(0).head<2>().normalized(), v = R.col(1).head<2>().normalized();
  const double hx = 0.5 * o.size_m.x(), hy = 0.5 * o.size_m.y();
  const Eigen::Vector2d cc = o.T_world_object.translation().head<2>();
  rc[0] = cc + hx * u + hy * v, rc[1] = cc - hx * u + hy * v, rc[2] = cc - hx * u - hy * v, rc[3] = cc + hx * u - hy * v;
}

/// Radius [m] of a cylinder's or sphere's footprint disc in the open band, squared; <= kEps when
/// the object misses the band. Boxes: 1 when the box meets the band, else 0.
double bandSlice2(const SceneObject& o, const WorldOptions& opt) {
  const Eigen::Vector3d c = o.T_world_object.translation();
  const double zl = opt.band_z_min_m, zh = opt.band_z_max_m;
  switch (o.type) {
    case ShapeType::Box:
    case ShapeType::Cylinder: {
      const double hz = 0.5 * (o.type == ShapeType::Box ? o.size_m.z() : o.length_m);
      if (c.z() + hz <= zl + kEps || c.z() - hz >= zh - kEps) return 0.0;
      return o.type == ShapeType::Box ? 1.0 : o.radius_m * o.radius_m;
    }
    case ShapeType::Sphere: {
      const double dz = std::clamp(c.z(), zl, zh) - c.z();
      return o.radius_m * o.radius_m - dz * dz;
    }
    case ShapeType::Plane:
    case ShapeType::Disc: return 0.0;
  }
  return 0.0;
}

/// Does the open square [x0, x1] x [y0, y1] meet the object's slice in the open band? For one
/// object and one row of squares the squares that meet are contiguous: the footprint is convex,
/// and every test below (overlap beyond kEps on each separating axis, distance to the disc centre
/// below the radius) holds on an interval of the square's x position.
bool cellMeets(const SceneObject& o, double x0, double y0, double x1, double y1, const WorldOptions& opt) {
  const Eigen::Vector3d c = o.T_world_object.translation();
  const double r2 = bandSlice2(o, opt);
  if (r2 <= kEps) return false;
  switch (o.type) {
    case ShapeType::Box: {
      // Separating axes: the square's x and y, the rectangle's two axes.
      const Eigen::Vector2d sq[4] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
      Eigen::Vector2d u, v, rc[4];
      boxFootprint(o, u, v, rc);
      auto separated = [&](const Eigen::Vector2d& axis) {
        double a0 = 1e300, a1 = -1e300, b0 = 1e300, b1 = -1e300;
        for (int i = 0; i < 4; ++i) {
          const double pa = axis.dot(sq[i]), pb = axis.dot(rc[i]);
          a0 = std::min(a0, pa), a1 = std::max(a1, pa), b0 = std::min(b0, pb), b1 = std::max(b1, pb);
        }
        return a1 <= b0 + kEps || b1 <= a0 + kEps;
      };
      return !(separated({1, 0}) || separated({0, 1}) || separated(u) || separated(v));
    }
    case ShapeType::Cylinder:
    case ShapeType::Sphere: {
      const double dx = c.x() - std::clamp(c.x(), x0, x1), dy = c.y() - std::clamp(c.y(), y0, y1);
      return dx * dx + dy * dy < r2 - kEps;
    }
    case ShapeType::Plane:
    case ShapeType::Disc: return false;
  }
  return false;
}

/// x extent [xa, xb] of the object's footprint slice within the closed strip y0 <= y <= y1;
/// false when the slice misses the strip (or the object misses the band).
bool footprintXExtent(const SceneObject& o, double y0, double y1, const WorldOptions& opt, double& xa, double& xb) {
  const double r2 = bandSlice2(o, opt);
  if (r2 <= kEps) return false;
  xa = std::numeric_limits<double>::infinity(), xb = -xa;
  if (o.type == ShapeType::Box) {
    Eigen::Vector2d u, v, rc[4];
    boxFootprint(o, u, v, rc);
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector2d& p = rc[i];
      const Eigen::Vector2d& q = rc[(i + 1) % 4];
      if (p.y() >= y0 && p.y() <= y1) xa = std::min(xa, p.x()), xb = std::max(xb, p.x());
      for (const double y : {y0, y1})
        if ((p.y() - y) * (q.y() - y) < 0.0) {  // the edge crosses the strip's side y
          const double x = p.x() + (y - p.y()) / (q.y() - p.y()) * (q.x() - p.x());
          xa = std::min(xa, x), xb = std::max(xb, x);
        }
    }
    return xa <= xb;
  }
  const Eigen::Vector3d c = o.T_world_object.translation();
  const double d = c.y() < y0 ? y0 - c.y() : c.y() > y1 ? c.y() - y1 : 0.0;
  if (d * d >= r2) return false;
  const double half = std::sqrt(r2 - d * d);
  xa = c.x() - half, xb = c.x() + half;
  return true;
}

/// Marks the cells of row r, columns [c0, c1], whose open square meets the object. cellMeets
/// decides every cell; the row's x extent only says where to ask: a cell in the middle of the
/// extent, then a bisection for each end of the (contiguous) run. So a row costs O(log width)
/// tests, not one per column (a 411 km box at 0.25 m cells took 9.9 M tests, seconds under the
/// sanitizers).
void rasterizeRow(const SceneObject& o, Grid2D& g, int r, int c0, int c1, const WorldOptions& opts) {
  const double res = g.resolution_m, x_lo = g.origin_m.x(), y0 = g.origin_m.y() + r * res, y1 = y0 + res;
  auto meets = [&](int c) {
    const double x0 = x_lo + c * res;
    return cellMeets(o, x0, y0, x0 + res, y1, opts);
  };
  // The strip widened by far more than rounding: a cell that meets lies within this extent.
  const Eigen::Vector3d oc = o.T_world_object.translation();
  const double tol = 1e-9 * (1.0 + std::abs(x_lo) + std::abs(y0) + g.width * res + std::abs(oc.x()) + std::abs(oc.y()));
  double xa, xb;
  if (!footprintXExtent(o, y0 - tol, y1 + tol, opts, xa, xb)) return;
  const double fa = std::floor((xa - tol - x_lo) / res), fb = std::floor((xb + tol - x_lo) / res);
  if (!(fa <= c1 && fb >= c0)) return;
  const int ca = static_cast<int>(std::max(fa, static_cast<double>(c0)));
  const int cb = static_cast<int>(std::min(fb, static_cast<double>(c1)));
  const int m = ca + (cb - ca) / 2;
  if (!meets(m)) {  // the strip only grazes the footprint: ask every cell of the extent
    for (int c = ca; c <= cb; ++c)
      if (g.at(c, r) != Cell::Occupied && meets(c)) g.at(c, r) = Cell::Occupied;
    return;
  }
  int lo = ca, hi = m;  // first cell that meets: in [lo, hi], meets(hi)
  while (lo < hi) {
    const int mid = lo + (hi - lo) / 2;
    if (meets(mid)) hi = mid; else lo = mid + 1;
  }
  const int first = lo;
  lo = m, hi = cb;  // last cell that meets: in [lo, hi], meets(lo)
  while (lo < hi) {
    const int mid = hi - (hi - lo) / 2;
    if (meets(mid)) lo = mid; else hi = mid - 1;
  }
  std::fill(g.cells.begin() + g.index(first, r), g.cells.begin() + g.index(lo, r) + 1, Cell::Occupied);
}

/// A world grid of dw x dh cells: at most kMaxWorldCells, and no side longer than the C-space
/// takes (the loop classifies the whole grid). `what` names the file and key it comes from.
void checkWorldGrid(double dw, double dh, const std::string& what) {
  checkGridCells(dw, dh, what, kMaxWorldCells);
  if (dw > kMaxCSpaceSideCells || dh > kMaxCSpaceSideCells)
    throw InputError(what + ": a grid of " + std::to_string(static_cast<long long>(dw)) + " x " +
                     std::to_string(static_cast<long long>(dh)) + " cells, wider or taller than " +
                     std::to_string(kMaxCSpaceSideCells) + " cells (docs/limits.md)");
}

void checkNavigable(const SceneObject& o, const WorldOptions& opt, const std::string& where) {
  const Eigen::Matrix3d R = o.T_world_object.linear();
  switch (o.type) {
    case ShapeType::Plane:
    case ShapeType::Disc:
      if (!isVertical(R.col(2)) || o.T_world_object.translation().z() > opt.band_z_min_m)
        throw ConfigError(objectPlace(where, o) + ": navigation worlds take planes and discs only as horizontal floors "
                          "at or below band_z_min_m (z up); use boxes for walls");
      break;
    case ShapeType::Box:
      if (!isVertical(R.col(2)))
        throw ConfigError(objectPlace(where, o) + ": navigation worlds rotate boxes about z only (rpy_deg: [0, 0, yaw])");
      break;
    case ShapeType::Cylinder:
      if (!isVertical(R.col(2)))
        throw ConfigError(objectPlace(where, o) + ": navigation worlds take upright cylinders only (axis: [0, 0, 1])");
      break;
    case ShapeType::Sphere: break;
  }
}

std::uint32_t nextFreeLabel(const Scene& s) {
  std::uint32_t next = 1;
  for (const auto& o : s.objects) next = std::max(next, o.lastLabel() + 1);
  return next;
}

void addFloorIfMissing(Scene& s) {
  for (const auto& o : s.objects)
    if (o.type == ShapeType::Plane) return;
  SceneObject floor;
  floor.type = ShapeType::Plane;
  floor.id = nextFreeLabel(s);
  floor.reflectance = 0.45;
  s.objects.push_back(floor);  // identity pose: the plane z = 0, normal +z
}

SceneObject makeBox(std::uint32_t id, const Eigen::Vector3d& centre, const Eigen::Vector3d& size, double yaw,
                    double reflectance) {
  SceneObject b;
  b.type = ShapeType::Box;
  b.id = id;
  b.reflectance = reflectance;
  b.size_m = size;
  b.T_world_object = Eigen::Isometry3d::Identity();
  b.T_world_object.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  b.T_world_object.translation() = centre;
  return b;
}

void checkOptions(const WorldOptions& o, const std::string& where) {
  if (!(o.cell_m > 0.0) || !std::isfinite(o.cell_m)) throw ConfigError(where + ": cell_m must be positive");
  if (!(o.map_cell_m > 0.0) || !std::isfinite(o.map_cell_m)) throw ConfigError(where + ": map_cell_m must be positive");
  if (!(o.wall_height_m > 0.0)) throw ConfigError(where + ": wall_height_m must be positive");
  if (!(o.band_z_max_m > o.band_z_min_m) || !(o.band_z_min_m > 0.0))
    throw ConfigError(where + ": the height band needs 0 < band_z_min_m < band_z_max_m");
}

}  // namespace

Grid2D rasterizeScene(const Scene& scene, const Eigen::Vector2d& lo_m, const Eigen::Vector2d& hi_m,
                      const WorldOptions& opts, const std::string& where) {
  checkOptions(opts, where);
  for (const auto& o : scene.objects) checkNavigable(o, opts, where);
  const double res = opts.cell_m;
  const Eigen::Vector2d lo = (lo_m / res).array().floor().matrix() * res;
  const Eigen::Vector2d hi = (hi_m / res).array().ceil().matrix() * res;
  const double dw = std::round((hi.x() - lo.x()) / res), dh = std::round((hi.y() - lo.y()) / res);
  if (!(dw > 0.0 && dh > 0.0)) throw ConfigError(where + ": the world has an empty footprint");
  checkWorldGrid(dw, dh, where + ": the objects' footprint at cell_m " + std::to_string(res) + " m makes the truth grid");
  const int w = static_cast<int>(dw);
  const int h = static_cast<int>(dh);
  Grid2D g(w, h, res, Cell::Empty);
  g.origin_m = lo;
  for (const auto& o : scene.objects) {
    Eigen::Vector2d bl, bh;
    if (!footprintBounds(o, bl, bh)) continue;
    const int c0 = std::max(0, static_cast<int>(std::floor((bl.x() - lo.x()) / res))),
              c1 = std::min(w - 1, static_cast<int>(std::floor((bh.x() - lo.x()) / res)));
    const int r0 = std::max(0, static_cast<int>(std::floor((bl.y() - lo.y()) / res))),
              r1 = std::min(h - 1, static_cast<int>(std::floor((bh.y() - lo.y()) / res)));
    for (int r = r0; r <= r1; ++r) rasterizeRow(o, g, r, c0, c1, opts);
  }
  return g;
}

World worldFromScene(const Scene& scene_in, const WorldOptions& opts, const std::string& where) {
  checkOptions(opts, where);
  World w;
  w.name = scene_in.name;
  w.source = WorldSource::Scene;
  w.scene = scene_in;
  w.scene.T_world_sensor = Eigen::Isometry3d::Identity();
  addFloorIfMissing(w.scene);
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const auto& o : w.scene.objects) {
    Eigen::Vector2d bl, bh;
    if (!footprintBounds(o, bl, bh)) continue;
    lo = lo.cwiseMin(bl);
    hi = hi.cwiseMax(bh);
  }
  if (!lo.allFinite()) throw ConfigError(where + ": a navigation world needs objects with a footprint (boxes, cylinders, spheres)");
  w.truth = rasterizeScene(w.scene, lo, hi, opts, where);
  w.map = w.truth;
  return w;
}

World worldFromMap(const Grid2D& map, WorldSource source, const WorldOptions& opts, const std::string& where) {
  checkOptions(opts, where);
  if (map.width <= 0 || map.height <= 0) throw FormatError(where + ": empty map");
  const double ratio = map.resolution_m / opts.cell_m;
  // The truth grid has ratio x ratio cells per map cell: check its size before rounding.
  checkWorldGrid(map.width * ratio, map.height * ratio,
                 where + ": " + std::string(source == WorldSource::RosMap ? "resolution" : "map_cell_m") + " " +
                     std::to_string(map.resolution_m) + " m over cell_m " + std::to_string(opts.cell_m) +
                     " m makes the truth grid");
  const int k = static_cast<int>(std::lround(ratio));
  if (k < 1 || std::abs(ratio - k) > 1e-6)
    throw ConfigError(where + ": the map's cell size (" + std::to_string(map.resolution_m) +
                      " m) must be a whole multiple of cell_m (" + std::to_string(opts.cell_m) + " m)");
  World w;
  w.source = source;
  w.map = map;
  w.scene.name = where;
  w.truth = Grid2D(map.width * k, map.height * k, opts.cell_m, Cell::Empty);
  w.truth.origin_m = map.origin_m;
  for (int r = 0; r < w.truth.height; ++r)
    for (int c = 0; c < w.truth.width; ++c)
      if (map.at(c / k, r / k) != Cell::Empty) w.truth.at(c, r) = Cell::Occupied;
  // Walls: one box per horizontal run of blocked map cells.
  std::uint32_t id = 1;
  SceneObject floor;
  floor.type = ShapeType::Plane;
  floor.id = id++;
  floor.reflectance = 0.45;
  w.scene.objects.push_back(floor);
  const double res = map.resolution_m;
  for (int r = 0; r < map.height; ++r)
    for (int c = 0; c < map.width;) {
      if (map.at(c, r) == Cell::Empty) {
        ++c;
        continue;
      }
      int e = c;
      while (e + 1 < map.width && map.at(e + 1, r) != Cell::Empty) ++e;
      const Eigen::Vector3d centre(map.origin_m.x() + 0.5 * (c + e + 1) * res, map.origin_m.y() + (r + 0.5) * res,
                                   0.5 * opts.wall_height_m);
      w.scene.objects.push_back(makeBox(id, centre, Eigen::Vector3d((e - c + 1) * res, res, opts.wall_height_m), 0.0, 0.6));
      id += 6;
      c = e + 1;
    }
  return w;
}

namespace {
World loadWorldAt(const std::string& path, const WorldOptions& opts_in, int depth);
}

World loadWorld(const std::string& path, const WorldOptions& opts_in) { return loadWorldAt(path, opts_in, 0); }

namespace {
World loadWorldAt(const std::string& path, const WorldOptions& opts_in, int depth) {
  if (depth > 8) throw ConfigError(path + ": world files nest more than 8 deep (a cycle of 'world' keys?)");
  const std::string text = readFile(path);
  const std::string dir = directoryOf(path);
  auto stem = [&] {
    std::string s = baseName(path);  // up to the first dot: "maze.map.yaml" -> "maze"
    const auto dot = s.find('.');
    return dot == std::string::npos ? s : s.substr(0, dot);
  };
  // MovingAI: "type <name>" on the first line.
  {
    std::size_t i = 0;
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    if (text.compare(i, 5, "type ") == 0) {
      World w = worldFromMap(parseMovingAiMap(text, path, opts_in.map_cell_m), WorldSource::MovingAi, opts_in, path);
      w.name = stem();
      return w;
    }
  }
  const YAML::Node root = loadYamlString(text, path);
  if (!root.IsMap())
    throw FormatError(path + ": expected a world YAML (key 'world'), a scene YAML (key 'objects'), a ROS map YAML "
                      "(key 'image') or a MovingAI .map file");
  if (root["world"]) {
    const YamlMap m(root, path);
    WorldOptions opts = opts_in;
    opts.map_cell_m = m.getDouble("map_cell_m", opts.map_cell_m);
    opts.wall_height_m = m.getDouble("wall_height_m", opts.wall_height_m);
    std::string inner = m.getString("world");
    if (inner.empty()) throw ConfigError(m.place("world") + ": expected a file name");
    if (inner.front() != '/') inner = dir + "/" + inner;
    std::optional<Eigen::Vector2d> start, goal;
    std::optional<double> yaw;
    if (m.has("start_m")) {
      const auto v = m.getVec2("start_m");
      start = Eigen::Vector2d(v[0], v[1]);
    }
    if (m.has("goal_m")) {
      const auto v = m.getVec2("goal_m");
      goal = Eigen::Vector2d(v[0], v[1]);
    }
    // Finite (getDouble refuses nan and inf) and normalized here, so a yaw of 1e17 deg is a plain heading.
    if (m.has("start_yaw_deg")) yaw = reduceAngle(deg2rad(m.getDouble("start_yaw_deg")));
    const std::string name = m.getString("name", stem());
    m.accept("description");
    m.finish();
    if (inner == path) throw ConfigError(m.place("world") + ": a world file cannot name itself");
    World w = loadWorldAt(inner, opts, depth + 1);
    w.name = name;
    w.start_m = start;
    w.goal_m = goal;
    w.start_yaw_rad = yaw;
    return w;
  }
  if (root["image"]) {
    World w = worldFromMap(readRosMap(path).grid, WorldSource::RosMap, opts_in, path);
    w.name = stem();
    return w;
  }
  if (root["objects"]) {
    World w = worldFromScene(parseSceneYaml(text, path), opts_in, path);
    if (w.name.empty()) w.name = stem();
    return w;
  }
  throw FormatError(path + ": not a world: expected a world YAML (key 'world'), a scene YAML (key 'objects'), a ROS "
                    "map YAML (key 'image') or a MovingAI .map file ('type ...' first)");
}
}  // namespace

World randomWorld(std::uint64_t seed, const RandomWorldConfig& cfg, const WorldOptions& opts) {
  checkOptions(opts, "random world");
  if (!(cfg.size_m > 2.0 * (cfg.clear_start_m + cfg.robot_radius_m)))
    throw ConfigError("random world: size_m too small for the start clearance");
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double L = cfg.size_m, wall = 0.2, wh = 1.5;
  for (int attempt = 0; attempt < 200; ++attempt) {
    Scene s;
    s.name = "random-" + std::to_string(seed);
    std::uint32_t id = 1;
    SceneObject floor;
    floor.type = ShapeType::Plane;
    floor.id = id++;
    floor.reflectance = 0.45;
    s.objects.push_back(floor);
    // Outer walls.
    s.objects.push_back(makeBox(id, {L / 2, -wall / 2, wh / 2}, {L + 2 * wall, wall, wh}, 0.0, 0.6)), id += 6;
    s.objects.push_back(makeBox(id, {L / 2, L + wall / 2, wh / 2}, {L + 2 * wall, wall, wh}, 0.0, 0.6)), id += 6;
    s.objects.push_back(makeBox(id, {-wall / 2, L / 2, wh / 2}, {wall, L, wh}, 0.0, 0.6)), id += 6;
    s.objects.push_back(makeBox(id, {L + wall / 2, L / 2, wh / 2}, {wall, L, wh}, 0.0, 0.6)), id += 6;
    const double margin = cfg.robot_radius_m + 0.3;
    auto rndIn = [&](double lo, double hi) { return lo + (hi - lo) * unit(rng); };
    const Eigen::Vector2d start(rndIn(margin + cfg.clear_start_m, L - margin - cfg.clear_start_m),
                                rndIn(margin + cfg.clear_start_m, L - margin - cfg.clear_start_m));
    const double yaw = rndIn(-kPi, kPi);
    Eigen::Vector2d goal;
    do goal = Eigen::Vector2d(rndIn(margin, L - margin), rndIn(margin, L - margin));
    while ((goal - start).norm() < cfg.min_start_goal_m);
    auto addBoxes = [&](int n, double hmin, double hmax) {
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector2d size(rndIn(0.3, 1.2), rndIn(0.3, 1.2));
        const double height = rndIn(hmin, hmax);
        Eigen::Vector2d c;
        int tries = 0;
        do c = Eigen::Vector2d(rndIn(0.3, L - 0.3), rndIn(0.3, L - 0.3));
        while (++tries < 50 && ((c - start).norm() < cfg.clear_start_m + size.norm() / 2 ||
                                (c - goal).norm() < cfg.robot_radius_m + 0.2 + size.norm() / 2));
        if (tries >= 50) continue;
        s.objects.push_back(makeBox(id, {c.x(), c.y(), height / 2}, {size.x(), size.y(), height}, rndIn(0, kPi), 0.65));
        id += 6;
      }
    };
    addBoxes(cfg.tall_boxes, 1.2, 1.6);
    addBoxes(cfg.low_boxes, 0.2, 0.35);
    World w = worldFromScene(s, opts, s.name);
    w.source = WorldSource::Random;
    w.name = s.name;
    // Connected for the robot disc?
    CSpaceConfig cc;
    cc.robot_radius_m = cfg.robot_radius_m;
    cc.blind_radius_m = cfg.robot_radius_m;
    cc.clearance_cap_m = cfg.robot_radius_m + 0.5;
    const CSpace cs = classifyCSpace(w.truth, cc);
    const Eigen::Vector2i sc = w.truth.cellOf(start), gc = w.truth.cellOf(goal);
    if (!cs.inside(sc.x(), sc.y()) || !cs.inside(gc.x(), gc.y())) continue;
    if (!cs.plannable[cs.index(sc.x(), sc.y())] || !cs.plannable[cs.index(gc.x(), gc.y())]) continue;
    if (!shortestPathOctile(cs, sc, gc).reachable) continue;
    w.start_m = start;
    w.goal_m = goal;
    w.start_yaw_rad = yaw;
    return w;
  }
  throw DegenerateError("random world " + std::to_string(seed) + ": no connected start/goal after 200 attempts");
}

}  // namespace rangenav
