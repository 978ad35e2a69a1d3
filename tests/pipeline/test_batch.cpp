// Batch runs (library): sharding, glob expansion, checksums, parallel == sequential, per-input
// failures, resume, merging manifests. The CLI tests are in test_batch_cli.cpp.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <dirent.h>
#include <fcntl.h>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "core/Cloud.hpp"
#include "core/Error.hpp"
#include "core/Interrupt.hpp"
#include "io/CloudIO.hpp"
#include "pipeline/Batch.hpp"
#include "tests/pipeline/test_batch_util.hpp"

namespace rangenav {
namespace {

using namespace batchtest;


// ---- pieces ------------------------------------------------------------------------------------

TEST(Batch, Fnv1a64MatchesPublishedVectors) {
  // Test vectors of the FNV reference (Fowler, Noll, Vo): 64-bit FNV-1a.
  EXPECT_EQ(fnv1a64(""), "cbf29ce484222325");
  EXPECT_EQ(fnv1a64("a"), "af63dc4c8601ec8c");
  EXPECT_EQ(fnv1a64("foobar"), "85944171f73967e8");
}

TEST(Batch, ChecksumsAreXxh3OfTheWholeFile) {
  // Values of the reference tool (`xxhsum -H3`, xxHash 0.8.1) for the same bytes.
  EXPECT_EQ(checksum(""), "2d06800538d394c2");
  EXPECT_EQ(checksum("a"), "e6c632b61e964e1f");
  EXPECT_EQ(checksum("foobar"), "d78fda63144c5c84");
  EXPECT_EQ(checksum(std::string(300000, 'x')), "06fe7c0f19bb18bf");
  const std::string d = tmpDir("xxh3");
  std::string big(600000, '\0');
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<char>((i * 131) % 251);
  writeText(d + "/f", big);  // longer than the 256 KiB read buffer: the streamed sum is the one-shot sum
  EXPECT_EQ(checksumFile(d + "/f"), checksum(big));
  writeText(d + "/x", std::string(300000, 'x'));
  EXPECT_EQ(checksumFile(d + "/x"), "06fe7c0f19bb18bf");
  writeText(d + "/e", "");
  EXPECT_EQ(checksumFile(d + "/e"), "2d06800538d394c2");
  EXPECT_NE(checksum(big.substr(0, big.size() - 1) + "\x01"), checksum(big));
  EXPECT_THROW(checksumFile(d + "/missing"), IoError);
}

TEST(Batch, ParsesShardsFromTheCommandLineAndTheEnvironment) {
  EXPECT_EQ(parseShard("0/4").index, 0);
  EXPECT_EQ(parseShard("3/4").count, 4);
  for (const char* bad : {"4/4", "1/0", "-1/4", "1", "a/4", "1/4x", "/4", ""}) EXPECT_THROW(parseShard(bad), InputError) << bad;

  std::map<std::string, std::string> env;
  const auto get = [&env](const char* k) -> const char* {
    const auto it = env.find(k);
    return it == env.end() ? nullptr : it->second.c_str();
  };
  EXPECT_THROW(shardFromEnvironment(4, get), InputError);  // nothing set
  env = {{"JOB_COMPLETION_INDEX", "2"}};
  EXPECT_EQ(shardFromEnvironment(4, get).index, 2);
  EXPECT_THROW(shardFromEnvironment(2, get), InputError);  // index 2 of 2
  env = {{"SLURM_ARRAY_TASK_ID", "6"}, {"SLURM_ARRAY_TASK_MIN", "5"}, {"SLURM_ARRAY_TASK_COUNT", "4"}};
  const Shard s = shardFromEnvironment(4, get);
  EXPECT_EQ(s.index, 1);
  EXPECT_EQ(s.count, 4);
  EXPECT_THROW(shardFromEnvironment(3, get), InputError);  // the array has 4 tasks
  env = {{"SLURM_ARRAY_TASK_ID", "3"}};
  EXPECT_EQ(shardFromEnvironment(4, get).index, 3);
  EXPECT_THROW(shardFromEnvironment(0, get), InputError);
}

TEST(Batch, ShardsPartitionTheSortedInputs) {
  std::vector<std::string> inputs;
  for (int i = 0; i < 37; ++i) inputs.push_back("f" + std::to_string(i * 7919 % 1000) + ".pcd");
  std::sort(inputs.begin(), inputs.end());
  std::multiset<std::string> all;
  for (int k = 0; k < 4; ++k) {
    const auto part = selectShard(inputs, {k, 4});
    EXPECT_EQ(part, selectShard(inputs, {k, 4}));  // deterministic
    EXPECT_GE(part.size(), 9u);
    EXPECT_LE(part.size(), 10u);
    all.insert(part.begin(), part.end());
  }
  EXPECT_EQ(all.size(), inputs.size());                                           // no input twice
  EXPECT_EQ(std::set<std::string>(all.begin(), all.end()), std::set<std::string>(inputs.begin(), inputs.end()));  // none missing
  EXPECT_EQ(selectShard(inputs, {0, 1}), inputs);
  EXPECT_TRUE(selectShard({"a"}, {3, 4}).empty());
  EXPECT_EQ(manifestFileName({0, 1}), "batch-manifest.json");
  EXPECT_EQ(manifestFileName({2, 4}), "batch-manifest.shard-2-of-4.json");
}

TEST(Batch, ExpandsGlobsSortedWithoutDuplicates) {
  const std::string d = tmpDir("glob");
  for (const char* f : {"b.pcd", "a.pcd", "C.pcd", "x.txt"}) writeText(d + "/" + f, "x");
  EXPECT_EQ(std::system(("mkdir -p '" + d + "/dir.pcd'").c_str()), 0);  // directories are not inputs
  const auto got = expandInputs({d + "/*.pcd", d + "/a.pcd"});
  EXPECT_EQ(got, (std::vector<std::string>{d + "/C.pcd", d + "/a.pcd", d + "/b.pcd"}));
  EXPECT_THROW(expandInputs({d + "/*.ply"}), InputError);
  EXPECT_THROW(expandInputs({d + "/missing.pcd"}), InputError);
}

// ---- runs ----------------------------------------------------------------------------------------

TEST(Batch, ParallelRunEqualsSequentialRun) {
  const std::string d = tmpDir("par");
  const std::string in = makeInputs(d, 12);
  const Pipeline p = cropPipeline(d);
  BatchOptions o;
  o.inputs = expandInputs({in + "/*.pcd"});
  o.out_dir = d + "/seq";
  std::size_t calls = 0;
  o.progress = [&calls](const BatchProgress& pr) {
    ++calls;
    EXPECT_EQ(pr.done, calls);
    EXPECT_EQ(pr.total, 12u);
  };
  const BatchResult seq = runBatch(p, o);
  EXPECT_EQ(calls, 12u);
  o.out_dir = d + "/par";
  o.threads = 3;
  o.progress = nullptr;
  const BatchResult par = runBatch(p, o);
  ASSERT_EQ(seq.ok, 12u);
  ASSERT_EQ(par.ok, 12u);
  for (int i = 0; i < 12; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "c%03d_crop.pcd", i);
    const std::string a = slurp(d + "/seq/" + name), b = slurp(d + "/par/" + name);
    ASSERT_FALSE(a.empty()) << name;
    EXPECT_EQ(a, b) << name;
    // Independent check of the crop: the points of the input inside the box.
    const OrganizedCloud src = readCloudPcd(o.inputs[static_cast<std::size_t>(i)]);
    std::size_t inside = 0;
    for (const auto& q : src.points)
      inside += std::isfinite(q.x) && q.x >= -1 && q.x <= 1 && q.y >= -1 && q.y <= 1 && q.z >= 0 && q.z <= 3;
    EXPECT_EQ(readCloudPcd(d + "/par/" + name).validCount(), inside) << name;
  }
  // Same file names in both directories (outputs, summaries, records; the manifest).
  EXPECT_EQ(listDir(d + "/seq"), listDir(d + "/par"));
  EXPECT_EQ(listDir(d + "/par").size(), 12u * 3 + 1);
  const auto m = readJson(d + "/par/batch-manifest.json");
  EXPECT_EQ(m["kind"], "rangenav.batch-manifest");
  EXPECT_EQ(m["threads"], 3);
  ASSERT_EQ(m["inputs"].size(), 12u);
  for (std::size_t i = 0; i < 12; ++i) {
    EXPECT_EQ(m["inputs"][i]["input"], o.inputs[i]);  // sorted order, whatever finished first
    EXPECT_EQ(m["inputs"][i]["status"], "ok");
    ASSERT_EQ(m["inputs"][i]["outputs"].size(), 2u);
    for (const auto& out : m["inputs"][i]["outputs"]) EXPECT_EQ(out["xxh3_64"], checksum(slurp(out["path"].get<std::string>())));
    EXPECT_EQ(m["inputs"][i]["stages"].size(), 4u);
  }
  EXPECT_EQ(m["stage_totals"].size(), 4u);
  EXPECT_EQ(m["stage_totals"][1]["tag"], "crop");
}

TEST(Batch, AFailingInputIsReportedAndTheOthersSucceed) {
  const std::string d = tmpDir("fail");
  const std::string in = makeInputs(d, 6);
  writeText(in + "/c003.pcd", "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 9\nHEIGHT 9\n"
                              "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 81\nDATA binary\nshort");  // header lies about the size
  writeText(in + "/c004.pcd", "junk\n");
  BatchOptions o;
  o.inputs = expandInputs({in + "/*.pcd"});
  o.out_dir = d + "/out";
  o.threads = 2;
  const BatchResult r = runBatch(cropPipeline(d), o);
  EXPECT_EQ(r.ok, 4u);
  EXPECT_EQ(r.failed, 2u);
  const auto m = readJson(r.manifest);
  EXPECT_EQ(m["counts"]["failed"], 2);
  for (std::size_t i = 0; i < 6; ++i) {
    const auto& rec = m["inputs"][i];
    const bool bad = i == 3 || i == 4;
    EXPECT_EQ(rec["status"], bad ? "failed" : "ok") << i;
    if (bad) {
      EXPECT_NE(rec["error"].get<std::string>().find(o.inputs[i]), std::string::npos) << rec["error"];
      EXPECT_TRUE(rec["outputs"].empty());
      EXPECT_FALSE(exists(d + "/out/c00" + std::to_string(i) + "_crop.pcd"));
    } else {
      EXPECT_TRUE(exists(d + "/out/c00" + std::to_string(i) + "_crop.pcd"));
    }
  }
  // The per-input record says the same.
  const auto rec = readJson(d + "/out/c004.batch.json");
  EXPECT_EQ(rec["kind"], "rangenav.batch-input");
  EXPECT_EQ(rec["status"], "failed");
  EXPECT_FALSE(rec["error"].get<std::string>().empty());
}

TEST(Batch, ResumeSkipsVerifiedInputsAndRerunsTheRest) {
  const std::string d = tmpDir("resume");
  const std::string in = makeInputs(d, 5);
  const Pipeline p = cropPipeline(d);
  BatchOptions o;
  o.inputs = expandInputs({in + "/*.pcd"});
  o.out_dir = d + "/out";
  ASSERT_EQ(runBatch(p, o).ok, 5u);
  const std::string good = slurp(d + "/out/c001_crop.pcd");

  // Damage: same size, other bytes (c001); record removed (c002); input changed (c003);
  // a stale temporary of a dead process beside c000's output.
  std::string bad = good;
  bad[bad.size() / 2] = static_cast<char>(bad[bad.size() / 2] ^ 0x5a);
  writeText(d + "/out/c001_crop.pcd", bad);
  std::remove((d + "/out/c002.batch.json").c_str());
  writeCloudPcd(in + "/c003.pcd", randomCloud(999, 16, 16));
  pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);  // a pid that no longer exists
  const std::string stale = d + "/out/c000_crop.pcd.tmp." + std::to_string(child) + ".0";
  const std::string staged = d + "/out/.c000_crop.pcd.tmp." + std::to_string(child) + ".1.pcd";
  const std::string mine = d + "/out/.c000_crop.pcd.tmp." + std::to_string(::getpid()) + ".2.pcd";  // a live process's
  writeText(stale, "partial");
  writeText(staged, "partial");
  writeText(mine, "partial");

