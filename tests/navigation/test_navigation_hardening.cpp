// Regression tests for issue 12 (hardening) in `rangenav navigate`: non-UTF-8 world names reach
// result.json, far-off and non-finite start yaws, and ROS map resolutions that would need huge
// grids. The inputs are made here.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <string>

#include "core/Error.hpp"
#include "core/Geometry.hpp"
#include "core/Limits.hpp"
#include "mapping/Grid2D.hpp"
#include "mapping/MapIO.hpp"
#include "navigation/World.hpp"
#include "planning/CSpace.hpp"
#include "tests/support/CliTest.hpp"

using namespace rangenav;
using namespace rangenav::testsupport;

namespace {

/// A folder with a small open room: a scene (walls around 3 m x 2 m) and a world file naming it.
std::string roomDir(const std::string& name, const std::string& world_extra) {
  const std::string d = freshDir("navhard_" + name);
  std::ofstream(d + "/room.scene.yaml")
      << "name: room\n"
         "objects:\n"
         "  - {type: box, id: 1, reflectance: 0.6, center_m: [1.5, -0.1, 0.75], size_m: [3.4, 0.2, 1.5]}\n"
         "  - {type: box, id: 7, reflectance: 0.6, center_m: [1.5, 2.1, 0.75], size_m: [3.4, 0.2, 1.5]}\n"
         "  - {type: box, id: 13, reflectance: 0.6, center_m: [-0.1, 1.0, 0.75], size_m: [0.2, 2.0, 1.5]}\n"
         "  - {type: box, id: 19, reflectance: 0.6, center_m: [3.1, 1.0, 0.75], size_m: [0.2, 2.0, 1.5]}\n";
  std::ofstream(d + "/world.yaml") << "world: room.scene.yaml\nstart_m: [0.7, 1.0]\ngoal_m: [2.3, 1.0]\n" << world_extra;
  return d;
}

double secondsOf(const std::chrono::steady_clock::time_point& t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

TEST(NavigateHardening, WorldNameWithInvalidUtf8IsWrittenAsReplacementCharacters) {
  // Was: internal error type_error.316, exit 1, no result.json.
  const std::string d = roomDir("utf8", std::string("name: \"room\xff\xfe\"\n"));
  const CliRun r = runCli("navigate --world " + d + "/world.yaml --planner optimistic --out " + d + "/out");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(slurp(d + "/out/result.json"));  // valid UTF-8, or parse throws
  EXPECT_EQ(j["world"].get<std::string>(), "room\xef\xbf\xbd\xef\xbf\xbd");   // two U+FFFD
}

TEST(NavigateHardening, StartYawFarOffIsAnOrdinaryHeading) {
  // Was: never finished (wrapAngle unwound 1e17 deg by 2 pi steps).
  const std::string d = roomDir("yaw", "start_yaw_deg: 1e17\n");
  const auto t0 = std::chrono::steady_clock::now();
  const CliRun a = runCli("navigate --world " + d + "/world.yaml --planner optimistic --out " + d + "/a");
  ASSERT_EQ(a.status, 0) << a.err;
  const CliRun b = runCli("navigate --world " + d + "/world.yaml --start-yaw-deg -1e17 --planner optimistic --out " + d + "/b");
  ASSERT_EQ(b.status, 0) << b.err;
  EXPECT_LT(secondsOf(t0), 120.0);  // a hang would hit the CTest timeout long before
  EXPECT_TRUE(nlohmann::json::parse(slurp(d + "/a/result.json"))["reached"].get<bool>());
  EXPECT_TRUE(nlohmann::json::parse(slurp(d + "/b/result.json"))["reached"].get<bool>());
  // The world file's yaw is reduced once, to the same heading as its remainder.
  const World w = loadWorld(d + "/world.yaml");
  ASSERT_TRUE(w.start_yaw_rad.has_value());
  EXPECT_LE(std::abs(*w.start_yaw_rad), kPi);
  EXPECT_DOUBLE_EQ(*w.start_yaw_rad, std::remainder(deg2rad(1e17), 2 * kPi));
}

TEST(NavigateHardening, NonFiniteStartYawIsRefused) {
  // Was: nan and inf accepted with exit 0 (silently replaced by the default heading).
  const std::string d = roomDir("yawnan", "");
  for (const char* v : {"nan", "inf", "-inf"}) {
    const CliRun r = runCli("navigate --world " + d + "/world.yaml --start-yaw-deg " + v + " --out " + d + "/out");
    EXPECT_EQ(r.status, 2) << v << ": " << r.err;
    EXPECT_NE(r.err.find("--start-yaw-deg"), std::string::npos) << r.err;
    EXPECT_EQ(lineCount(r.err), 1) << r.err;
    EXPECT_FALSE(exists(d + "/out")) << v;
  }
  std::ofstream(d + "/nan.yaml") << "world: room.scene.yaml\nstart_m: [0.7, 1.0]\ngoal_m: [2.3, 1.0]\nstart_yaw_deg: .nan\n";
  const CliRun r = runCli("navigate --world " + d + "/nan.yaml --out " + d + "/out");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("start_yaw_deg"), std::string::npos) << r.err;
}

TEST(NavigateHardening, RosMapResolutionThatNeedsAHugeGridIsAnErrorNamingTheKey) {
  // Was: resolution 1000 or 65535 -> std::bad_alloc (exit 1); 100 -> exit 2 after 7 s and 1.3 GB.
  const std::string d = freshDir("navhard_ros");
  Grid2D g(20, 10, 0.05, Cell::Empty);
  for (int c = 0; c < 20; ++c) g.at(c, 0) = g.at(c, 9) = Cell::Occupied;
  for (const char* res : {"100", "1000", "65535"}) {
    writeRosMap(d + "/map.yaml", g);
    std::string yaml = slurp(d + "/map.yaml");
    const auto at = yaml.find("resolution: ");
    ASSERT_NE(at, std::string::npos);
    yaml = yaml.substr(0, at) + "resolution: " + res + yaml.substr(yaml.find('\n', at));
    writeText(d + "/map.yaml", yaml);
    const auto t0 = std::chrono::steady_clock::now();
    const CliRun r = runCli("navigate --world " + d + "/map.yaml --start 1,1 --goal 2,1 --out " + d + "/out");
    EXPECT_LT(secondsOf(t0), 10.0) << res;  // refused before anything is allocated
    EXPECT_EQ(r.status, 2) << res << ": " << r.err;
    EXPECT_NE(r.err.find("map.yaml"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("resolution"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(std::to_string(kMaxWorldCells)), std::string::npos) << r.err;
    EXPECT_EQ(lineCount(r.err), 1) << r.err;
    // The library says the same without the CLI.
    EXPECT_THROW(loadWorld(d + "/map.yaml"), InputError) << res;
  }
}

TEST(NavigateHardening, TruthGridLimitIsExactAndChecksBeforeRounding) {
  // 4000 x 4000 = kMaxWorldCells passes the size check; one more row does not.
  Grid2D map(40, 40, 5.0, Cell::Empty);
  WorldOptions o;
  o.cell_m = 0.05;  // 100 x 100 truth cells per map cell -> 4000 x 4000
  EXPECT_NO_THROW(checkGridCells(4000, 4000, "x", kMaxWorldCells));
  EXPECT_THROW(checkGridCells(4000, 4001, "x", kMaxWorldCells), InputError);
  Grid2D bigger(40, 41, 5.0, Cell::Empty);
  EXPECT_THROW(worldFromMap(bigger, WorldSource::RosMap, o, "m.yaml"), InputError);
  // A cell_m so small that the ratio overflows an int is refused by the same check.
  o.cell_m = 1e-12;
  try {
    worldFromMap(map, WorldSource::RosMap, o, "m.yaml");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("m.yaml: resolution"), std::string::npos) << e.what();
  }
}

TEST(NavigateHardening, SceneFootprintLongerThanTheCSpaceIsRefusedBeforeRasterizing) {
  // Found by fuzz_world_yaml (2026-12-25): a box 411 km long at 0.25 m cells is a 6 x 1.64 M
  // truth grid, under kMaxWorldCells, but taller than the C-space takes. It used to be rasterized
  // (9.9 M cell tests, seconds under the sanitizers) before `navigate` refused it; now the world
  // is refused first, naming the file and the footprint.
  const std::string d = freshDir("navhard_long");
  writeText(d + "/long.scene.yaml",
            "# Ts).\nname: corne\nobjects:\n  - {type: box, id: 16, reflectance: 0.6, center_m: [3., 6.1, 0.75], "
            "size_m: [1.11111,411111.111112, 1.5]}     # [, 2innwal id\n");
  WorldOptions o;
  o.cell_m = 0.25;
  try {
    loadWorld(d + "/long.scene.yaml", o);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("long.scene.yaml: the objects' footprint at cell_m 0.25"), std::string::npos) << m;
    EXPECT_NE(m.find(" x 1644445 cells"), std::string::npos) << m;
    EXPECT_NE(m.find(std::to_string(kMaxCSpaceSideCells)), std::string::npos) << m;
  }
  const CliRun r = runCli("navigate --world " + d + "/long.scene.yaml --cell-m 0.25 --start 1,1 --goal 2,1 --out " + d + "/out");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("long.scene.yaml"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("32767"), std::string::npos) << r.err;
  EXPECT_EQ(lineCount(r.err), 1) << r.err;
  // The same check guards map worlds: a 4000 x 1 map of 1 m cells is 40000 cells wide at 0.1 m.
  Grid2D strip(4000, 1, 1.0, Cell::Empty);
  o.cell_m = 0.1;
  EXPECT_THROW(worldFromMap(strip, WorldSource::RosMap, o, "m.yaml"), InputError);
  o.cell_m = 0.25;
  EXPECT_NO_THROW(worldFromMap(strip, WorldSource::RosMap, o, "m.yaml"));  // 16000 x 4
}
