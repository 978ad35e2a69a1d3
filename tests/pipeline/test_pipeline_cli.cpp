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
}

}  // namespace