  o.resume = true;
  const BatchResult r = runBatch(p, o);
  EXPECT_EQ(r.skipped, 2u);  // c000, c004
  EXPECT_EQ(r.ok, 3u);
  EXPECT_EQ(r.records[0].status, InputStatus::Skipped);
  EXPECT_EQ(r.records[1].status, InputStatus::Ok);
  EXPECT_EQ(r.records[2].status, InputStatus::Ok);
  EXPECT_EQ(r.records[3].status, InputStatus::Ok);
  EXPECT_EQ(r.records[4].status, InputStatus::Skipped);
  EXPECT_EQ(r.records[0].outputs.size(), 2u);  // skipped inputs still list their outputs
  EXPECT_EQ(slurp(d + "/out/c001_crop.pcd"), good);
  EXPECT_FALSE(exists(stale));
  EXPECT_FALSE(exists(staged));
  EXPECT_TRUE(exists(mine));
  std::remove(mine.c_str());
  // Another pipeline (--set) verifies nothing.
  writeText(d + "/crop2.yaml", kCropPipeline);
  const Pipeline p2 = loadPipeline(d + "/crop.yaml", {"crop.max_m=[1, 1, 2]"});
  EXPECT_NE(pipelineFingerprint(p2), pipelineFingerprint(p));
  EXPECT_EQ(pipelineFingerprint(loadPipeline(d + "/crop2.yaml")), pipelineFingerprint(p));
  const BatchResult r2 = runBatch(p2, o);
  EXPECT_EQ(r2.ok, 5u);
  EXPECT_EQ(r2.skipped, 0u);
}

