// `rangenav stages` and `rangenav run` as a user runs them: exit codes, one-line errors, outputs.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include "core/Cloud.hpp"
#include "io/CloudIO.hpp"

#include "tests/support/CliTest.hpp"

using namespace rangenav::testsupport;

namespace {

std::string tmpDir(const std::string& name) { return freshDir("pipecli_" + name); }

std::string lastLineOf(const std::string& s) {
  const std::string t = s.empty() || s.back() != '\n' ? s : s.substr(0, s.size() - 1);
  const auto nl = t.find_last_of('\n');
  return nl == std::string::npos ? t : t.substr(nl + 1);
}

TEST(PipelineCli, StagesJsonListsEveryStageWithItsParameters) {
  const CliRun r = runCli("stages --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  std::set<std::string> types;
  for (const auto& s : j) {
    types.insert(s["type"].get<std::string>());
    ASSERT_TRUE(s["params"].is_array());
    for (const auto& p : s["params"]) {
      for (const char* k : {"name", "type", "unit", "default", "help"}) EXPECT_TRUE(p.contains(k)) << s["type"] << " " << k;
    }
  }
  for (const char* t : {"readers.range", "readers.pcd", "filters.median", "filters.range_gate", "filters.project", "filters.voxel",
                        "filters.outliers", "filters.crop", "filters.transform", "filters.planes", "writers.pcd", "writers.summary"})
    EXPECT_TRUE(types.count(t)) << t;
  const auto median = std::find_if(j.begin(), j.end(), [](const nlohmann::json& s) { return s["type"] == "filters.median"; });
  ASSERT_NE(median, j.end());
  EXPECT_EQ((*median)["params"][0]["name"], "k");
  EXPECT_EQ((*median)["params"][0]["default"], 7);
  EXPECT_EQ((*median)["params"][0]["unit"], "px");

  const CliRun table = runCli("stages");
  ASSERT_EQ(table.status, 0);
  EXPECT_NE(table.out.find("filters.voxel"), std::string::npos);
  EXPECT_NE(table.out.find("leaf_m (number [m], default 0.05)"), std::string::npos) << table.out;
}

TEST(PipelineCli, ExamplePipelinesValidate) {
  for (const char* name : {"range-planes.yaml", "pcd-voxel-outliers.yaml"}) {
    const CliRun r = runCli("run --validate " + std::string(RANGENAV_SOURCE_DIR) + "/configs/pipelines/" + name);
    EXPECT_EQ(r.status, 0) << name << ": " << r.err;
  }
}

TEST(PipelineCli, BadPipelinesExitTwoWithOneLine) {
  const std::string d = tmpDir("bad");
  writeText(d + "/bad.yaml", "- {type: readers.pcd}\n- type: filters.voxel\n  params: {leaf_m: -2}\n");
  CliRun r = runCli("run --validate " + d + "/bad.yaml in.pcd");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("bad.yaml:3: stage 'filters.voxel' (filters.voxel): key 'leaf_m'"), std::string::npos) << r.err;
  r = runCli("run " + d + "/missing.yaml");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("missing.yaml"), std::string::npos);
  writeText(d + "/types.yaml", "- {type: readers.pcd}\n- {type: filters.blur}\n");
  r = runCli("run --validate " + d + "/types.yaml");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("types.yaml:2"), std::string::npos) << r.err;
}

TEST(PipelineCli, RunTakesInputOutAndSetAndLeavesNothingOnFailure) {
  const std::string d = tmpDir("run");
  rangenav::OrganizedCloud c;
  c.rows = 3;
  c.cols = 4;
  for (int i = 0; i < 12; ++i) c.points.push_back(rangenav::CloudPoint{0.3f * i, 0.1f * i, 2.0f, 1.0f});
  rangenav::writeCloudPcd(d + "/scan.pcd", c);
  writeText(d + "/p.yaml", "- {type: readers.pcd}\n- {type: filters.crop, tag: crop, params: {min_m: [0, 0, 0], max_m: [10, 10, 10]}}\n"
                       "- {type: writers.pcd, params: {filename: '{stem}_crop.pcd'}}\n- {type: writers.summary}\n");
  CliRun r = runCli("run --validate " + d + "/p.yaml " + d + "/scan.pcd");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("valid"), std::string::npos);
  r = runCli("run --set crop.max_m=[1,10,10] --set crop.negative=false " + d + "/p.yaml " + d + "/scan.pcd --out " + d + "/o");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto out = rangenav::readCloudPcd(d + "/o/scan_crop.pcd");
  EXPECT_EQ(out.rows, 3);
  EXPECT_EQ(out.validCount(), 4u);  // x = 0, 0.3, 0.6, 0.9
  EXPECT_NE(slurp(d + "/o/scan.summary.json").find("\"stages\""), std::string::npos);
  // A reader that fails: exit 2, nothing written.
  writeText(d + "/junk.pcd", "junk\n");
  r = runCli("run " + d + "/p.yaml " + d + "/junk.pcd --out " + d + "/o2");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("junk.pcd"), std::string::npos) << r.err;
  EXPECT_FALSE(std::ifstream(d + "/o2/junk_crop.pcd").good());
  EXPECT_FALSE(std::ifstream(d + "/o2/junk.summary.json").good());
  EXPECT_FALSE(exists(d + "/o2"));  // nor the directory it made for them
}

