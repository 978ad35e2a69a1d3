// `rangenav navigate` and `navigate-suite` as a user runs them.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/stat.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/support/CliTest.hpp"

using namespace rangenav::testsupport;

namespace {

std::string tmpDir(const std::string& name) { return freshDir("navcli_" + name, /*create=*/false); }

}  // namespace

TEST(NavigateCli, WritesResultJsonAndImages) {
  const std::string out = tmpDir("ok");
  const CliRun r = runCli("navigate --world " + sourcePath("configs/worlds/narrow-corridor.yaml") + " --planner sensor-aware --robot " +
                       sourcePath("configs/robots/hermies.yaml") + " --out " + out);
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(slurp(out + "/result.json"));
  for (const char* k : {"reached", "collisions", "blind_moves", "path_length_m", "optimal_length_m", "images", "replans",
                        "temporary_goals", "compute_s"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_TRUE(j["reached"].get<bool>());
  EXPECT_EQ(j["collisions"].get<int>(), 0);
  EXPECT_EQ(j["blind_moves"].get<int>(), 0);
  EXPECT_NEAR(j["optimal_length_m"].get<double>(), 7.0, 1e-9);  // 140 straight cells along y = 2.5
  EXPECT_GE(j["path_length_m"].get<double>(), 7.0 - 1e-9);
  for (const char* f : {"/safe_map.ppm", "/safe_map.pgm", "/trajectory.ppm"}) {
    const std::string img = slurp(out + f);
    ASSERT_GT(img.size(), 10u) << f;
    EXPECT_EQ(img[0], 'P') << f;
  }
  std::system(("rm -rf '" + out + "'").c_str());
}

TEST(NavigateCli, StartAndGoalCellsOnAMovingAiMap) {
  // A 12 x 8 MovingAI room (cells 0.5 m), start and goal as .scen-style cells (row from the top).
  const std::string dir = tmpDir("mai");
  std::system(("mkdir -p '" + dir + "'").c_str());
  std::ofstream(dir + "/room.map") << "type octile\nheight 8\nwidth 12\nmap\n"
                                   << "@@@@@@@@@@@@\n@..........@\n@..........@\n@..........@\n"
                                   << "@..........@\n@..........@\n@..........@\n@@@@@@@@@@@@\n";
  const CliRun r = runCli("navigate --world " + dir + "/room.map --map-cell-m 0.5 --start-cell 2,5 --goal-cell 9,2 --planner "
                       "optimistic --out " + dir + "/out");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(slurp(dir + "/out/result.json"));
  EXPECT_TRUE(j["goal_reachable"].get<bool>());
  // Start cell (2, 5 from the top) has its centre at x = 1.25, y = (8 - 1 - 5 + 0.5) * 0.5 = 1.25;
  // the robot starts on the 5 cm cell holding it.
  const auto t0 = j["trajectory_m"].front();
  EXPECT_NEAR(t0[0].get<double>(), 1.25, 0.026);
  EXPECT_NEAR(t0[1].get<double>(), 1.25, 0.026);
  // Goal cell (9, 2 from the top): x = 4.75, y = 2.75.
  const auto t1 = j["trajectory_m"].back();
  if (j["reached"].get<bool>()) {
    EXPECT_NEAR(t1[0].get<double>(), 4.75, 0.026);
    EXPECT_NEAR(t1[1].get<double>(), 2.75, 0.026);
  }
  // Outside the map, and inside a wall: exit 2, one line naming the option or the start.
  const CliRun bad = runCli("navigate --world " + dir + "/room.map --map-cell-m 0.5 --start-cell 20,1 --goal-cell 9,2 --out " +
                         dir + "/bad");
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("--start-cell"), std::string::npos) << bad.err;
  EXPECT_FALSE(exists(dir + "/bad"));
  const CliRun wall = runCli("navigate --world " + dir + "/room.map --map-cell-m 0.5 --start-cell 0,3 --goal-cell 9,2 --out " +
                          dir + "/bad");
  EXPECT_EQ(wall.status, 2);
  EXPECT_NE(wall.err.find("obstacle"), std::string::npos) << wall.err;
  EXPECT_EQ(std::count(wall.err.begin(), wall.err.end(), '\n'), 1);
  EXPECT_FALSE(exists(dir + "/bad"));
  std::system(("rm -rf '" + dir + "'").c_str());
}

TEST(NavigateCli, BadInputExitsTwo) {
  const std::string out = tmpDir("bad");
  const std::string w = sourcePath("configs/worlds/corner.yaml");
  EXPECT_EQ(runCli("navigate --world " + w + " --start 30,1 --goal 6.3,5.2 --out " + out).status, 2);
  EXPECT_EQ(runCli("navigate --world " + w + " --start 2.1,2.0 --goal 6.3,5.2 --out " + out).status, 2);
  EXPECT_EQ(runCli("navigate --world " + w + " --start 1,a --out " + out).status, 2);
  EXPECT_EQ(runCli("navigate --world " + w + " --planner greedy --out " + out).status, 2);
  EXPECT_EQ(runCli("navigate --world /nonexistent.yaml --start 1,1 --goal 2,2 --out " + out).status, 2);
  EXPECT_FALSE(exists(out));
}

TEST(NavigateCli, SuiteTable) {
  // One named world (a wrapper naming the narrow corridor) and one random world, two planners;
  // the full suite (three named worlds, 50 random ones, three planners) is run by hand.
  const std::string out = tmpDir("suite"), worlds = tmpDir("suite_worlds");
  std::system(("mkdir -p '" + worlds + "'").c_str());
  std::ofstream(worlds + "/corridor.yaml") << "name: corridor\nworld: " << sourcePath("configs/worlds/narrow-corridor.scene.yaml")
                                           << "\nstart_m: [1.5, 2.5]\ngoal_m: [8.5, 2.5]\n";
  std::ofstream(worlds + "/corridor.scene.yaml") << "not a world: skipped by name\n";
  const CliRun r = runCli("navigate-suite --worlds-dir " + worlds + " --random 1 --seed 11 --planners sensor-aware optimistic --out " + out);
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(slurp(out + "/suite.json"));
  ASSERT_EQ(j["summary"].size(), 2u);
  const auto& sa = j["summary"][0];
  EXPECT_EQ(sa["planner"], "sensor-aware");
  EXPECT_EQ(sa["runs"].get<int>(), 2);
  EXPECT_EQ(sa["reachable"].get<int>(), 2);
  EXPECT_EQ(sa["reached"].get<int>(), 2);
  EXPECT_EQ(sa["collisions"].get<int>(), 0);
  EXPECT_EQ(sa["blind_moves"].get<int>(), 0);
  ASSERT_EQ(j["runs"].size(), 4u);
  EXPECT_EQ(j["runs"][0]["scenario"], "corridor");
  EXPECT_EQ(j["runs"][2]["scenario"], "random-11");
  const std::string md = slurp(out + "/suite.md");
  EXPECT_NE(md.find("| sensor-aware | 2 | 100.0 % (2 / 2) | 0 (0) | 0 (0) |"), std::string::npos) << md;
  EXPECT_NE(md.find("| corridor | sensor-aware | yes |"), std::string::npos) << md;
  // Bad arguments: exit 2, nothing written.
  EXPECT_EQ(runCli("navigate-suite --worlds-dir /nonexistent --random 0 --out " + out + "_bad").status, 2);
  EXPECT_EQ(runCli("navigate-suite --worlds-dir " + worlds + " --planners greedy --out " + out + "_bad").status, 2);
  EXPECT_FALSE(exists(out + "_bad"));
  std::system(("rm -rf '" + out + "' '" + worlds + "'").c_str());
}

TEST(NavigateCli, SuiteProgressQuietAndJson) {
  // Not a terminal (stderr is a file here): plain progress lines on stderr, the table on stdout.
  const std::string out = tmpDir("suite_console");
  const std::string args = "navigate-suite --worlds-dir '' --random 2 --seed 5 --planners optimistic conservative --out " + out;
  const CliRun plain = runCli(args);
  ASSERT_EQ(plain.status, 0) << plain.err;
  EXPECT_NE(plain.err.find("rangenav navigate-suite: 4/4 (100 %)"), std::string::npos) << plain.err;
  EXPECT_NE(plain.err.find("random-5 / optimistic"), std::string::npos) << plain.err;
  EXPECT_EQ(plain.err.find('\r'), std::string::npos) << "no carriage returns when stderr is not a terminal";
  ASSERT_NE(plain.out.find("| optimistic | 2 | 100.0 % (2 / 2) |"), std::string::npos) << plain.out;
  // --quiet: nothing on stderr; the results unchanged.
  const CliRun quiet = runCli(args + " --quiet");
  ASSERT_EQ(quiet.status, 0) << quiet.err;
  EXPECT_EQ(quiet.err, "");
  EXPECT_NE(quiet.out.find(plain.out.substr(0, plain.out.find("| optimistic |"))), std::string::npos);
  EXPECT_NE(quiet.out.find("| optimistic | 2 | 100.0 % (2 / 2) |"), std::string::npos) << quiet.out;
  // --json: stdout is one JSON document with the same content as suite.json.
  const CliRun js = runCli(args + " --json -q");
  ASSERT_EQ(js.status, 0) << js.err;
  const nlohmann::json printed = nlohmann::json::parse(js.out);
  const nlohmann::json file = nlohmann::json::parse(slurp(out + "/suite.json"));
  EXPECT_EQ(printed["summary"].size(), 2u);
  EXPECT_EQ(printed["runs"], file["runs"]);
  // --verbose adds the timing line; --quiet and --verbose together are a usage error.
  const CliRun verbose = runCli(args + " --verbose");
  ASSERT_EQ(verbose.status, 0) << verbose.err;
  EXPECT_NE(verbose.err.find("rangenav navigate-suite: done in "), std::string::npos) << verbose.err;
  EXPECT_EQ(runCli(args + " -q -v").status, 2);
  std::system(("rm -rf '" + out + "'").c_str());
}
