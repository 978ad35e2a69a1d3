#pragma once
// Helpers for the batch tests (test_batch.cpp, test_batch_cli.cpp): temporary directories,
// seeded input clouds, a crop pipeline.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <dirent.h>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <string>

#include "core/Cloud.hpp"
#include "io/CloudIO.hpp"
#include "pipeline/Pipeline.hpp"
#include "tests/support/CliTest.hpp"

namespace rangenav::batchtest {

inline std::string tmpDir(const std::string& name) { return testsupport::freshDir("batch_" + name); }
using testsupport::exists;
using testsupport::slurp;
using testsupport::writeText;

/// File names in a directory (no . and ..).
inline std::set<std::string> listDir(const std::string& dir) {
  std::set<std::string> names;
  if (DIR* d = ::opendir(dir.c_str())) {
    while (const dirent* e = ::readdir(d))
      if (std::string(e->d_name) != "." && std::string(e->d_name) != "..") names.insert(e->d_name);
    ::closedir(d);
  }
  return names;
}

/// A seeded organized cloud: rows x cols points spread over x, y in [-1.5, 1.5], z in [0.5, 4],
/// every 7th point NaN.
inline OrganizedCloud randomCloud(unsigned seed, int rows, int cols) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> xy(-1.5f, 1.5f), z(0.5f, 4.0f), in(0.0f, 1.0f);
  OrganizedCloud c;
  c.rows = rows;
  c.cols = cols;
  const float nan = std::nanf("");
  for (int i = 0; i < rows * cols; ++i)
    c.points.push_back(i % 7 == 3 ? CloudPoint{nan, nan, nan, 0.0f} : CloudPoint{xy(rng), xy(rng), z(rng), in(rng)});
  return c;
}

/// `n` clouds in dir/in/c000.pcd ...; returns the directory.
inline std::string makeInputs(const std::string& dir, int n, int rows = 16, int cols = 16) {
  const std::string in = dir + "/in";
  EXPECT_EQ(std::system(("mkdir -p '" + in + "'").c_str()), 0);
  for (int i = 0; i < n; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "/c%03d.pcd", i);
    writeCloudPcd(in + name, randomCloud(100u + static_cast<unsigned>(i), rows, cols));
  }
  return in;
}

/// Crop (exactly checkable) + a PCD writer + a summary writer.
inline const char* kCropPipeline =
    "- {type: readers.pcd}\n"
    "- {type: filters.crop, tag: crop, params: {min_m: [-1, -1, 0], max_m: [1, 1, 3]}}\n"
    "- {type: writers.pcd, params: {filename: '{stem}_crop.pcd'}}\n"
    "- {type: writers.summary}\n";

inline Pipeline cropPipeline(const std::string& dir) {
  writeText(dir + "/crop.yaml", kCropPipeline);
  return loadPipeline(dir + "/crop.yaml");
}

inline nlohmann::json readJson(const std::string& path) { return nlohmann::json::parse(slurp(path)); }

}  // namespace rangenav::batchtest
