// Robot geometry (R_blind) and world loading for the closed-loop navigation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>

#include "camera/ModelConfig.hpp"
#include "core/Error.hpp"
#include "core/Geometry.hpp"
#include "mapping/MapIO.hpp"
#include "navigation/Robot.hpp"
#include "navigation/World.hpp"

using namespace rangenav;

namespace {

std::string tmpPath(const std::string& name) {
  return ::testing::TempDir() + "rangenav_nav_" + std::to_string(::getpid()) + "_" + name;
}

void writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

std::string srcPath(const std::string& rel) { return std::string(RANGENAV_SOURCE_DIR) + "/" + rel; }

/// An azimuth-elevation camera without offsets (rays from one point, no internal path), odd image
/// sizes so that the centre column looks straight ahead.
ScannerParams sphericalCamera(double h_fov_deg, double v_fov_deg, double standoff_m) {
  ScannerParams p = profile("perceptron5000-paper");
  p.model = ModelKind::AzimuthElevation;
  p.rows = 301;
  p.cols = 201;
  p.h_fov_rad = deg2rad(h_fov_deg);
  p.v_fov_rad = deg2rad(v_fov_deg);
  p.h_offset_rad = 0.0;
  p.v_offset_rad = 0.0;
  p.standoff_units = standoff_m / p.range_unit_m;
  return p;
}

template <class F>
void expectConfigError(F&& f, const std::string& needle) {
  try {
    f();
    FAIL() << "no ConfigError (expected one mentioning '" << needle << "')";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(Robot, BlindRadiusFromTheLowestRayByHand) {
  // Mount 1.5 m high, tilted 40 deg down, V = 40 deg: the lowest ray is depressed 40 + 20 deg and
  // meets the floor 1.5 / tan(60 deg) from the camera; the standoff (0.5 m) is not binding.
  RobotConfig r;
  r.mount_height_m = 1.5;
  r.mount_forward_m = 0.0;
  r.tilt_rad = deg2rad(40.0);
  const ScannerModel cam(sphericalCamera(60.0, 40.0, 0.5));
  const SensorFootprint f = sensorFootprint(cam, robotSensorMount(r));
  EXPECT_NEAR(f.blind_radius_m, 1.5 / std::tan(deg2rad(60.0)), 1e-9);
  EXPECT_FALSE(f.standoff_limited);
  // The farthest floor point: the top row (depressed 40 - 20 deg), farther still at the corners.
  EXPECT_GT(f.far_radius_m, 1.5 / std::tan(deg2rad(20.0)) - 1e-9);
  EXPECT_NEAR(f.fov_half_rad, deg2rad(30.0), 1e-12);
}

TEST(Robot, BlindRadiusFromTheStandoffByHand) {
  // Mount 0.5 m high, tilted 30 deg down: the lowest rays reach the floor nearer than the 2 m
  // standoff, so the near edge is the circle sqrt(2^2 - 0.5^2) around the camera's foot; the
  // first pixel row beyond it lies within one row step (dR = h / sin^2 * dbeta) of it.
  RobotConfig r;
  r.mount_height_m = 0.5;
  r.mount_forward_m = 0.0;
  r.tilt_rad = deg2rad(30.0);
  const ScannerModel cam(sphericalCamera(60.0, 40.0, 2.0));
  const SensorFootprint f = sensorFootprint(cam, robotSensorMount(r));
  const double exact = std::sqrt(4.0 - 0.25);
  const double dep = std::asin(0.5 / 2.0), dbeta = deg2rad(40.0) / 300.0;
  EXPECT_TRUE(f.standoff_limited);
  EXPECT_GE(f.blind_radius_m, exact - 1e-9);
  EXPECT_LE(f.blind_radius_m, exact + 0.5 / std::pow(std::sin(dep), 2) * dbeta + 1e-9);
}

TEST(Robot, HermiesDefaultsAndYaml) {
  const RobotConfig r = loadRobotFile(srcPath("configs/robots/hermies.yaml"));
  EXPECT_DOUBLE_EQ(r.radius_m, 0.4);
  EXPECT_NEAR(r.tilt_rad, deg2rad(30.0), 1e-12);
  EXPECT_NEAR(r.turn_rate_rad_s, deg2rad(30.0), 1e-12);
  const ScannerParams p = robotCameraParams(r);
  EXPECT_EQ(p.rows, 128);
  EXPECT_EQ(p.cols, 160);
  EXPECT_NEAR(p.h_fov_rad, deg2rad(61.03), 1e-12);  // same FOV as the paper's calibration
  // Mirror model: the lowest row is depressed tilt - (V0 - V/2) = 30 + 19.89 deg; the floor
  // point lies 1.5 / tan(49.89 deg) = 1.264 m ahead of the camera, 0.2 m ahead of the centre.
  // The exit points p_n move the beam by a few centimetres.
  const SensorFootprint f = sensorFootprint(ScannerModel(p), robotSensorMount(r));
  EXPECT_NEAR(f.blind_radius_m, 0.2 + 1.5 / std::tan(deg2rad(30.0 + 19.89)), 0.05);
  EXPECT_FALSE(f.standoff_limited);

  expectConfigError([] { parseRobotYaml("radius_m: 0.4\nwheel_m: 2\n", "r.yaml"); }, "wheel_m");
  expectConfigError([] { parseRobotYaml("radius_m: -1\n", "r.yaml"); }, "radius_m");
  expectConfigError([] { parseRobotYaml("tilt_deg: 95\n", "r.yaml"); }, "tilt_deg");
  // A camera looking at the horizon would see walls beyond the ambiguity interval (wrap).
  RobotConfig flat = r;
  flat.tilt_rad = deg2rad(5.0);
  expectConfigError([&] { sensorFootprint(ScannerModel(p), robotSensorMount(flat)); }, "horizon");
}

TEST(Robot, MountTransformIsARotationLookingDownAhead) {
  RobotConfig r;
  r.tilt_rad = deg2rad(30.0);
  const Eigen::Isometry3d T = robotPose({1.0, 2.0}, deg2rad(90.0)) * robotSensorMount(r);
  EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-12);
  // Sensor z (out of the scanner) points along the robot's heading (+y here), 30 deg down.
  const Eigen::Vector3d z = T.linear().col(2);
  EXPECT_NEAR(z.x(), 0.0, 1e-12);
  EXPECT_NEAR(z.y(), std::cos(deg2rad(30.0)), 1e-12);
  EXPECT_NEAR(z.z(), -std::sin(deg2rad(30.0)), 1e-12);
  // Sensor x (image columns from the left) points to the robot's left (-x here).
  EXPECT_NEAR(T.linear().col(0).x(), -1.0, 1e-12);
  EXPECT_NEAR(T.translation().x(), 1.0, 1e-12);
  EXPECT_NEAR(T.translation().y(), 2.0 + r.mount_forward_m, 1e-12);
  EXPECT_NEAR(T.translation().z(), r.mount_height_m, 1e-12);
}

TEST(World, SceneRasterizationMatchesTheBoxesExactly) {
  // 0.1 m cells. An axis-aligned box [1.0, 2.0] x [1.0, 1.5] covers exactly columns 10..19 and
  // rows 10..14 (neighbours only touch it); a box below the band is floor; a box above it is an
  // overhang.
  const std::string yaml =
      "name: t\nobjects:\n"
      "  - {type: plane, id: 1, reflectance: 0.5, point_m: [0, 0, 0], normal: [0, 0, 1]}\n"
      "  - {type: box, id: 2, reflectance: 0.5, center_m: [1.5, 1.25, 0.5], size_m: [1.0, 0.5, 1.0]}\n"
      "  - {type: box, id: 8, reflectance: 0.5, center_m: [3.0, 3.0, 0.025], size_m: [0.4, 0.4, 0.05]}\n"
      "  - {type: box, id: 14, reflectance: 0.5, center_m: [0.5, 3.0, 1.5], size_m: [0.4, 0.4, 0.6]}\n"
      "  - {type: box, id: 20, reflectance: 0.5, center_m: [0.0, 0.0, 0.5], size_m: [0.2, 0.2, 1.0]}\n"
      "  - {type: box, id: 26, reflectance: 0.5, center_m: [4.0, 4.0, 0.5], size_m: [0.2, 0.2, 1.0]}\n";
  WorldOptions o;
  o.cell_m = 0.1;
  const World w = worldFromScene(parseSceneYaml(yaml, "t.yaml"), o, "t.yaml");
  ASSERT_NEAR(w.truth.origin_m.x(), -0.1, 1e-12);
  ASSERT_NEAR(w.truth.origin_m.y(), -0.1, 1e-12);
  ASSERT_EQ(w.truth.width, 42);
  ASSERT_EQ(w.truth.height, 42);
  int occupied = 0;
  for (int r = 0; r < w.truth.height; ++r)
    for (int c = 0; c < w.truth.width; ++c) {
      const Eigen::Vector2d p = w.truth.cellCentre(c, r);
      const bool big = p.x() > 1.0 && p.x() < 2.0 && p.y() > 1.0 && p.y() < 1.5;
      const bool corner = (std::abs(p.x()) < 0.1 && std::abs(p.y()) < 0.1) ||
                          (std::abs(p.x() - 4.0) < 0.1 && std::abs(p.y() - 4.0) < 0.1);
      EXPECT_EQ(w.truth.at(c, r) == Cell::Occupied, big || corner) << c << ", " << r;
      occupied += w.truth.at(c, r) == Cell::Occupied;
    }
  EXPECT_EQ(occupied, 10 * 5 + 2 * 4);
}

TEST(World, RotatedBoxAgainstPointSampling) {
  // A box yawed 30 deg: every cell with a sample point strictly inside the rectangle is occupied;
  // every occupied cell has a sample inside (41 x 41 samples per cell, so slivers thinner than
  // 1/40 cell may differ: none here by construction of the tolerance).
  const std::string yaml =
      "name: r\nobjects:\n"
      "  - {type: box, id: 1, reflectance: 0.5, center_m: [1.03, 0.97, 0.5], size_m: [1.2, 0.5, 1.0], rpy_deg: [0, 0, 30]}\n"
      "  - {type: cylinder, id: 7, reflectance: 0.5, center_m: [2.5, 1.0, 0.5], axis: [0, 0, 1], radius_m: 0.33, length_m: 1.0}\n";
  WorldOptions o;
  o.cell_m = 0.1;
  const World w = worldFromScene(parseSceneYaml(yaml, "r.yaml"), o, "r.yaml");
  const double yaw = deg2rad(30.0), cy = std::cos(yaw), sy = std::sin(yaw);
  auto inside = [&](const Eigen::Vector2d& p) {
    const Eigen::Vector2d d = p - Eigen::Vector2d(1.03, 0.97);
    const double u = cy * d.x() + sy * d.y(), v = -sy * d.x() + cy * d.y();
    const bool box = std::abs(u) < 0.6 && std::abs(v) < 0.25;
    const bool cyl = (p - Eigen::Vector2d(2.5, 1.0)).norm() < 0.33;
    return box || cyl;
  };
  int mismatches = 0, occupied = 0;
  for (int r = 0; r < w.truth.height; ++r)
    for (int c = 0; c < w.truth.width; ++c) {
      bool any = false;
      const double x0 = w.truth.origin_m.x() + c * 0.1, y0 = w.truth.origin_m.y() + r * 0.1;
      for (int i = 1; i < 42 && !any; ++i)
        for (int j = 1; j < 42 && !any; ++j) any = inside({x0 + 0.1 * i / 42.0, y0 + 0.1 * j / 42.0});
      const bool occ = w.truth.at(c, r) == Cell::Occupied;
      occupied += occ;
      if (occ != any) ++mismatches;
    }
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(occupied, 60);
}

namespace {

/// Reference truth rule, one cell at a time, written apart from World.cpp: the open square meets
/// the object's footprint when they overlap by more than eps on each separating axis (a box's
/// rectangle) or the square comes nearer than the radius (a disc); the object must reach into
/// the open band by more than eps.
bool referenceMeets(const SceneObject& o, double x0, double y0, double x1, double y1, const WorldOptions& opt) {
  constexpr double eps = 1e-9;
  const Eigen::Vector3d c = o.T_world_object.translation();
  if (o.type == ShapeType::Box) {
    const double hz = o.size_m.z() / 2;
    if (c.z() + hz <= opt.band_z_min_m + eps || c.z() - hz >= opt.band_z_max_m - eps) return false;
    const double yaw = std::atan2(o.T_world_object.linear()(1, 0), o.T_world_object.linear()(0, 0));
    const Eigen::Vector2d u(std::cos(yaw), std::sin(yaw)), v(-std::sin(yaw), std::cos(yaw));
    const Eigen::Vector2d sq[4] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
    Eigen::Vector2d rect[4];
    for (int k = 0; k < 4; ++k)
      rect[k] = c.head<2>() + (k & 1 ? 1 : -1) * o.size_m.x() / 2 * u + (k & 2 ? 1 : -1) * o.size_m.y() / 2 * v;
    for (const Eigen::Vector2d& axis : {Eigen::Vector2d(1, 0), Eigen::Vector2d(0, 1), u, v}) {
      double s0 = 1e300, s1 = -1e300, r0 = 1e300, r1 = -1e300;
      for (const auto& p : sq) s0 = std::min(s0, axis.dot(p)), s1 = std::max(s1, axis.dot(p));
      for (const auto& p : rect) r0 = std::min(r0, axis.dot(p)), r1 = std::max(r1, axis.dot(p));
      if (std::min(s1, r1) - std::max(s0, r0) <= eps) return false;
    }
    return true;
  }
  double r2 = o.radius_m * o.radius_m;
  if (o.type == ShapeType::Cylinder) {
    if (c.z() + o.length_m / 2 <= opt.band_z_min_m + eps || c.z() - o.length_m / 2 >= opt.band_z_max_m - eps) return false;
  } else {  // sphere: its widest slice within the band
    const double dz = std::max({0.0, opt.band_z_min_m - c.z(), c.z() - opt.band_z_max_m});
    r2 -= dz * dz;
    if (r2 <= eps) return false;
  }
  const double dx = std::max({0.0, x0 - c.x(), c.x() - x1}), dy = std::max({0.0, y0 - c.y(), c.y() - y1});
  return dx * dx + dy * dy < r2 - eps;
}

}  // namespace

TEST(World, RowBisectionMarksTheCellsOfACellByCellTest) {
  // Seeded scenes of yawed boxes (thin, long, nearly axis-aligned, grid-aligned), cylinders and
  // spheres cut by the band: rasterizeScene (a bisection per row) against every cell tested.
  std::mt19937 rng(20261225);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  WorldOptions o;
  o.cell_m = 0.1;
  long long cells = 0, occupied = 0;
  for (int scene_no = 0; scene_no < 40; ++scene_no) {
    Scene sc;
    sc.name = "s" + std::to_string(scene_no);
    std::uint32_t id = 1;
    for (int k = 0; k < 12; ++k) {
      SceneObject b;
      b.id = id;
      const double pick = U(rng);
      const Eigen::Vector3d centre(8 * U(rng), 8 * U(rng), 0.3 + 0.8 * U(rng));
      b.T_world_object.translation() = centre;
      if (pick < 0.55) {
        b.type = ShapeType::Box;
        const int shape = k % 4;
        Eigen::Vector3d size(0.05 + 3 * U(rng), 0.05 + 3 * U(rng), 0.2 + U(rng));
        if (shape == 1) size.y() = 0.01 + 0.05 * U(rng);  // thinner than a cell
        if (shape == 2) size.x() = 6 + 4 * U(rng);         // long
        double yaw = 2 * M_PI * U(rng);
        if (shape == 3) {  // grid-aligned edges, or a yaw of a micro-degree
          yaw = U(rng) < 0.5 ? 0.0 : deg2rad(1e-6);
          b.T_world_object.translation().head<2>() = Eigen::Vector2d(std::round(centre.x() * 10) / 10,
                                                                     std::round(centre.y() * 10) / 10);
          size.head<2>() = Eigen::Vector2d(0.2 * std::ceil(5 * size.x()), 0.2 * std::ceil(5 * size.y()));
        }
        b.size_m = size;
        b.T_world_object.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      } else {
        b.type = pick < 0.8 ? ShapeType::Cylinder : ShapeType::Sphere;
        b.radius_m = 0.02 + 1.5 * U(rng);
        b.length_m = 0.2 + U(rng);
        if (b.type == ShapeType::Sphere) b.T_world_object.translation().z() = -0.5 + 2.5 * U(rng);
      }
      id = b.lastLabel() + 1;
      sc.objects.push_back(b);
    }
    const World w = worldFromScene(sc, o, sc.name);
    const Grid2D& g = w.truth;
    for (int r = 0; r < g.height; ++r)
      for (int c = 0; c < g.width; ++c) {
        const double x0 = g.origin_m.x() + c * g.resolution_m, y0 = g.origin_m.y() + r * g.resolution_m;
        bool want = false;
        for (const auto& ob : w.scene.objects)
          if (ob.type != ShapeType::Plane && referenceMeets(ob, x0, y0, x0 + g.resolution_m, y0 + g.resolution_m, o)) want = true;
        ASSERT_EQ(g.at(c, r) == Cell::Occupied, want) << sc.name << " cell " << c << ", " << r;
        occupied += want;
        ++cells;
      }
  }
  EXPECT_GT(occupied, cells / 5);  // the scenes are not empty...
  EXPECT_LT(occupied, cells * 4 / 5);  // ...nor full
}

TEST(World, KilometreBoxIsRasterizedRowByRow) {
  // 999.9 m x 0.9 m at 0.25 m cells: 4000 x 4 cells, all occupied, and nothing else; the same box
  // yawed 90 deg gives the transposed grid.
  WorldOptions o;
  o.cell_m = 0.25;
  for (const double yaw_deg : {0.0, 90.0}) {
    const std::string yaml = "name: k\nobjects:\n  - {type: box, id: 1, reflectance: 0.5, center_m: [500, 0.5, 0.5], "
                             "size_m: [999.9, 0.9, 1.0], rpy_deg: [0, 0, " + std::to_string(yaw_deg) + "]}\n";
    const World w = worldFromScene(parseSceneYaml(yaml, "k.yaml"), o, "k.yaml");
    const bool turned = yaw_deg != 0.0;
    EXPECT_EQ(w.truth.width, turned ? 4 : 4000);
    EXPECT_EQ(w.truth.height, turned ? 4000 : 4);
    long long occ = 0;
    for (const Cell cell : w.truth.cells) occ += cell == Cell::Occupied;
    EXPECT_EQ(occ, 16000) << yaw_deg;
  }
}

TEST(World, SceneErrorsNameTheObject) {
  WorldOptions o;
  expectConfigError(
      [&] {
        worldFromScene(parseSceneYaml("name: x\nobjects:\n  - {type: box, id: 1, reflectance: 0.5, center_m: [0, 0, 0.5], "
                                      "size_m: [1, 1, 1], rpy_deg: [10, 0, 0]}\n",
                                      "x.yaml"),
                       o, "x.yaml");
      },
      "x.yaml:3");
  expectConfigError(
      [&] {
        worldFromScene(parseSceneYaml("name: x\nobjects:\n  - {type: plane, id: 1, reflectance: 0.5, point_m: [1, 0, 0], "
                                      "normal: [1, 0, 0]}\n  - {type: box, id: 2, reflectance: 0.5, center_m: [0, 0, 0.5], "
                                      "size_m: [1, 1, 1]}\n",
                                      "x.yaml"),
                       o, "x.yaml");
      },
      "horizontal floors");
}

TEST(World, RosMapIsExtrudedAndUpsampled) {
  Grid2D g(6, 4, 0.1, Cell::Empty);
  g.origin_m = Eigen::Vector2d(1.0, -2.0);
  for (int c = 0; c < 6; ++c) g.at(c, 0) = Cell::Occupied;  // one run
  g.at(1, 2) = g.at(2, 2) = Cell::Occupied;                // another run
  g.at(4, 2) = Cell::Unknown;                              // unknown counts as blocked
  const std::string yaml = tmpPath("map.yaml");
  writeRosMap(yaml, g);
  WorldOptions o;
  o.cell_m = 0.05;
  const World w = loadWorld(yaml, o);
  EXPECT_EQ(w.source, WorldSource::RosMap);
  ASSERT_EQ(w.truth.width, 12);
  ASSERT_EQ(w.truth.height, 8);
  EXPECT_NEAR(w.truth.origin_m.x(), 1.0, 1e-9);
  EXPECT_NEAR(w.truth.origin_m.y(), -2.0, 1e-9);
  for (int r = 0; r < 8; ++r)
    for (int c = 0; c < 12; ++c) EXPECT_EQ(w.truth.at(c, r) == Cell::Occupied, g.at(c / 2, r / 2) != Cell::Empty) << c << "," << r;
  // Floor + one box per run of blocked cells: row 0 (one run), row 2 (cells 1-2, cell 4).
  ASSERT_EQ(w.scene.objects.size(), 4u);
  EXPECT_EQ(w.scene.objects[0].type, ShapeType::Plane);
  EXPECT_NEAR(w.scene.objects[1].size_m.x(), 0.6, 1e-12);
  EXPECT_NEAR(w.scene.objects[2].size_m.x(), 0.2, 1e-12);
  EXPECT_NEAR(w.scene.objects[2].T_world_object.translation().x(), 1.2, 1e-12);
  EXPECT_NEAR(w.scene.objects[2].T_world_object.translation().y(), -1.75, 1e-12);
  // A cell that is not a whole multiple of the map's.
  o.cell_m = 0.03;
  expectConfigError([&] { loadWorld(yaml, o); }, "whole multiple");
  std::remove(yaml.c_str());
  std::remove(tmpPath("map.pgm").c_str());
}

TEST(World, MovingAiMapAndCellIndices) {
  const std::string path = tmpPath("m.map");
  writeText(path, "type octile\nheight 3\nwidth 4\nmap\n@@@@\n@.G@\n@T.@\n");
  WorldOptions o;
  o.cell_m = 0.25;
  o.map_cell_m = 0.5;
  const World w = loadWorld(path, o);
  EXPECT_EQ(w.source, WorldSource::MovingAi);
  ASSERT_EQ(w.truth.width, 8);
  ASSERT_EQ(w.truth.height, 6);
  // MovingAI (x = 1, y = 1 from the top) is passable: grid row 3 - 1 - 1 = 1.
  const Eigen::Vector2i g = movingAiToGrid(1, 1, 3);
  EXPECT_EQ(w.map.at(g.x(), g.y()), Cell::Empty);
  EXPECT_EQ(w.map.at(1, 0), Cell::Occupied);  // 'T' (tree) is blocked
  const Eigen::Vector2d p = w.mapCellCentre(g.x(), g.y());
  EXPECT_NEAR(p.x(), 0.75, 1e-12);
  EXPECT_NEAR(p.y(), 0.75, 1e-12);
  EXPECT_EQ(w.truth.at(w.truth.cellOf(p).x(), w.truth.cellOf(p).y()), Cell::Empty);
  EXPECT_THROW(w.mapCellCentre(4, 0), InputError);
  // Malformed: a row too short, a missing 'map' line.
  writeText(path, "type octile\nheight 3\nwidth 4\nmap\n@@@@\n@.@\n@..@\n");
  EXPECT_THROW(loadWorld(path, o), FormatError);
  writeText(path, "type octile\nheight 3\nwidth 4\n@@@@\n@..@\n@..@\n");
  EXPECT_THROW(loadWorld(path, o), FormatError);
  std::remove(path.c_str());
}

TEST(World, WorldYamlWrapperAndErrors) {
  WorldOptions o;
  const World w = loadWorld(srcPath("configs/worlds/corner.yaml"), o);
  EXPECT_EQ(w.name, "corner");
  ASSERT_TRUE(w.start_m && w.goal_m && w.start_yaw_rad);
  EXPECT_NEAR(*w.start_yaw_rad, deg2rad(90.0), 1e-12);
  EXPECT_NEAR(w.start_m->x(), 1.0, 1e-12);
  // The corridor's inner corner at (2.0, 4.4): free on the corridor side, wall beside it.
  EXPECT_EQ(w.truth.at(w.truth.cellOf({1.9, 4.5}).x(), w.truth.cellOf({1.9, 4.5}).y()), Cell::Empty);
  EXPECT_EQ(w.truth.at(w.truth.cellOf({2.1, 4.3}).x(), w.truth.cellOf({2.1, 4.3}).y()), Cell::Occupied);

  const std::string wrap = tmpPath("w.yaml");
  writeText(wrap, "world: " + srcPath("configs/worlds/corner.scene.yaml") + "\nstart_m: [1, 1]\nspeed: 3\n");
  expectConfigError([&] { loadWorld(wrap, o); }, "speed");
  writeText(wrap, "world: does-not-exist.yaml\n");
  EXPECT_THROW(loadWorld(wrap, o), InputError);
  writeText(wrap, "world: x.yaml\nstart_m: [1]\n");
  expectConfigError([&] { loadWorld(wrap, o); }, "start_m");
  writeText(wrap, "just: a map\n");
  EXPECT_THROW(loadWorld(wrap, o), FormatError);
  // Two wrappers naming each other.
  const std::string other = tmpPath("w2.yaml");
  writeText(wrap, "world: " + other + "\n");
  writeText(other, "world: " + wrap + "\n");
  expectConfigError([&] { loadWorld(wrap, o); }, "nest");
  std::remove(other.c_str());
  std::remove(wrap.c_str());
}

TEST(World, RandomWorldsAreSeededAndConnected) {
  RandomWorldConfig rc;
  WorldOptions o;
  const World a = randomWorld(7, rc, o), b = randomWorld(7, rc, o), c = randomWorld(8, rc, o);
  EXPECT_EQ(a.truth.cells, b.truth.cells);
  EXPECT_NE(a.truth.cells, c.truth.cells);
  ASSERT_TRUE(a.start_m && a.goal_m);
  EXPECT_GE((*a.goal_m - *a.start_m).norm(), rc.min_start_goal_m);
  // Nothing within clear_start_m of the start.
  for (int r = 0; r < a.truth.height; ++r)
    for (int col = 0; col < a.truth.width; ++col)
      if (a.truth.at(col, r) == Cell::Occupied) {
        EXPECT_GT((a.truth.cellCentre(col, r) - *a.start_m).norm(), rc.clear_start_m - 0.1);
      }
}
