// Batch runs through the CLI as a user runs them: exit codes and log lines, --shards from the
// environment, GNU parallel over 4 shards against one run, SIGKILL halfway then --resume.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <thread>

#include "pipeline/Batch.hpp"
#include "tests/pipeline/test_batch_util.hpp"

namespace rangenav {
namespace {

using namespace batchtest;

struct CliRun {
  int status = -1;
  std::string out, err;
};

CliRun cli(const std::string& args, const std::string& env = "") {
  static int n = 0;
  const std::string base = ::testing::TempDir() + "rangenav_batch_cli_" + std::to_string(::getpid()) + "_" + std::to_string(n++);
  const int rc = std::system((env + " " + RANGENAV_CLI + " " + args + " >" + base + ".out 2>" + base + ".err").c_str());
  CliRun r;
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.out = slurp(base + ".out");
  r.err = slurp(base + ".err");
  std::remove((base + ".out").c_str());
  std::remove((base + ".err").c_str());
  return r;
}

TEST(BatchCli, ExitStatusSaysWhetherAnyInputFailed) {
  const std::string d = tmpDir("cli");
  const std::string in = makeInputs(d, 4);
  writeText(d + "/crop.yaml", kCropPipeline);
  CliRun r = cli("run " + d + "/crop.yaml --inputs '" + in + "/*.pcd' --out " + d + "/ok -j 2");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("4 ok, 0 failed"), std::string::npos) << r.out;  // `run --inputs` is batch mode
  // stderr is not a terminal here: one plain line per input.
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 4) << r.err;
  EXPECT_NE(r.err.find("[4/4]"), std::string::npos) << r.err;
  EXPECT_TRUE(exists(d + "/ok/batch-manifest.json"));

  writeText(in + "/c002.pcd", "junk\n");
  r = cli("batch " + d + "/crop.yaml --inputs '" + in + "/*.pcd' --out " + d + "/bad -j 2");
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.out.find("3 ok, 1 failed"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("failed " + in + "/c002.pcd"), std::string::npos) << r.err;
  EXPECT_EQ(readJson(d + "/bad/batch-manifest.json")["counts"]["failed"], 1);

  // Bad usage: exit 2, one line, nothing written.
  r = cli("batch " + d + "/crop.yaml --inputs '" + in + "/*.ply' --out " + d + "/none");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  writeText(d + "/broken.yaml", "- {type: readers.pcd}\n- {type: filters.voxel, params: {leaf_m: -1}}\n");
  r = cli("batch " + d + "/broken.yaml --inputs '" + in + "/*.pcd' --out " + d + "/none");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("broken.yaml:2"), std::string::npos) << r.err;
  r = cli("batch " + d + "/crop.yaml --inputs '" + in + "/*.pcd' --out " + d + "/none --shard 4/4");
  EXPECT_EQ(r.status, 2);
  r = cli("batch " + d + "/crop.yaml --inputs '" + in + "/*.pcd' --out " + d + "/none --shards 4");  // no index in the environment
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_FALSE(exists(d + "/none"));
  // --shards with a Kubernetes completion index.
  r = cli("batch " + d + "/crop.yaml --inputs '" + in + "/*.pcd' --out " + d + "/k8s --shards 2", "JOB_COMPLETION_INDEX=1");
  EXPECT_EQ(r.status, 0) << r.err;  // shard 1 of 2 holds c001 and c003; the junk c002 is in shard 0
  EXPECT_NE(r.out.find("2 ok, 0 failed"), std::string::npos) << r.out;
  EXPECT_TRUE(exists(d + "/k8s/batch-manifest.shard-1-of-2.json"));
}

