// Pipeline files: structure errors (each one line with file, line, stage and key), --set, the
// DAG (one reader feeding two writers), validation without running, all-or-nothing outputs.
#include <gtest/gtest.h>

#include <thread>

#include "io/CloudIO.hpp"
#include "tests/pipeline/PipelineTestUtil.hpp"

namespace rangenav {
namespace {

std::string loadError(const std::string& dir, const std::string& name, const std::string& text,
                      const std::vector<std::string>& sets = {}) {
  const std::string path = dir + "/" + name;
  test::writeText(path, text);
  try {
    const Pipeline p = loadPipeline(path, sets);
    validatePipeline(p);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(PipelineFiles, BadFilesGiveOneLineErrorsWithFileLineStageAndKey) {
  const std::string dir = test::tmpDir("files");
  struct Case {
    std::string name, text, expect[4];
  };
  const std::vector<Case> cases = {
      {"unknown_type.yaml", "- {type: readers.pcd, params: {filename: a.pcd}}\n- {type: filters.smooth}\n",
       {"unknown_type.yaml:2", "key 'type'", "unknown stage type 'filters.smooth'", "filters.voxel"}},
      {"unknown_param.yaml", "- type: readers.pcd\n  params:\n    filename: a.pcd\n- type: filters.voxel\n  params:\n    leaf_m: 0.1\n    leaf: 2\n",
       {"unknown_param.yaml:7", "stage 'filters.voxel' (filters.voxel)", "unknown key 'leaf'", "leaf_m"}},
      {"mistyped.yaml", "- {type: readers.pcd, params: {filename: a.pcd}}\n- type: filters.voxel\n  tag: vox\n  params: {leaf_m: fine}\n",
       {"mistyped.yaml:4", "stage 'vox' (filters.voxel)", "key 'leaf_m'", "expected a number, got 'fine'"}},
      {"duplicate.yaml", "- {type: readers.pcd, tag: a, params: {filename: a.pcd}}\n- {type: filters.voxel, tag: a}\n",
       {"duplicate.yaml:2", "stage 'a' (filters.voxel)", "key 'tag'", "duplicate tag 'a'"}},
      {"dangling.yaml", "- {type: readers.pcd, tag: r, params: {filename: a.pcd}}\n- type: writers.pcd\n  inputs: [q]\n",
       {"dangling.yaml:3", "stage 'writers.pcd' (writers.pcd)", "key 'inputs'", "no stage tagged 'q'"}},
      {"cycle.yaml",
       "- {type: readers.pcd, tag: r, params: {filename: a.pcd}}\n- {type: filters.voxel, tag: a, inputs: b}\n"
       "- {type: filters.crop, tag: b, inputs: a, params: {min_m: [0, 0, 0], max_m: [1, 1, 1]}}\n",
       {"cycle.yaml:2", "stage 'a' (filters.voxel)", "key 'inputs'", "cycle"}},
      {"stage_key.yaml", "- {type: readers.pcd, params: {filename: a.pcd}, parameters: {}}\n",
       {"stage_key.yaml:1", "unknown key 'parameters'", "type, tag, inputs, params", "stage"}},
      {"no_reader.yaml", "- {type: filters.voxel}\n", {"no_reader.yaml:1", "stage 'filters.voxel'", "key 'inputs'", "reader"}},
      {"reader_input.yaml", "- {type: readers.pcd, tag: r, params: {filename: a.pcd}}\n- {type: readers.pcd, inputs: r, params: {filename: b.pcd}}\n",
       {"reader_input.yaml:2", "(readers.pcd)", "key 'inputs'", "no inputs"}},
      {"no_filename.yaml", "- {type: readers.pcd, params: {filename: a.pcd}}\n- {type: readers.pcd}\n",
       {"no_filename.yaml:2", "stage 'readers.pcd_2'", "key 'filename'", "no file to read"}},
      {"same_output.yaml", "- {type: readers.pcd, params: {filename: a.pcd}}\n- {type: writers.pcd, params: {filename: x.pcd}}\n- {type: writers.pcd, params: {filename: x.pcd}}\n",
       {"same_output.yaml:3", "writers.pcd_2", "key 'filename'", "x.pcd"}},
      {"not_a_list.yaml", "type: readers.pcd\n", {"not_a_list.yaml", "non-empty YAML list", "stages", "type"}},
      {"syntax.yaml", "- {type: readers.pcd, params: {filename: a.pcd}\n", {"syntax.yaml:", "YAML syntax error", "", ""}},
      {"params_list.yaml", "- {type: readers.pcd, params: [filename, a.pcd]}\n", {"params_list.yaml:1", "key 'params'", "map", ""}},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string msg = loadError(dir, c.name, c.text);
    ASSERT_FALSE(msg.empty());
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    EXPECT_EQ(msg.rfind(dir + "/" + c.expect[0], 0), 0u) << msg;
    for (int k = 1; k < 4; ++k) EXPECT_NE(msg.find(c.expect[k]), std::string::npos) << msg << " lacks " << c.expect[k];
  }
}

// Found by fuzz_pipeline_yaml (fuzz/corpus/fuzz_pipeline_yaml/crash-stage-key-is-a-map.yaml):
// a line `?  wrap_fraction: 0.5` in a stage makes the key itself a map; yaml-cpp's as<std::string>
// threw YAML::TypedBadConversion past every rangenav::Error handler (internal error, exit 1).
TEST(PipelineFiles, KeysThatAreListsOrMapsAreConfigErrorsNamingTheLine) {
  const std::string dir = test::tmpDir("files");
  struct Case {
    std::string name, text, expect[3];
  };
  const std::vector<Case> cases = {
      {"stage_key_map.yaml",
       "- type: readers.pcd\n  params:\n    filename: a.pcd\n- type: filters.range_gate\n  tag: gate\n"
       "  params:\n    wrap_window: 7\n  ?  wrap_fraction: 0.5\n",
       {"stage_key_map.yaml:8", "expected a key name", "found a map"}},
      {"stage_key_list.yaml", "- {type: readers.pcd, params: {filename: a.pcd}, [a, b]: 1}\n",
       {"stage_key_list.yaml:1", "expected a key name", "found a list"}},
      {"param_key_map.yaml", "- type: readers.pcd\n  params:\n    filename: a.pcd\n    ? {leaf_m: 0.1}\n    : 2\n",
       {"param_key_map.yaml:4", "expected a key name", "found a map"}},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string msg = loadError(dir, c.name, c.text);
    ASSERT_FALSE(msg.empty());
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    EXPECT_EQ(msg.rfind(dir + "/" + c.expect[0], 0), 0u) << msg;
    for (int k = 1; k < 3; ++k) EXPECT_NE(msg.find(c.expect[k]), std::string::npos) << msg << " lacks " << c.expect[k];
  }
  // A null key (`~`) stays the key "null", as yaml-cpp reads it: an unknown stage key.
  const std::string msg = loadError(dir, "null_key.yaml", "- type: readers.pcd\n  ~: 1\n");
  EXPECT_NE(msg.find("unknown key 'null'"), std::string::npos) << msg;
}

TEST(PipelineFiles, TheFirstReadersFileMayComeFromTheCommandLine) {
  const Pipeline p = parsePipeline("- {type: readers.pcd}\n- {type: writers.pcd}\n", "in.yaml");
  EXPECT_NO_THROW(validatePipeline(p));  // --validate without INPUT
  try {
    runPipeline(p);
    FAIL() << "ran without a file";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("in.yaml:1: stage 'readers.pcd' (readers.pcd): key 'filename'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("INPUT"), std::string::npos) << e.what();
  }
}

TEST(PipelineFiles, SetOverridesAndChecksParameters) {
  const std::string dir = test::tmpDir("set");
  const std::string text = "- {type: readers.pcd, params: {filename: a.pcd}}\n- {type: filters.voxel, tag: vox}\n";
  test::writeText(dir + "/p.yaml", text);
  Pipeline p = loadPipeline(dir + "/p.yaml", {"vox.leaf_m=0.25", "readers.pcd.filename=b.pcd"});
  ASSERT_EQ(p.stages[1].params.size(), 1u);
  EXPECT_EQ(p.stages[1].params[0].scalar, "0.25");
  EXPECT_EQ(p.stages[0].params[0].scalar, "b.pcd");
  EXPECT_NO_THROW(validatePipeline(p));
  EXPECT_NE(loadError(dir, "s1.yaml", text, {"vox.leaf_m=-1"}).find("--set vox.leaf_m: stage 'vox' (filters.voxel): key 'leaf_m'"),
            std::string::npos);
  EXPECT_NE(loadError(dir, "s2.yaml", text, {"nope.leaf_m=1"}).find("no stage tagged 'nope'"), std::string::npos);
  EXPECT_NE(loadError(dir, "s3.yaml", text, {"vox.leafm=1"}).find("unknown key 'leafm'"), std::string::npos);
  EXPECT_NE(loadError(dir, "s4.yaml", text, {"vox"}).find("TAG.PARAM=VALUE"), std::string::npos);
}

TEST(PipelineFiles, OneReaderFeedsTwoWritersEachStageRunsOnce) {
  const std::string dir = test::tmpDir("dag");
  OrganizedCloud c;
  c.rows = 4;
  c.cols = 5;
  for (int i = 0; i < 20; ++i) c.points.push_back(CloudPoint{0.1f * i, 0.2f * (i % 3), 1.0f + 0.05f * i, float(i)});
  writeCloudPcd(dir + "/scan.pcd", c);
  // The crop stage is listed before the reader it reads: topological order, not file order.
  test::writeText(dir + "/dag.yaml",
                  "- {type: filters.crop, tag: near, inputs: read, params: {min_m: [-1, -1, 0], max_m: [5, 5, 1.5]}}\n"
                  "- {type: readers.pcd, tag: read}\n"
                  "- {type: writers.pcd, tag: all, inputs: read, params: {filename: '{stem}_all.pcd'}}\n"
                  "- {type: writers.pcd, tag: cropped, inputs: [near], params: {filename: '{stem}_near.pcd'}}\n"
                  "- {type: writers.summary, inputs: cropped}\n");
  const Pipeline p = loadPipeline(dir + "/dag.yaml");
  ASSERT_EQ(p.order.size(), 5u);
  EXPECT_EQ(p.stages[p.order[0]].tag, "read");
  const RunResult r = runPipeline(p, RunOptions{dir + "/scan.pcd", dir + "/o"});
  ASSERT_EQ(r.stages.size(), 5u);
  std::set<std::string> tags;
  for (const auto& t : r.stages) EXPECT_TRUE(tags.insert(t.tag).second) << t.tag << " ran twice";
  EXPECT_EQ(readCloudPcd(dir + "/o/scan_all.pcd").validCount(), 20u);
  std::size_t near = 0;
  for (const auto& q : c.points) near += q.z <= 1.5f;
  EXPECT_EQ(readCloudPcd(dir + "/o/scan_near.pcd").validCount(), near);
  EXPECT_TRUE(test::fileExists(dir + "/o/scan.summary.json"));
  EXPECT_EQ(r.outputs.size(), 3u);
}

TEST(PipelineFiles, AFailedRunLeavesNoOutputAndNamesTheStage) {
  const std::string dir = test::tmpDir("fail");
  test::writeText(dir + "/bad.pcd", "not a pcd at all\n");
  OrganizedCloud c;
  c.rows = 1;
  c.cols = 3;
  c.points = {CloudPoint{0, 0, 1, 0}, CloudPoint{1, 0, 1, 0}, CloudPoint{0, 1, 1, 0}};
  writeCloudPcd(dir + "/ok.pcd", c);
  test::writeText(dir + "/p.yaml",
                  "- {type: readers.pcd, tag: r}\n- {type: writers.pcd, params: {filename: first.pcd}}\n"
                  "- {type: filters.outliers, params: {mean_k: 8}}\n- {type: writers.pcd, params: {filename: second.pcd}}\n");
  const Pipeline p = loadPipeline(dir + "/p.yaml");
  try {
    runPipeline(p, RunOptions{dir + "/ok.pcd", dir + "/o"});
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("p.yaml: stage 'filters.outliers' (filters.outliers): "), std::string::npos) << m;
  }
  EXPECT_FALSE(test::fileExists(dir + "/o/first.pcd"));  // the first writer's output was rolled back
  try {
    runPipeline(p, RunOptions{dir + "/bad.pcd", dir + "/o"});
    FAIL() << "expected an error";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("stage 'r' (readers.pcd)"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.pcd"), std::string::npos) << e.what();
  }
}

TEST(PipelineFiles, RunPipelineIsReentrantAcrossThreads) {
  const std::string dir = test::tmpDir("threads");
  OrganizedCloud c;
  c.rows = 8;
  c.cols = 8;
  for (int i = 0; i < 64; ++i) c.points.push_back(CloudPoint{0.05f * (i % 8), 0.05f * (i / 8), 1.0f + 0.01f * (i % 5), 1.0f});
  for (int k = 0; k < 4; ++k) writeCloudPcd(dir + "/in" + std::to_string(k) + ".pcd", c);
  const Pipeline p = parsePipeline("- {type: readers.pcd}\n- {type: filters.voxel, params: {leaf_m: 0.1}}\n"
                                   "- {type: filters.outliers, params: {mean_k: 3}}\n- {type: writers.pcd}\n", "mt.yaml");
  std::vector<std::thread> threads;
  std::vector<std::string> errors(4);
  for (int k = 0; k < 4; ++k)
    threads.emplace_back([&, k] {
      try {
        runPipeline(p, RunOptions{dir + "/in" + std::to_string(k) + ".pcd", dir + "/out"});
      } catch (const Error& e) {
        errors[static_cast<std::size_t>(k)] = e.what();
      }
    });
  for (auto& t : threads) t.join();
  const std::string first = test::slurp(dir + "/out/in0.pcd");
  ASSERT_FALSE(first.empty());
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(errors[static_cast<std::size_t>(k)], "");
    EXPECT_EQ(test::slurp(dir + "/out/in" + std::to_string(k) + ".pcd"), first) << k;
  }
}

}  // namespace
}  // namespace rangenav
