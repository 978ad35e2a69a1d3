#pragma once
// Helpers for the pipeline tests: temporary directories, small files, running a stage directly.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "core/Error.hpp"
#include "pipeline/Pipeline.hpp"
#include "pipeline/Registry.hpp"

namespace rangenav::test {

inline std::string tmpDir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "rangenav_pipe_" + name + "_" + std::to_string(::getpid());
  const int rc = std::system(("rm -rf '" + d + "' && mkdir -p '" + d + "'").c_str());
  EXPECT_EQ(rc, 0);
  return d;
}

inline void writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline bool fileExists(const std::string& path) { return std::ifstream(path).good(); }

/// Creates `type`, parses `params` (YAML map text, "" for none) and configures it.
inline std::unique_ptr<Stage> configuredStage(const std::string& type, const std::string& params_yaml) {
  // The stage first (its params on line 2); non-readers read a reader listed after them.
  const bool reader = createStage(type)->info().max_inputs == 0;
  const std::string text = "- type: " + type + (params_yaml.empty() ? "" : "\n  params: " + params_yaml) + "\n" +
                           (reader ? "" : "  inputs: src\n- {type: readers.pcd, tag: src, params: {filename: x.pcd}}\n");
  const Pipeline p = parsePipeline(text, "test.yaml");
  PipelineInstance inst = instantiatePipeline(p, {}, true);  // the routine run and batch use
  return std::move(inst.stages.front().stage);
}

/// Runs one configured stage on `input`, with its declared outputs (as runPipeline does).
inline DataPtr runStage(Stage& s, const PipelineData& input) {
  StagedOutputs outs;
  StageContext ctx(".", "x", "test.yaml", outs);
  std::vector<std::string> declared;
  for (const auto& o : s.outputs()) declared.push_back(ctx.resolveOutput(o.pattern));
  ctx.declareOutputs(declared);
  return s.process({std::make_shared<PipelineData>(input)}, ctx);
}

/// The message of the ConfigError that configuring `type` with `params_yaml` throws ("" if none).
inline std::string configError(const std::string& type, const std::string& params_yaml) {
  try {
    configuredStage(type, params_yaml);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace rangenav::test
