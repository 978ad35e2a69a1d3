// Scene parsing, built-in scenes and the exact ray-primitive intersections, against hand
// computations.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <set>
#include <string>

#include "core/Error.hpp"
#include "core/Geometry.hpp"
#include "sim/Scene.hpp"

using namespace rangenav;

namespace {

const std::string kSource = RANGENAV_SOURCE_DIR;

/// One object parsed from a one-line YAML map (also exercises the parser).
SceneObject one(const std::string& object_yaml) {
  const Scene s = parseSceneYaml("name: t\nobjects:\n  - " + object_yaml + "\n", "one.yaml");
  EXPECT_EQ(s.objects.size(), 1u);
  return s.objects.at(0);
}

RayHit hitOf(const SceneObject& o, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) {
  RayHit h;
  EXPECT_TRUE(intersect(o, origin, dir.normalized(), h)) << "expected a hit";
  return h;
}

bool misses(const SceneObject& o, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) {
  RayHit h;
  return !intersect(o, origin, dir.normalized(), h);
}

/// Message of the ConfigError thrown by parsing `yaml` (fails the test if none is thrown).
std::string configErrorOf(const std::string& yaml, const std::string& where = "bad.yaml") {
  try {
    parseSceneYaml(yaml, where);
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no ConfigError for:\n" << yaml;
  return "";
}

const Eigen::Vector3d kO = Eigen::Vector3d::Zero();
const Eigen::Vector3d kZ = Eigen::Vector3d::UnitZ();

}  // namespace

// ---------------------------------------------------------------------------------------------
// Intersections

TEST(Intersect, Plane) {
  const SceneObject p = one("{type: plane, id: 3, reflectance: 0.5, point_m: [7, -2, 3], normal: [0, 0, -2]}");
  RayHit h = hitOf(p, kO, Eigen::Vector3d(1, 0, 1));
  EXPECT_NEAR(h.t, 3.0 * std::sqrt(2.0), 1e-12);
  EXPECT_EQ(h.label, 3u);
  EXPECT_NEAR(std::fabs(h.normal.z()), 1.0, 1e-15);
  EXPECT_DOUBLE_EQ(h.reflectance, 0.5);
  EXPECT_TRUE(misses(p, kO, Eigen::Vector3d(1, 0, 0)));   // parallel
  EXPECT_TRUE(misses(p, kO, Eigen::Vector3d(0, 0, -1)));  // behind
  // Two-sided: from beyond the plane, looking back.
  EXPECT_NEAR(hitOf(p, Eigen::Vector3d(0, 0, 10), -kZ).t, 7.0, 1e-12);
}

TEST(Intersect, Sphere) {
  const SceneObject s = one("{type: sphere, id: 20, reflectance: 0.5, center_m: [0, 0, 5], radius_m: 1.0}");
  RayHit h = hitOf(s, kO, kZ);
  EXPECT_NEAR(h.t, 4.0, 1e-12);
  EXPECT_NEAR(h.normal.z(), -1.0, 1e-12);
  EXPECT_NEAR(hitOf(s, Eigen::Vector3d(0.6, 0, 0), kZ).t, 5.0 - 0.8, 1e-12);
  EXPECT_NEAR(hitOf(s, Eigen::Vector3d(0, 0, 5), kZ).t, 1.0, 1e-12);  // from inside: the far side
  EXPECT_TRUE(misses(s, Eigen::Vector3d(1.01, 0, 0), kZ));
  EXPECT_TRUE(misses(s, kO, -kZ));
  // Oblique: ray from the origin at angle a to the centre direction: t = 5 cos a - sqrt(1 - 25 sin^2 a).
  const double a = 0.1;
  EXPECT_NEAR(hitOf(s, kO, Eigen::Vector3d(std::sin(a), 0, std::cos(a))).t,
              5 * std::cos(a) - std::sqrt(1 - 25 * std::sin(a) * std::sin(a)), 1e-12);
}

TEST(Intersect, CylinderSideAndCaps) {
  const SceneObject c = one(
      "{type: cylinder, id: 30, reflectance: 0.5, center_m: [0, 0, 4], axis: [0, 3, 0], radius_m: 0.5, length_m: 2.0}");
  RayHit h = hitOf(c, kO, kZ);
  EXPECT_NEAR(h.t, 3.5, 1e-12);
  EXPECT_EQ(h.label, 30u);
  EXPECT_NEAR(h.normal.z(), -1.0, 1e-12);
  // Slanted onto the side: at z = 3.5 the ray is at y = 0.7 (inside |y| <= 1).
  EXPECT_NEAR(hitOf(c, kO, Eigen::Vector3d(0, 0.2, 1)).t, 3.5 * std::sqrt(1.04), 1e-12);
  // Along the axis from below: the cap at -axis (y = -1) is label 32; from above +axis is 31.
  h = hitOf(c, Eigen::Vector3d(0, -5, 4), Eigen::Vector3d(0, 1, 0));
  EXPECT_NEAR(h.t, 4.0, 1e-12);
  EXPECT_EQ(h.label, 32u);
  h = hitOf(c, Eigen::Vector3d(0, 5, 4), Eigen::Vector3d(0, -1, 0));
  EXPECT_NEAR(h.t, 4.0, 1e-12);
  EXPECT_EQ(h.label, 31u);
  EXPECT_NEAR(h.normal.y(), 1.0, 1e-12);
  // Oblique onto the top cap: reaches y = 1 after 2 units of y, at z = 4.0.
  h = hitOf(c, Eigen::Vector3d(0, 3, 3.6), Eigen::Vector3d(0, -1, 0.2));
  EXPECT_NEAR(h.t, 2.0 * std::sqrt(1.04), 1e-12);
  EXPECT_EQ(h.label, 31u);
  // Passing above the top and beyond the radius: misses.
  EXPECT_TRUE(misses(c, kO, Eigen::Vector3d(0, 1.5, 3.5)));
  EXPECT_TRUE(misses(c, Eigen::Vector3d(0.51, 0, 0), kZ));
  // From inside: exits through the side.
  EXPECT_NEAR(hitOf(c, Eigen::Vector3d(0, 0, 4), kZ).t, 0.5, 1e-12);
}

TEST(Intersect, Disc) {
  const SceneObject d = one("{type: disc, id: 40, reflectance: 0.95, center_m: [0, 0, 3], normal: [0, 0, 1], radius_m: 0.1}");
  EXPECT_NEAR(hitOf(d, kO, kZ).t, 3.0, 1e-12);
  EXPECT_NEAR(hitOf(d, Eigen::Vector3d(0.05, 0, 0), kZ).t, 3.0, 1e-12);
  EXPECT_TRUE(misses(d, Eigen::Vector3d(0.11, 0, 0), kZ));
  EXPECT_NEAR(hitOf(d, kO, Eigen::Vector3d(0.03, 0, 1)).t, 3.0 * std::sqrt(1.0009), 1e-12);
  EXPECT_TRUE(misses(d, kO, Eigen::Vector3d(0.034, 0, 1)));  // x = 0.102 at z = 3
  EXPECT_EQ(hitOf(d, kO, kZ).label, 40u);
}

TEST(Intersect, AxisAlignedBoxFaces) {
  const SceneObject b = one("{type: box, id: 10, reflectance: 0.6, center_m: [0, 0, 5], size_m: [1, 2, 3]}");
  struct Case {
    Eigen::Vector3d o, d;
    double t;
    std::uint32_t label;
  };
  const Case cases[] = {
      {kO, kZ, 3.5, 15},                                             // -z face
      {Eigen::Vector3d(0, 0, 10), -kZ, 3.5, 14},                     // +z face
      {Eigen::Vector3d(5, 0, 5), Eigen::Vector3d(-1, 0, 0), 4.5, 10},  // +x
      {Eigen::Vector3d(-5, 0, 5), Eigen::Vector3d(1, 0, 0), 4.5, 11},  // -x
      {Eigen::Vector3d(0, 5, 5), Eigen::Vector3d(0, -1, 0), 4.0, 12},  // +y
      {Eigen::Vector3d(0, -5, 5), Eigen::Vector3d(0, 1, 0), 4.0, 13},  // -y
      {Eigen::Vector3d(0, 0, 5), Eigen::Vector3d(0, 1, 0), 1.0, 12},   // from inside: exit face
  };
  for (const auto& c : cases) {
    const RayHit h = hitOf(b, c.o, c.d);
    EXPECT_NEAR(h.t, c.t, 1e-12) << c.label;
    EXPECT_EQ(h.label, c.label);
    EXPECT_NEAR(std::fabs(h.normal.dot(c.d)), 1.0, 1e-12);
  }
  EXPECT_TRUE(misses(b, Eigen::Vector3d(0.6, 0, 0), kZ));
  EXPECT_TRUE(misses(b, kO, -kZ));
}

TEST(Intersect, RotatedBox) {
  // Yawed 45 deg about y: the +x face's outward normal is (s, 0, -s), the -z face's (-s, 0, -s),
  // s = 1/sqrt(2). The +x face is the plane s x - s (z - 5) = 1, i.e. z = 5 + x - sqrt(2).
  const SceneObject b = one("{type: box, id: 10, reflectance: 0.6, center_m: [0, 0, 5], size_m: [2, 2, 2], rpy_deg: [0, 45, 0]}");
  RayHit h = hitOf(b, Eigen::Vector3d(0.2, 0, 0), kZ);
  EXPECT_NEAR(h.t, 5 + 0.2 - std::sqrt(2.0), 1e-12);
  EXPECT_EQ(h.label, 10u);
  EXPECT_NEAR(h.normal.x(), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(h.normal.z(), -std::sqrt(0.5), 1e-12);
  h = hitOf(b, Eigen::Vector3d(-0.2, 0, 0), kZ);
  EXPECT_NEAR(h.t, 5 + 0.2 - std::sqrt(2.0), 1e-12);
  EXPECT_EQ(h.label, 15u);
}

TEST(Intersect, CastRayTakesTheNearest) {
  const Scene s = parseSceneYaml(
      "name: t\nobjects:\n"
      "  - {type: plane, id: 1, reflectance: 0.5, point_m: [0, 0, 5], normal: [0, 0, 1]}\n"
      "  - {type: sphere, id: 2, reflectance: 0.4, center_m: [0, 0, 3], radius_m: 0.5}\n"
      "  - {type: disc, id: 3, reflectance: 0.9, center_m: [0, 0, 4], normal: [0, 0, 1], radius_m: 0.1}\n",
      "t.yaml");
  RayHit h;
  ASSERT_TRUE(castRay(s.objects, kO, kZ, h));
  EXPECT_EQ(h.label, 2u);
  EXPECT_NEAR(h.t, 2.5, 1e-12);
  EXPECT_DOUBLE_EQ(h.reflectance, 0.4);
  ASSERT_TRUE(castRay(s.objects, Eigen::Vector3d(0, 0, 3.6), kZ, h));  // past the sphere
  EXPECT_EQ(h.label, 3u);
  EXPECT_NEAR(h.t, 0.4, 1e-12);
  ASSERT_TRUE(castRay(s.objects, Eigen::Vector3d(0.2, 0, 3.6), kZ, h));
  EXPECT_EQ(h.label, 1u);
  EXPECT_FALSE(castRay(s.objects, Eigen::Vector3d(0.2, 0, 6), kZ, h));
}

// ---------------------------------------------------------------------------------------------
// Parsing

TEST(SceneYaml, ParsesEveryFieldAndTheSensorPose) {
  const Scene s = parseSceneYaml(
      "name: demo\n"
      "sensor:\n"
      "  position_m: [1, 2, 3]\n"
      "  rpy_deg: [10, 20, 30]\n"
      "objects:\n"
      "  - {type: plane, id: 1, reflectance: 0.5, point_m: [0, -1.2, 0], normal: [0, 1, 0]}\n"
      "  - {type: box, id: 10, reflectance: 0.6, center_m: [1, 0, 4], size_m: [0.5, 0.6, 0.7], rpy_deg: [0, 0, 90]}\n"
      "  - {type: sphere, id: 20, reflectance: 0.5, center_m: [0, 1, 5], radius_m: 0.3}\n"
      "  - {type: cylinder, id: 30, reflectance: 0.5, center_m: [0, 0, 6], axis: [0, 2, 0], radius_m: 0.2, length_m: 1.0}\n"
      "  - {type: disc, id: 40, reflectance: 0.95, center_m: [0, 0, 7], normal: [0, 0, -3], radius_m: 0.02}\n",
      "demo.yaml");
  EXPECT_EQ(s.name, "demo");
  ASSERT_EQ(s.objects.size(), 5u);
  // R = Rz(30) Ry(20) Rx(10), written out by hand.
  const double r = deg2rad(10), p = deg2rad(20), y = deg2rad(30);
  Eigen::Matrix3d Rx, Ry, Rz;
  Rx << 1, 0, 0, 0, std::cos(r), -std::sin(r), 0, std::sin(r), std::cos(r);
  Ry << std::cos(p), 0, std::sin(p), 0, 1, 0, -std::sin(p), 0, std::cos(p);
  Rz << std::cos(y), -std::sin(y), 0, std::sin(y), std::cos(y), 0, 0, 0, 1;
  EXPECT_TRUE(s.T_world_sensor.linear().isApprox(Rz * Ry * Rx, 1e-14));
  EXPECT_TRUE(s.T_world_sensor.translation().isApprox(Eigen::Vector3d(1, 2, 3)));
  const auto& plane = s.objects[0];
  EXPECT_EQ(plane.type, ShapeType::Plane);
  EXPECT_TRUE(plane.T_world_object.linear().col(2).isApprox(Eigen::Vector3d(0, 1, 0)));
  EXPECT_EQ(plane.line, 6);
  const auto& box = s.objects[1];
  EXPECT_EQ(box.type, ShapeType::Box);
  EXPECT_EQ(box.labelCount(), 6u);
  EXPECT_EQ(box.lastLabel(), 15u);
  EXPECT_TRUE(box.size_m.isApprox(Eigen::Vector3d(0.5, 0.6, 0.7)));
  EXPECT_TRUE(box.T_world_object.linear().col(0).isApprox(Eigen::Vector3d(0, 1, 0), 1e-14));  // yaw 90
  EXPECT_DOUBLE_EQ(s.objects[2].radius_m, 0.3);
  EXPECT_EQ(s.objects[3].labelCount(), 3u);
  EXPECT_DOUBLE_EQ(s.objects[3].length_m, 1.0);
  EXPECT_TRUE(s.objects[3].T_world_object.linear().col(2).isApprox(Eigen::Vector3d(0, 1, 0)));
  EXPECT_TRUE(s.objects[4].T_world_object.linear().col(2).isApprox(Eigen::Vector3d(0, 0, -1)));
  EXPECT_TRUE(s.objectOfLabel(13) == &s.objects[1]);
  EXPECT_TRUE(s.objectOfLabel(32) == &s.objects[3]);
  EXPECT_TRUE(s.objectOfLabel(16) == nullptr);
}

TEST(SceneYaml, SensorDefaultsToIdentity) {
  const Scene s = parseSceneYaml("name: x\nobjects:\n  - {type: sphere, id: 1, reflectance: 0, center_m: [0, 0, 5], radius_m: 1}\n", "x");
  EXPECT_TRUE(s.T_world_sensor.matrix().isIdentity(0.0));
}

TEST(SceneYaml, BadScenesNameFileLineAndKey) {
  const std::string head = "name: bad\nobjects:\n";
  struct Case {
    std::string yaml;
    std::string must_contain1, must_contain2;
  };
  const Case cases[] = {
      {head + "  - {type: plane, id: 1, reflectance: 0.5, point_m: [0, 0, 5], normal: [0, 0, 1], colour: red}\n",
       "bad.yaml:3", "colour"},
      {head + "  - {type: cone, id: 1, reflectance: 0.5}\n", "bad.yaml:3", "cone"},
      {head + "  - {type: sphere, id: 1, reflectance: 0.5, center_m: [0, 0, 5], radius_m: 0}\n", "bad.yaml:3",
       "radius_m"},
      {head + "  - {type: disc, id: 1, reflectance: 0.5, center_m: [0, 0, 5], normal: [0, 0, 1], radius_m: -0.1}\n",
       "bad.yaml:3", "radius_m"},
      {head + "  - {type: plane, id: 1, reflectance: 0.5, point_m: [0, 0, 5], normal: [0, 0, 0]}\n", "bad.yaml:3",
       "normal"},
      {head + "  - {type: cylinder, id: 1, reflectance: 0.5, center_m: [0, 0, 5], axis: [0, 0, 0], radius_m: 1, length_m: 1}\n",
       "bad.yaml:3", "axis"},
      {head + "  - {type: cylinder, id: 1, reflectance: 0.5, center_m: [0, 0, 5], axis: [0, 0, 1], radius_m: 1, length_m: 0}\n",
       "bad.yaml:3", "length_m"},
      {head + "  - {type: plane, id: 1, reflectance: 1.5, point_m: [0, 0, 5], normal: [0, 0, 1]}\n", "bad.yaml:3",
       "reflectance"},
      {head + "  - {type: plane, id: 1, reflectance: -0.1, point_m: [0, 0, 5], normal: [0, 0, 1]}\n", "bad.yaml:3",
       "reflectance"},
      {head + "  - {type: box, id: 1, reflectance: 0.5, center_m: [0, 0, 5], size_m: [1, 0, 1]}\n", "bad.yaml:3",
       "size_m"},
      {head + "  - {type: plane, id: 0, reflectance: 0.5, point_m: [0, 0, 5], normal: [0, 0, 1]}\n", "bad.yaml:3", "id"},
      {head + "  - {type: plane, reflectance: 0.5, point_m: [0, 0, 5], normal: [0, 0, 1]}\n", "bad.yaml:3", "'id'"},
      {head + "  - {type: sphere, id: 1, reflectance: 0.5, center_m: [0, 5], radius_m: 1}\n", "bad.yaml:3", "center_m"},
      // Duplicate id, and a plane inside a box's label range 10..15.
      {head + "  - {type: plane, id: 1, reflectance: 0.5, point_m: [0, 0, 5], normal: [0, 0, 1]}\n" +
           "  - {type: sphere, id: 1, reflectance: 0.5, center_m: [0, 0, 5], radius_m: 1}\n",
       "bad.yaml:4", "id"},
      {head + "  - {type: box, id: 10, reflectance: 0.5, center_m: [0, 0, 5], size_m: [1, 1, 1]}\n" +
           "  - {type: plane, id: 12, reflectance: 0.5, point_m: [0, 0, 5], normal: [0, 0, 1]}\n",
       "bad.yaml:4", "10..15"},
      {head + "  - {type: plane, id: 31, reflectance: 0.5, point_m: [0, 0, 5], normal: [0, 0, 1]}\n" +
           "  - {type: cylinder, id: 30, reflectance: 0.5, center_m: [0, 0, 5], axis: [0, 0, 1], radius_m: 1, length_m: 1}\n",
       "bad.yaml:4", "30..32"},
      {"name: bad\nflavour: x\nobjects:\n  - {type: sphere, id: 1, reflectance: 0.5, center_m: [0, 0, 5], radius_m: 1}\n",
       "bad.yaml:2", "flavour"},
      {"name: bad\nsensor: {position_m: [0, 0, 0], yaw_deg: 3}\nobjects:\n  - {type: sphere, id: 1, reflectance: 0.5, center_m: [0, 0, 5], radius_m: 1}\n",
       "bad.yaml:2", "yaw_deg"},
      {"name: bad\nobjects: []\n", "bad.yaml:2", "objects"},
      {"name: bad\n", "bad.yaml", "objects"},
      {"name: bad\nobjects: [\n", "bad.yaml", "syntax"},
  };
  for (const auto& c : cases) {
    const std::string msg = configErrorOf(c.yaml);
    EXPECT_NE(msg.find(c.must_contain1), std::string::npos) << msg << "\n--- for:\n" << c.yaml;
    EXPECT_NE(msg.find(c.must_contain2), std::string::npos) << msg << "\n--- for:\n" << c.yaml;
  }
}

TEST(SceneYaml, MissingFileAndDirectoryNameThePath) {
  const std::string missing = kSource + "/configs/scenes/no-such-scene.yaml";
  try {
    loadScene(missing);
    FAIL() << "no error for a missing file";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  const std::string dir = kSource + "/configs/scenes";
  try {
    loadScene(dir);
    FAIL() << "no error for a directory";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(dir), std::string::npos) << e.what();
  }
}

TEST(SceneYaml, BadFileNamesItself) {
  const std::string path = ::testing::TempDir() + "rangenav_bad_scene.yaml";
  std::FILE* f = std::fopen(path.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs("name: bad\nobjects:\n  - {type: sphere, id: 1, reflectance: 0.5, center_m: [0, 0, 5], radius_m: 1}\n"
             "  - {type: sphere, id: 2, reflectance: 0.5, center_m: [0, 0, 5], radius: 1}\n",
             f);
  std::fclose(f);
  try {
    loadScene(path);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path + ":4"), std::string::npos) << msg;
    EXPECT_NE(msg.find("radius"), std::string::npos) << msg;
  }
  std::remove(path.c_str());
}

// ---------------------------------------------------------------------------------------------
// Built-in scenes

TEST(BuiltinScenes, NamesAndEmbeddedTextEqualTheFiles) {
  const std::vector<std::string> expected{"calibration-room", "flat-target", "target-board", "validation-boxes"};
  EXPECT_EQ(builtinSceneNames(), expected);
  for (const auto& name : expected) {
    const std::string file = kSource + "/configs/scenes/" + name + ".yaml";
    const Scene from_name = loadScene(name);
    const Scene from_file = loadScene(file);
    EXPECT_TRUE(from_name == from_file) << name;
    EXPECT_EQ(from_name.name, name);
    EXPECT_FALSE(from_name.objects.empty());
  }
  EXPECT_THROW(builtinSceneYaml("no-such-scene"), ConfigError);
}

TEST(BuiltinScenes, FlatTargetAtAnyDistance) {
  const Scene def = loadScene("flat-target");
  EXPECT_TRUE(flatTargetScene(2.5) == def);
  ASSERT_EQ(def.objects.size(), 1u);
  // Perpendicular to the scanner z axis.
  const Eigen::Vector3d n = def.T_world_sensor.linear().transpose() * def.objects[0].T_world_object.linear().col(2);
  EXPECT_NEAR(std::fabs(n.z()), 1.0, 1e-15);
  for (double d : {1.0, 3.5, 9.0}) {
    const auto planes = flatTargetScene(d).planarSurfacesInSensorFrame();
    ASSERT_EQ(planes.size(), 1u);
    EXPECT_NEAR(std::fabs(planes[0].second.d), d, 1e-12);
    EXPECT_NEAR(std::fabs(planes[0].second.normal.z()), 1.0, 1e-15);
  }
  const Scene s = loadScene("flat-target:3.5");
  EXPECT_NEAR(s.objects[0].T_world_object.translation().z(), 3.5, 1e-15);
  EXPECT_THROW(loadScene("flat-target:abc"), ConfigError);
  EXPECT_THROW(loadScene("flat-target:"), ConfigError);
  EXPECT_THROW(loadScene("flat-target:2.5m"), ConfigError);
  EXPECT_THROW(flatTargetScene(0.0), ConfigError);
  EXPECT_THROW(flatTargetScene(-1.0), ConfigError);
}

TEST(BuiltinScenes, TargetBoardHasManyDiscsAtSeveralDepths) {
  const Scene s = loadScene("target-board");
  int discs = 0;
  std::set<double> depths;
  std::uint32_t next_id = 101;
  for (const auto& o : s.objects) {
    if (o.type == ShapeType::Plane) {
      EXPECT_NEAR(o.reflectance, 0.2, 1e-12);
      EXPECT_NEAR(o.T_world_object.translation().z(), 5.0, 0.5);
    }
    if (o.type != ShapeType::Disc) continue;
    ++discs;
    EXPECT_EQ(o.id, next_id++);
    EXPECT_DOUBLE_EQ(o.reflectance, 0.95);
    EXPECT_GE(o.radius_m, 0.02);
    EXPECT_LE(o.radius_m, 0.03);
    depths.insert(o.T_world_object.translation().z());
  }
  EXPECT_GE(discs, 25);
  EXPECT_GE(depths.size(), 3u);
}

TEST(BuiltinScenes, CalibrationRoomHasTheDocumentedAngles) {
  const Scene s = loadScene("calibration-room");
  std::map<std::uint32_t, Plane> pl;
  for (const auto& [label, plane] : s.planarSurfacesInSensorFrame()) pl[label] = plane;
  auto angle = [&](std::uint32_t a, std::uint32_t b) {
    return rad2deg(segcompAngle(pl.at(a).normal, pl.at(b).normal));
  };
  EXPECT_NEAR(angle(1, 2), 90, 1e-9);
  EXPECT_NEAR(angle(1, 3), 90, 1e-9);
  EXPECT_NEAR(angle(1, 4), 90, 1e-9);
  EXPECT_NEAR(angle(2, 3), 90, 1e-9);
  EXPECT_NEAR(angle(2, 4), 90, 1e-9);
  EXPECT_NEAR(angle(3, 4), 0, 1e-6);
  EXPECT_NEAR(angle(14, 2), 30, 1e-9);
  EXPECT_NEAR(angle(15, 2), 30, 1e-9);
  EXPECT_NEAR(angle(10, 2), 60, 1e-9);
  EXPECT_NEAR(angle(12, 1), 0, 1e-6);
  EXPECT_NEAR(angle(10, 1), 90, 1e-9);
  for (std::uint32_t f : {20u, 21u, 24u, 25u}) EXPECT_NEAR(angle(f, 2), 45, 1e-9) << f;
  EXPECT_NEAR(angle(22, 1), 0, 1e-6);
  EXPECT_NEAR(angle(14, 25), 15, 1e-9);
  // Boxes stand on the floor: the -y face lies in the floor plane.
  EXPECT_NEAR(std::fabs(pl.at(13).d) - std::fabs(pl.at(1).d), 0.0, 1e-12);
  EXPECT_NEAR(std::fabs(pl.at(23).d) - std::fabs(pl.at(1).d), 0.0, 1e-12);
}

TEST(Scene, PlanarSurfacesInSensorFrameOfAPosedBox) {
  Scene s = parseSceneYaml(
      "name: t\nsensor: {position_m: [0.3, -0.2, 0.5], rpy_deg: [5, -10, 20]}\nobjects:\n"
      "  - {type: box, id: 10, reflectance: 0.5, center_m: [1, 0.5, 4], size_m: [0.4, 0.6, 0.8], rpy_deg: [15, 30, -40]}\n"
      "  - {type: cylinder, id: 30, reflectance: 0.5, center_m: [0, 0, 6], axis: [1, 1, 0], radius_m: 0.2, length_m: 1.0}\n"
      "  - {type: sphere, id: 50, reflectance: 0.5, center_m: [0, 0, 6], radius_m: 0.2}\n",
      "t.yaml");
  const auto planes = s.planarSurfacesInSensorFrame();
  ASSERT_EQ(planes.size(), 8u);  // 6 faces + 2 caps, no sphere
  const Eigen::Isometry3d T_sw = s.T_world_sensor.inverse();
  const Eigen::Matrix3d R = rotationFromRpy(deg2rad(15), deg2rad(30), deg2rad(-40));
  const Eigen::Vector3d c(1, 0.5, 4), half(0.2, 0.3, 0.4);
  for (int i = 0; i < 6; ++i) {
    const int axis = i / 2;
    const double sign = i % 2 == 0 ? 1.0 : -1.0;
    const Eigen::Vector3d face_centre_w = c + sign * half[axis] * R.col(axis);
    const Eigen::Vector3d corner_w = face_centre_w + half[(axis + 1) % 3] * R.col((axis + 1) % 3) +
                                     half[(axis + 2) % 3] * R.col((axis + 2) % 3);
    EXPECT_EQ(planes[i].first, 10u + i);
    const Plane& p = planes[i].second;
    EXPECT_NEAR(p.distance(T_sw * face_centre_w), 0.0, 1e-12);
    EXPECT_NEAR(p.distance(T_sw * corner_w), 0.0, 1e-12);
    EXPECT_LT(p.distance(T_sw * c), 0.0);  // outward normal
  }
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 1, 0).normalized();
  EXPECT_EQ(planes[6].first, 31u);
  EXPECT_NEAR(planes[6].second.distance(T_sw * (Eigen::Vector3d(0, 0, 6) + 0.5 * axis)), 0.0, 1e-12);
  EXPECT_NEAR(planes[6].second.normal.dot(s.T_world_sensor.linear().transpose() * axis), 1.0, 1e-12);
  EXPECT_EQ(planes[7].first, 32u);
  EXPECT_NEAR(planes[7].second.distance(T_sw * (Eigen::Vector3d(0, 0, 6) - 0.5 * axis)), 0.0, 1e-12);
}
