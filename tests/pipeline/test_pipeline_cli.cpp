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

namespace {

struct CliRun {
  int status = -1;
  std::string out, err;
};

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string tmpDir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "rangenav_pipecli_" + name + "_" + std::to_string(::getpid());
  EXPECT_EQ(std::system(("rm -rf '" + d + "' && mkdir -p '" + d + "'").c_str()), 0);
  return d;
}

CliRun run(const std::string& args) {
  static int n = 0;
  const std::string base = ::testing::TempDir() + "rangenav_pipecli_run_" + std::to_string(::getpid()) + "_" + std::to_string(n++);
  const int rc = std::system((std::string(RANGENAV_CLI) + " " + args + " >" + base + ".out 2>" + base + ".err").c_str());
  CliRun r;
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.out = slurp(base + ".out");
  r.err = slurp(base + ".err");
  std::remove((base + ".out").c_str());
  std::remove((base + ".err").c_str());
  return r;
}

void write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

TEST(PipelineCli, StagesJsonListsEveryStageWithItsParameters) {
  const CliRun r = run("stages --json");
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

  const CliRun table = run("stages");
  ASSERT_EQ(table.status, 0);
  EXPECT_NE(table.out.find("filters.voxel"), std::string::npos);
  EXPECT_NE(table.out.find("leaf_m (number [m], default 0.05)"), std::string::npos) << table.out;
}

TEST(PipelineCli, ExamplePipelinesValidate) {
  for (const char* name : {"range-planes.yaml", "pcd-voxel-outliers.yaml"}) {
    const CliRun r = run("run --validate " + std::string(RANGENAV_SOURCE_DIR) + "/configs/pipelines/" + name);
    EXPECT_EQ(r.status, 0) << name << ": " << r.err;
  }
}

TEST(PipelineCli, BadPipelinesExitTwoWithOneLine) {
  const std::string d = tmpDir("bad");
  write(d + "/bad.yaml", "- {type: readers.pcd}\n- type: filters.voxel\n  params: {leaf_m: -2}\n");
  CliRun r = run("run --validate " + d + "/bad.yaml in.pcd");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("bad.yaml:3: stage 'filters.voxel' (filters.voxel): key 'leaf_m'"), std::string::npos) << r.err;
  r = run("run " + d + "/missing.yaml");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("missing.yaml"), std::string::npos);
  write(d + "/types.yaml", "- {type: readers.pcd}\n- {type: filters.blur}\n");
  r = run("run --validate " + d + "/types.yaml");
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
  write(d + "/p.yaml", "- {type: readers.pcd}\n- {type: filters.crop, tag: crop, params: {min_m: [0, 0, 0], max_m: [10, 10, 10]}}\n"
                       "- {type: writers.pcd, params: {filename: '{stem}_crop.pcd'}}\n- {type: writers.summary}\n");
  CliRun r = run("run --validate " + d + "/p.yaml " + d + "/scan.pcd");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("valid"), std::string::npos);
  r = run("run --set crop.max_m=[1,10,10] --set crop.negative=false " + d + "/p.yaml " + d + "/scan.pcd --out " + d + "/o");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto out = rangenav::readCloudPcd(d + "/o/scan_crop.pcd");
  EXPECT_EQ(out.rows, 3);
  EXPECT_EQ(out.validCount(), 4u);  // x = 0, 0.3, 0.6, 0.9
  EXPECT_NE(slurp(d + "/o/scan.summary.json").find("\"stages\""), std::string::npos);
  // A reader that fails: exit 2, nothing written.
  write(d + "/junk.pcd", "junk\n");
  r = run("run " + d + "/p.yaml " + d + "/junk.pcd --out " + d + "/o2");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("junk.pcd"), std::string::npos) << r.err;
  EXPECT_FALSE(std::ifstream(d + "/o2/junk_crop.pcd").good());
  EXPECT_FALSE(std::ifstream(d + "/o2/junk.summary.json").good());
}

}  // namespace