TEST(Batch, OutputClashesAreRejectedBeforeAnythingRuns) {
  const std::string d = tmpDir("clash");
  makeInputs(d, 2);
  EXPECT_EQ(std::system(("mkdir -p '" + d + "/other' && cp '" + d + "/in/c000.pcd' '" + d + "/other/c000.pcd'").c_str()), 0);
  BatchOptions o;
  o.inputs = expandInputs({d + "/in/*.pcd", d + "/other/*.pcd"});
  o.out_dir = d + "/out";
  try {
    runBatch(cropPipeline(d), o);
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("both write"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(exists(d + "/out/c001_crop.pcd"));
  // A writer without {stem} writes one file for every input.
  writeText(d + "/one.yaml", "- {type: readers.pcd}\n- {type: writers.pcd, params: {filename: all.pcd}}\n");
  o.inputs = expandInputs({d + "/in/*.pcd"});
  EXPECT_THROW(runBatch(loadPipeline(d + "/one.yaml"), o), InputError);
  // Outputs onto the inputs.
  writeText(d + "/same.yaml", "- {type: readers.pcd}\n- {type: writers.pcd, params: {filename: '{stem}.pcd'}}\n");
  o.out_dir = d + "/in";
  EXPECT_THROW(runBatch(loadPipeline(d + "/same.yaml"), o), InputError);
  o.out_dir = d + "/out";
  o.threads = 0;
  EXPECT_THROW(runBatch(cropPipeline(d), o), InputError);
}

/// Random clouds -> occupancy -> plan -> writers.grid (map YAML + PGM, safe map, path) + summary.
std::string gridPipeline(const std::string& grid_params) {
  return "- {type: readers.pcd}\n"
         "- {type: mapping.occupancy, params: {resolution_m: 0.1, min_m: [-2, -2, -0.5], max_m: [2, 2, 4.5], require_floor: false}}\n"
         "- {type: planning.plan, params: {start_m: [0, 0], goal_m: [1, 1], robot_radius_m: 0.1, blind_radius_m: 0.5, "
         "clearance_cap_m: 0.5}}\n"
         "- {type: writers.grid, tag: grid, params: " +
         grid_params + "}\n- {type: writers.summary}\n";
}

TEST(Batch, EveryOutputOfAWriterIsCheckedForClashesBeforeAnythingRuns) {
  const std::string d = tmpDir("gridclash");
  const std::string in = makeInputs(d, 3);
  writeText(d + "/grid.yaml", gridPipeline("{safe_map: safe.ppm}"));  // the map has {stem}, the safe map not
  BatchOptions o;
  o.inputs = expandInputs({in + "/*.pcd"});
  o.out_dir = d + "/out";
  try {
    runBatch(loadPipeline(d + "/grid.yaml"), o);
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    EXPECT_NE(msg.find(d + "/grid.yaml:4"), std::string::npos) << msg;
    EXPECT_NE(msg.find("key 'safe_map'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("every input would write '" + d + "/out/safe.ppm'"), std::string::npos) << msg;
  }
  EXPECT_FALSE(exists(d + "/out"));  // nothing ran, nothing was created
  // The same file named twice by one stage, and the PGM beside a map clashing with another writer.
  writeText(d + "/twice.yaml", gridPipeline("{safe_map: '{stem}.x.ppm', path: '{stem}.x.ppm'}"));
  EXPECT_THROW(runBatch(loadPipeline(d + "/twice.yaml"), o), ConfigError);
  writeText(d + "/pgm.yaml", gridPipeline("{filename: '{stem}.map.yaml'}") + "- {type: writers.snapshot, inputs: grid, params: {filename: '{stem}.map.pgm'}}\n");
  try {
    validatePipeline(loadPipeline(d + "/pgm.yaml"), RunOptions{o.inputs.front(), o.out_dir});
    ADD_FAILURE() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("as stage 'grid' (writers.grid) does"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(exists(d + "/out"));
}

TEST(Batch, ResumeVerifiesEveryOutputOfAWriter) {
  const std::string d = tmpDir("gridresume");
  const std::string in = makeInputs(d, 3);
  writeText(d + "/grid.yaml", gridPipeline("{}"));
  const Pipeline p = loadPipeline(d + "/grid.yaml");
  BatchOptions o;
  o.inputs = expandInputs({in + "/*.pcd"});
  o.out_dir = d + "/out";
  const BatchResult first = runBatch(p, o);
  ASSERT_EQ(first.ok, 3u) << first.records[0].error;
  // Every file writers.grid wrote is in the record, with its checksum.
  for (const auto& r : first.records) {
    std::set<std::string> names;
    for (const auto& out : r.outputs) names.insert(out.path.substr(out.path.find_last_of('/') + 1));
    const std::string s = r.input.substr(r.input.find_last_of('/') + 1, 4);
    EXPECT_EQ(names, (std::set<std::string>{s + ".map.yaml", s + ".map.pgm", s + ".safe.ppm", s + ".path.json", s + ".summary.json"}));
  }
  const std::string safe = slurp(d + "/out/c001.safe.ppm");
  ASSERT_FALSE(safe.empty());
  std::remove((d + "/out/c001.safe.ppm").c_str());
  o.resume = true;
  const BatchResult again = runBatch(p, o);
  EXPECT_EQ(again.records[0].status, InputStatus::Skipped);
  EXPECT_EQ(again.records[1].status, InputStatus::Ok);  // its safe map was gone
  EXPECT_EQ(again.records[2].status, InputStatus::Skipped);
  EXPECT_EQ(slurp(d + "/out/c001.safe.ppm"), safe);
  // The PGM beside the map counts as much as the map.
  std::remove((d + "/out/c002.map.pgm").c_str());
  const BatchResult third = runBatch(p, o);
  EXPECT_EQ(third.skipped, 2u);
  EXPECT_EQ(third.records[2].status, InputStatus::Ok);
}

TEST(Batch, AStopRequestEndsTheBatchWithAManifestOfWhatIsDone) {
  const std::string d = tmpDir("stop");
  const std::string in = makeInputs(d, 6);
  const Pipeline p = cropPipeline(d);
  BatchOptions o;
  o.inputs = expandInputs({in + "/*.pcd"});
  o.out_dir = d + "/out";
  o.threads = 2;
  clearStopRequest();
  std::size_t finished = 0;
  o.progress = [&finished](const BatchProgress&) {
    if (++finished == 1) requestStop(SIGTERM);  // as the CLI's handler does
  };
  const BatchResult r = runBatch(p, o);
  clearStopRequest();
  EXPECT_EQ(r.stop_signal, SIGTERM);
  EXPECT_GE(r.ok, 1u);
  EXPECT_LE(r.ok, 2u);               // the first input, and at most the one running beside it
  EXPECT_GE(r.interrupted, 4u);
  EXPECT_EQ(r.ok + r.interrupted, 6u);
  const auto m = readJson(r.manifest);
  EXPECT_EQ(m["interrupted_by"], "SIGTERM");
  EXPECT_EQ(m["counts"]["interrupted"].get<std::size_t>(), r.interrupted);
  for (std::size_t i = 0; i < 6; ++i) {
    const auto& rec = m["inputs"][i];
    const std::string stem = "c00" + std::to_string(i);
    if (rec["status"] == "ok") {
      EXPECT_TRUE(exists(d + "/out/" + stem + ".batch.json")) << stem;
      for (const auto& out : rec["outputs"]) EXPECT_EQ(out["xxh3_64"], checksumFile(out["path"].get<std::string>()));
    } else {
      EXPECT_EQ(rec["status"], "interrupted") << stem;
      EXPECT_FALSE(exists(d + "/out/" + stem + ".batch.json")) << stem;
      EXPECT_FALSE(exists(d + "/out/" + stem + "_crop.pcd")) << stem;
    }
  }
  for (const auto& f : listDir(d + "/out")) EXPECT_EQ(f.find(".tmp."), std::string::npos) << f;
  // A run cut short between two stages throws Interrupted and leaves nothing.
  requestStop(SIGINT);
  try {
    runPipeline(p, RunOptions{o.inputs[0], d + "/single"});
    ADD_FAILURE() << "expected Interrupted";
  } catch (const Interrupted& e) {
    EXPECT_EQ(e.signal(), SIGINT);
  }
  clearStopRequest();
  EXPECT_FALSE(exists(d + "/single"));
  // --resume finishes the batch.
  o.resume = true;
  o.progress = nullptr;
  const BatchResult rest = runBatch(p, o);
  EXPECT_EQ(rest.stop_signal, 0);
  EXPECT_EQ(rest.skipped, r.ok);
  EXPECT_EQ(rest.ok, r.interrupted);
  EXPECT_FALSE(readJson(rest.manifest).contains("interrupted_by"));
}

TEST(Batch, StaleTemporariesAreRemovedWithOrWithoutResume) {
  const std::string d = tmpDir("staletmp");
  const std::string in = makeInputs(d, 2);
  EXPECT_EQ(std::system(("mkdir -p '" + d + "/out'").c_str()), 0);
  pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);  // a pid that no longer exists
  const std::string dead = std::to_string(child);
  const std::vector<std::string> stale = {".scan04.pcd.tmp." + dead + ".5.pcd", "c000.batch.json.tmp." + dead + ".2"};
  for (const auto& f : stale) writeText(d + "/out/" + f, "partial");
  writeText(d + "/out/notes.tmp.txt", "the user's");
  BatchOptions o;
  o.inputs = expandInputs({in + "/*.pcd"});
  o.out_dir = d + "/out";
  ASSERT_EQ(runBatch(cropPipeline(d), o).ok, 2u);
  for (const auto& f : stale) EXPECT_FALSE(exists(d + "/out/" + f)) << f;
  EXPECT_TRUE(exists(d + "/out/notes.tmp.txt"));
}

TEST(Batch, AFailedRunLeavesNoDirectoryItCreated) {
  const std::string d = tmpDir("nodir");
  const std::string in = makeInputs(d, 1);
  // The directories it made go again, innermost first.
  EXPECT_THROW(runPipeline(cropPipeline(d), RunOptions{in + "/missing.pcd", d + "/a/b"}), InputError);
  EXPECT_FALSE(exists(d + "/a"));
  // One that existed stays, and so does one that holds something else.
  EXPECT_EQ(std::system(("mkdir -p '" + d + "/kept'").c_str()), 0);
  EXPECT_THROW(runPipeline(cropPipeline(d), RunOptions{in + "/missing.pcd", d + "/kept/new"}), InputError);
  EXPECT_TRUE(exists(d + "/kept"));
  EXPECT_FALSE(exists(d + "/kept/new"));
  // A successful run keeps what it made.
  ASSERT_NO_THROW(runPipeline(cropPipeline(d), RunOptions{in + "/c000.pcd", d + "/made/here"}));
  EXPECT_TRUE(exists(d + "/made/here/c000_crop.pcd"));
}

TEST(Batch, MergesShardManifestsAndRejectsOverlaps) {
  const std::string d = tmpDir("merge");
  const std::string in = makeInputs(d, 7);
  const Pipeline p = cropPipeline(d);
  BatchOptions o;
  o.inputs = expandInputs({in + "/*.pcd"});
  o.out_dir = d + "/out";
  std::vector<std::string> manifests;
  for (int k = 0; k < 3; ++k) {
    o.shard = {k, 3};
    manifests.push_back(runBatch(p, o).manifest);
  }
  std::vector<std::string> files = manifests;
  files.push_back(d + "/out/c000.summary.json");  // other JSON: ignored
  files.push_back(d + "/out/c000.batch.json");
  const MergeResult m = mergeManifests(files, d + "/all.json");
  EXPECT_EQ(m.manifests, 3u);
  EXPECT_EQ(m.ignored.size(), 2u);
  EXPECT_EQ(m.inputs, 7u);
  EXPECT_EQ(m.ok, 7u);
  EXPECT_TRUE(m.missing_shards.empty());
  const auto all = readJson(d + "/all.json");
  ASSERT_EQ(all["inputs"].size(), 7u);
  for (std::size_t i = 0; i < 7; ++i) EXPECT_EQ(all["inputs"][i]["input"], o.inputs[i]);

  // The same shard twice; an input in two manifests (an unsharded run beside the shards).
  EXPECT_THROW(mergeManifests({manifests[0], manifests[0]}, d + "/x.json"), InputError);
  o.shard = {0, 1};
  o.out_dir = d + "/whole";
  const std::string whole = runBatch(p, o).manifest;
  EXPECT_THROW(mergeManifests({manifests[1], whole}, d + "/x.json"), InputError);
  EXPECT_FALSE(exists(d + "/x.json"));
  // A missing shard is reported.
  const MergeResult part = mergeManifests({manifests[0], manifests[2]}, d + "/part.json");
  EXPECT_EQ(part.missing_shards, std::vector<int>{1});
  // No manifest at all; not JSON.
  EXPECT_THROW(mergeManifests({d + "/out/c000.summary.json"}, d + "/x.json"), InputError);
  writeText(d + "/bad.json", "{oops");
  EXPECT_THROW(mergeManifests({manifests[0], d + "/bad.json"}, d + "/x.json"), FormatError);
  // The output among the inputs (OUT/*.json -o OUT/all.json run twice) is left out.
  EXPECT_EQ(mergeManifests({manifests[0], manifests[1], manifests[2], d + "/all.json"}, d + "/all.json").inputs, 7u);
}

}  // namespace
}  // namespace rangenav