/// Runs `rangenav ARGS` with the file size limit at 0 (SIGXFSZ ignored), so that every write to a
/// regular file fails with EFBIG, "File too large": a full disk as far as the command can tell.
/// stderr goes through a pipe (not subject to the limit).
CliRun runCliWithNoRoomToWrite(const std::string& args) {
  static int n = 0;
  const std::string base = ::testing::TempDir() + "rangenav_pipecli_full_" + std::to_string(::getpid()) + "_" + std::to_string(n++);
  const std::string cmd = "( ( trap '' XFSZ; ulimit -f 0; exec " + std::string(RANGENAV_CLI) + " " + args +
                          " ) 2>&1 >/dev/null; echo $? >" + base + ".status ) | cat >" + base + ".err";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  CliRun r;
  r.status = std::atoi(slurp(base + ".status").c_str());
  r.err = slurp(base + ".err");
  std::remove((base + ".status").c_str());
  std::remove((base + ".err").c_str());
  return r;
}

TEST(PipelineCli, FailedCommandsNameTheCauseAndLeaveNoDirectoryTheyCreated) {
  const std::string d = tmpDir("full");
  rangenav::OrganizedCloud c;
  c.rows = 8;
  c.cols = 8;
  for (int i = 0; i < 64; ++i) c.points.push_back(rangenav::CloudPoint{0.01f * i, 0.02f * i, 2.0f, 1.0f});
  rangenav::writeCloudPcd(d + "/scan.pcd", c);
  rangenav::writeCloudPcd(d + "/scan2.pcd", c);
  writeText(d + "/p.yaml", "- {type: readers.pcd}\n- {type: writers.pcd, params: {filename: '{stem}_copy.pcd'}}\n");
  // A missing input: exit 2, and no --out directory (nor its parents) left behind.
  CliRun r = runCli("run " + d + "/p.yaml " + d + "/missing.pcd --out " + d + "/x/y");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_FALSE(exists(d + "/x"));
  // No room to write: the error names the cause, and the directories go again.
  r = runCliWithNoRoomToWrite("run " + d + "/p.yaml " + d + "/scan.pcd --out " + d + "/run");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(lineCount(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(d + "/run/scan_copy.pcd: write failed (File too large)"), std::string::npos) << r.err;
  EXPECT_FALSE(exists(d + "/run"));
  r = runCliWithNoRoomToWrite("batch " + d + "/p.yaml --inputs '" + d + "/scan*.pcd' --out " + d + "/batch");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(lastLineOf(r.err).find("batch-manifest.json: write failed (File too large)"), std::string::npos) << r.err;
  EXPECT_FALSE(exists(d + "/batch"));
  // navigate on a small MovingAI room.
  writeText(d + "/room.map", "type octile\nheight 8\nwidth 12\nmap\n@@@@@@@@@@@@\n@..........@\n@..........@\n@..........@\n"
                             "@..........@\n@..........@\n@..........@\n@@@@@@@@@@@@\n");
  r = runCliWithNoRoomToWrite("navigate --world " + d + "/room.map --map-cell-m 0.5 --start-cell 2,5 --goal-cell 9,2 --planner optimistic --out " +
                              d + "/nav");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("File too large"), std::string::npos) << r.err;
  EXPECT_FALSE(exists(d + "/nav"));
  // The same run with room to write succeeds and keeps its directory.
  r = runCli("navigate --world " + d + "/room.map --map-cell-m 0.5 --start-cell 2,5 --goal-cell 9,2 --planner optimistic --out " + d + "/nav");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(exists(d + "/nav/result.json"));
}

}  // namespace