TEST(BatchCli, GnuParallelFourShardsGiveExactlyTheOutputsOfOneRun) {
  if (std::system("command -v parallel >/dev/null 2>&1") != 0) GTEST_SKIP() << "GNU parallel is not installed";
  const std::string d = tmpDir("gnu");
  const std::string in = makeInputs(d, 23);
  writeText(d + "/crop.yaml", kCropPipeline);
  const std::string args = "batch " + d + "/crop.yaml --inputs '" + in + "/*.pcd' ";
  ASSERT_EQ(cli(args + "--out " + d + "/one").status, 0);
  const std::string cmd = "parallel --will-cite --halt now,fail=1 -j 4 " + std::string(RANGENAV_CLI) + " " + args + "--out " + d +
                          "/four --shard {}/4 ::: 0 1 2 3 >/dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  CliRun m = cli("merge-manifests " + d + "/four/*.json -o " + d + "/four/all.json");
  ASSERT_EQ(m.status, 0) << m.err;
  EXPECT_NE(m.out.find("merged 4 manifests (23 inputs"), std::string::npos) << m.out;

  // Same files (apart from the manifests), the pipeline outputs byte for byte.
  auto one = listDir(d + "/one"), four = listDir(d + "/four");
  one.erase("batch-manifest.json");
  for (int k = 0; k < 4; ++k) EXPECT_EQ(four.erase("batch-manifest.shard-" + std::to_string(k) + "-of-4.json"), 1u) << k;
  EXPECT_EQ(four.erase("all.json"), 1u);
  EXPECT_EQ(one, four);
  EXPECT_EQ(one.size(), 23u * 3);
  for (const auto& f : one) {
    if (f.size() > 9 && f.compare(f.size() - 9, 9, "_crop.pcd") == 0) {
      EXPECT_EQ(slurp(d + "/one/" + f), slurp(d + "/four/" + f)) << f;
    }
  }
  // The merged manifest lists every input once, in the unsharded run's order, all ok.
  const auto a = readJson(d + "/one/batch-manifest.json"), b = readJson(d + "/four/all.json");
  ASSERT_EQ(a["inputs"].size(), b["inputs"].size());
  for (std::size_t i = 0; i < a["inputs"].size(); ++i) {
    EXPECT_EQ(a["inputs"][i]["input"], b["inputs"][i]["input"]);
    EXPECT_EQ(b["inputs"][i]["status"], "ok");
    EXPECT_EQ(a["inputs"][i]["outputs"][0]["fnv1a64"], b["inputs"][i]["outputs"][0]["fnv1a64"]);
  }
}

std::size_t countSuffix(const std::string& dir, const std::string& suffix) {
  std::size_t n = 0;
  for (const auto& f : listDir(dir)) n += f.size() >= suffix.size() && f.compare(f.size() - suffix.size(), suffix.size(), suffix) == 0;
  return n;
}

TEST(BatchCli, KilledHalfwayThenResumedEndsCompleteAndUncorrupted) {
  const std::string d = tmpDir("kill");
  constexpr int kInputs = 120;
  const std::string in = makeInputs(d, kInputs, 48, 48);
  writeText(d + "/p.yaml",
            "- {type: readers.pcd}\n- {type: filters.outliers, params: {mean_k: 16, stddev_mult: 1.0}}\n"
            "- {type: writers.pcd, params: {filename: '{stem}_clean.pcd', encoding: binary_compressed}}\n"
            "- {type: writers.summary}\n");
  const std::string out = d + "/out";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);
    ::dup2(null, 2);
    const std::string pattern = in + "/*.pcd", pipe = d + "/p.yaml";
    ::execl(RANGENAV_CLI, RANGENAV_CLI, "batch", pipe.c_str(), "--inputs", pattern.c_str(), "--out", out.c_str(), "-j", "2",
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Kill it once a few inputs are done.
  const auto t0 = std::chrono::steady_clock::now();
  while (countSuffix(out, ".batch.json") < 5 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120))
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  const std::size_t done_at_kill = countSuffix(out, ".batch.json");
  EXPECT_LT(done_at_kill, static_cast<std::size_t>(kInputs)) << "the batch finished before it was killed";
  EXPECT_FALSE(exists(out + "/batch-manifest.json"));

  const CliRun r = cli("batch " + d + "/p.yaml --inputs '" + in + "/*.pcd' --out " + out + " -j 2 --resume");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto m = readJson(out + "/batch-manifest.json");
  EXPECT_EQ(m["counts"]["ok"].get<std::size_t>() + m["counts"]["skipped"].get<std::size_t>(), static_cast<std::size_t>(kInputs));
  EXPECT_GE(m["counts"]["skipped"].get<std::size_t>(), done_at_kill);  // every record found was complete
  // Every output complete: it reads back, has the recorded checksum; no temporaries left.
  for (const auto& rec : m["inputs"]) {
    ASSERT_EQ(rec["outputs"].size(), 2u) << rec["input"];
    for (const auto& o : rec["outputs"]) {
      const std::string path = o["path"].get<std::string>();
      EXPECT_EQ(fnv1a64File(path), o["fnv1a64"]) << path;
      if (path.size() > 4 && path.compare(path.size() - 4, 4, ".pcd") == 0) {
        const OrganizedCloud c = readCloudPcd(path);
        EXPECT_EQ(c.rows * c.cols, static_cast<int>(c.size())) << path;
      } else {
        EXPECT_NO_THROW(readJson(path)) << path;
      }
    }
  }
  for (const auto& f : listDir(out)) EXPECT_EQ(f.find(".tmp."), std::string::npos) << f;
  EXPECT_EQ(countSuffix(out, "_clean.pcd"), static_cast<std::size_t>(kInputs));
  EXPECT_EQ(countSuffix(out, ".summary.json"), static_cast<std::size_t>(kInputs));
}

}  // namespace
}  // namespace rangenav
