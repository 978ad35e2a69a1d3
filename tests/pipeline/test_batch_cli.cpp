// Batch runs through the CLI as a user runs them: exit codes and log lines, --shards from the
// environment, GNU parallel over 4 shards against one run, SIGTERM / SIGINT / SIGKILL at a
// deterministic point (a test hook) then --resume, resume under another spelling of the inputs.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <tuple>
#include <vector>

#include "core/Paths.hpp"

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
    EXPECT_EQ(a["inputs"][i]["outputs"][0]["xxh3_64"], b["inputs"][i]["outputs"][0]["xxh3_64"]);
  }
}

std::size_t countSuffix(const std::string& dir, const std::string& suffix) {
  std::size_t n = 0;
  for (const auto& f : listDir(dir)) n += f.size() >= suffix.size() && f.compare(f.size() - suffix.size(), suffix.size(), suffix) == 0;
  return n;
}

/// How a child process ended, with what it printed.
struct Spawned {
  bool exited = false;
  int status = -1;  ///< exit status when exited
  int signal = 0;   ///< the signal that killed it otherwise
  std::string out, err;
};

/// Runs rangenav with `args` (no shell) in `cwd` ("" = here), with `env` added to the environment
/// and SIGINT/SIGTERM at their default actions (whatever the test runner's parent ignores).
Spawned spawn(const std::vector<std::string>& args, const std::vector<std::string>& env = {}, const std::string& cwd = "") {
  static int n = 0;
  const std::string base = ::testing::TempDir() + "rangenav_batch_spawn_" + std::to_string(::getpid()) + "_" + std::to_string(n++);
  std::vector<std::string> argv_s = {RANGENAV_CLI};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string out_path = base + ".out", err_path = base + ".err";
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (!cwd.empty() && ::chdir(cwd.c_str()) != 0) ::_exit(126);
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    const int o = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644), e = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(o, 1);
    ::dup2(e, 2);
    for (const auto& kv : env) ::putenv(const_cast<char*>(kv.c_str()));
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  Spawned r;
  int status = 0;
  if (pid > 0 && ::waitpid(pid, &status, 0) == pid) {
    r.exited = WIFEXITED(status);
    r.status = r.exited ? WEXITSTATUS(status) : -1;
    r.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  }
  r.out = slurp(out_path);
  r.err = slurp(err_path);
  std::remove(out_path.c_str());
  std::remove(err_path.c_str());
  return r;
}

std::string lastLine(const std::string& s) {
  const std::string t = s.empty() || s.back() != '\n' ? s : s.substr(0, s.size() - 1);
  const auto nl = t.find_last_of('\n');
  return nl == std::string::npos ? t : t.substr(nl + 1);
}

/// Files in `dir` that look like temporaries (ours or anyone's).
std::vector<std::string> temporaries(const std::string& dir) {
  std::vector<std::string> t;
  for (const auto& f : listDir(dir))
    if (f.find(".tmp.") != std::string::npos) t.push_back(f);
  return t;
}

/// Outliers (a k-d tree per input: enough work that a second worker is busy) + PCD + summary.
constexpr const char* kCleanPipeline =
    "- {type: readers.pcd}\n- {type: filters.outliers, params: {mean_k: 16, stddev_mult: 1.0}}\n"
    "- {type: writers.pcd, params: {filename: '{stem}_clean.pcd', encoding: binary_compressed}}\n"
    "- {type: writers.summary}\n";

/// Input file name -> {output file name -> checksum} from a manifest (names without directories).
std::map<std::string, std::map<std::string, std::string>> checksums(const nlohmann::json& manifest) {
  const auto name = [](const std::string& p) { return p.substr(p.find_last_of('/') + 1); };
  std::map<std::string, std::map<std::string, std::string>> out;
  for (const auto& rec : manifest["inputs"]) {
    auto& m = out[name(rec["input"].get<std::string>())];
    for (const auto& o : rec["outputs"]) m[name(o["path"].get<std::string>())] = o["xxh3_64"].get<std::string>();
  }
  return out;
}

TEST(BatchCli, SigtermAndSigintStopCleanlyWithAManifestOfWhatIsDone) {
  const std::string d = tmpDir("sigterm");
  constexpr int kInputs = 8;
  const std::string in = makeInputs(d, kInputs, 32, 32);
  writeText(d + "/p.yaml", kCleanPipeline);
  for (const auto& [name, number, status] : {std::tuple<std::string, int, int>{"TERM", SIGTERM, 143}, {"INT", SIGINT, 130}}) {
    const std::string out = d + "/out_" + name;
    // The test hook sends the signal right after the first input's record is written.
    const Spawned r = spawn({"batch", d + "/p.yaml", "--inputs", in + "/*.pcd", "--out", out, "-j", "2"},
                            {"RANGENAV_TEST_SIGNAL_AFTER_FIRST_INPUT=" + name});
    ASSERT_TRUE(r.exited) << name << " killed by signal " << r.signal;
    EXPECT_EQ(r.status, status) << name << ": " << r.err;
    EXPECT_EQ(r.out, "") << name;
    const std::string line = lastLine(r.err);
    EXPECT_EQ(line.rfind("rangenav: batch interrupted by SIG" + name + ": ", 0), 0u) << r.err;
    EXPECT_NE(line.find("manifest " + out + "/batch-manifest.json"), std::string::npos) << line;
    // The manifest: the done inputs marked ok (with verified outputs), the others interrupted.
    const auto m = readJson(out + "/batch-manifest.json");
    EXPECT_EQ(m["interrupted_by"], "SIG" + name);
    const std::size_t ok = m["counts"]["ok"].get<std::size_t>(), stopped = m["counts"]["interrupted"].get<std::size_t>();
    EXPECT_GE(ok, 1u);
    EXPECT_LE(ok, 2u);  // the first input, and at most the one running beside it
    EXPECT_EQ(ok + stopped, static_cast<std::size_t>(kInputs));
    for (const auto& rec : m["inputs"]) {
      const std::string stem = stemOf(rec["input"].get<std::string>());
      if (rec["status"] == "ok") {
        EXPECT_EQ(readJson(out + "/" + stem + ".batch.json")["status"], "ok") << stem;
        for (const auto& o : rec["outputs"]) EXPECT_EQ(checksumFile(o["path"].get<std::string>()), o["xxh3_64"]) << stem;
      } else {
        EXPECT_EQ(rec["status"], "interrupted") << stem;
        EXPECT_FALSE(exists(out + "/" + stem + ".batch.json")) << stem;
        EXPECT_FALSE(exists(out + "/" + stem + "_clean.pcd")) << stem;
      }
    }
    EXPECT_EQ(temporaries(out), std::vector<std::string>{}) << name;
    EXPECT_EQ(countSuffix(out, ".batch.json"), ok);
    // merge-manifests says the batch is not complete.
    EXPECT_EQ(cli("merge-manifests " + out + "/batch-manifest.json -o " + d + "/merged_" + name + ".json").status, 1);
    // --resume finishes it.
    const CliRun again = cli("batch " + d + "/p.yaml --inputs '" + in + "/*.pcd' --out " + out + " -j 2 --resume");
    ASSERT_EQ(again.status, 0) << again.err;
    const auto m2 = readJson(out + "/batch-manifest.json");
    EXPECT_EQ(m2["counts"]["skipped"].get<std::size_t>(), ok);
    EXPECT_EQ(m2["counts"]["ok"].get<std::size_t>(), stopped);
    EXPECT_FALSE(m2.contains("interrupted_by"));
  }
  // `run` over two inputs, SIGTERM after the first: the second stops before its first stage,
  // leaves nothing, one line, exit 143; the first keeps its outputs.
  const Spawned one = spawn({"run", d + "/p.yaml", in + "/c000.pcd", in + "/c001.pcd", "--out", d + "/single"},
                            {"RANGENAV_TEST_SIGNAL_AFTER_FIRST_INPUT=TERM"});
  EXPECT_EQ(one.status, 143) << one.err;
  EXPECT_EQ(one.err.rfind("rangenav: interrupted by SIGTERM before stage 'readers.pcd' (readers.pcd)", 0), 0u) << one.err;
  EXPECT_EQ(std::count(one.err.begin(), one.err.end(), '\n'), 1) << one.err;
  EXPECT_TRUE(exists(d + "/single/c000_clean.pcd"));
  EXPECT_FALSE(exists(d + "/single/c001_clean.pcd"));
  EXPECT_FALSE(exists(d + "/single/c001.summary.json"));
  EXPECT_EQ(temporaries(d + "/single"), std::vector<std::string>{});
  // The hook is for tests; a bad value is a usage error.
  const Spawned bad = spawn({"batch", d + "/p.yaml", "--inputs", in + "/*.pcd", "--out", d + "/bad"},
                            {"RANGENAV_TEST_SIGNAL_AFTER_FIRST_INPUT=HUP"});
  EXPECT_EQ(bad.status, 2) << bad.err;
}

TEST(BatchCli, KilledAfterTheFirstRecordThenResumedEqualsAnUninterruptedRun) {
  const std::string d = tmpDir("kill");
  constexpr int kInputs = 10;
  const std::string in = makeInputs(d, kInputs, 48, 48);
  // Two outputs per input that are the same bytes in every run (a summary holds timings).
  writeText(d + "/p.yaml",
            "- {type: readers.pcd}\n- {type: filters.outliers, params: {mean_k: 16, stddev_mult: 1.0}}\n"
            "- {type: writers.pcd, params: {filename: '{stem}_clean.pcd', encoding: binary_compressed}}\n"
            "- {type: writers.pcd, tag: ascii, params: {filename: '{stem}_clean.txt.pcd', encoding: ascii}}\n");
  const std::vector<std::string> args = {"batch", d + "/p.yaml", "--inputs", in + "/*.pcd", "-j", "2", "--out"};
  auto with = [&args](std::initializer_list<std::string> more) {
    std::vector<std::string> a = args;
    a.insert(a.end(), more);
    return a;
  };
  // The reference: one uninterrupted run.
  const Spawned ref = spawn(with({d + "/ref"}));
  ASSERT_EQ(ref.status, 0) << ref.err;

  // SIGKILL (no clean-up possible) right after the first input's record: a point every run
  // reaches, whatever the machine's speed.
  const std::string out = d + "/out";
  const Spawned killed = spawn(with({out}), {"RANGENAV_TEST_SIGNAL_AFTER_FIRST_INPUT=KILL"});
  ASSERT_FALSE(killed.exited) << killed.err;
  ASSERT_EQ(killed.signal, SIGKILL);
  const std::size_t records = countSuffix(out, ".batch.json");
  EXPECT_GE(records, 1u);
  EXPECT_LE(records, 2u);
  EXPECT_FALSE(exists(out + "/batch-manifest.json"));

  const Spawned resumed = spawn(with({out, "--resume"}));
  ASSERT_EQ(resumed.status, 0) << resumed.err;
  const auto m = readJson(out + "/batch-manifest.json");
  EXPECT_EQ(m["counts"]["skipped"].get<std::size_t>(), records);  // every record found was complete
  EXPECT_EQ(m["counts"]["ok"].get<std::size_t>(), kInputs - records);
  // Byte for byte what the uninterrupted run wrote: the same files, the same checksums.
  const auto ref_manifest = readJson(d + "/ref/batch-manifest.json");
  EXPECT_EQ(checksums(m), checksums(ref_manifest));
  EXPECT_EQ(checksums(m).size(), static_cast<std::size_t>(kInputs));
  for (const auto& [input, outs] : checksums(m)) {
    EXPECT_EQ(outs.size(), 2u) << input;
    for (const auto& [file, sum] : outs) {
      EXPECT_EQ(checksumFile(out + "/" + file), sum) << file;
      EXPECT_EQ(slurp(out + "/" + file), slurp(d + "/ref/" + file)) << file;
    }
  }
  EXPECT_EQ(listDir(out), listDir(d + "/ref"));  // and nothing else: the killed run's temporaries are gone
  EXPECT_EQ(temporaries(out), std::vector<std::string>{});
}

TEST(BatchCli, ResumeKnowsAnInputHoweverItsPathIsSpelled) {
  const std::string d = tmpDir("spelling");
  ASSERT_EQ(d.front(), '/');
  const std::string in = makeInputs(d, 4);
  writeText(d + "/crop.yaml", kCropPipeline);
  const Spawned abs = spawn({"batch", d + "/crop.yaml", "--inputs", in + "/*.pcd", "--out", d + "/out"});
  ASSERT_EQ(abs.status, 0) << abs.err;
  for (const std::string& pattern : {std::string("in/*.pcd"), std::string("./in/../in/c00?.pcd")}) {
    const Spawned rel = spawn({"batch", "crop.yaml", "--inputs", pattern, "--out", "out", "--resume"}, {}, d);
    ASSERT_EQ(rel.status, 0) << rel.err;
    const auto m = readJson(d + "/out/batch-manifest.json");
    EXPECT_EQ(m["counts"]["skipped"], 4) << pattern;
    EXPECT_EQ(m["counts"]["ok"], 0) << pattern;
  }
  // The content still counts: a changed input runs again under any spelling.
  writeCloudPcd(in + "/c002.pcd", randomCloud(77, 16, 16));
  const Spawned changed = spawn({"batch", "crop.yaml", "--inputs", "in/*.pcd", "--out", "out", "--resume"}, {}, d);
  ASSERT_EQ(changed.status, 0) << changed.err;
  EXPECT_EQ(readJson(d + "/out/batch-manifest.json")["counts"]["ok"], 1);
}

TEST(BatchCli, AWriterOutputWithoutStemIsAOneLineErrorBeforeAnythingRuns) {
  const std::string d = tmpDir("safeclash");
  EXPECT_EQ(std::system(("mkdir -p '" + d + "/in'").c_str()), 0);
  for (const char* f : {"a.range", "b.range", "c.range"}) writeText(d + "/in/" + f, "not read before the checks");
  const CliRun r = cli("batch " + testsupport::sourcePath("configs/pipelines/range-occupancy-plan.yaml") + " --inputs '" + d +
                       "/in/*.range' --set grid.safe_map=safe.ppm --out " + d + "/out");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("stage 'grid' (writers.grid): key 'safe_map'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("every input would write '" + d + "/out/safe.ppm'"), std::string::npos) << r.err;
  EXPECT_FALSE(exists(d + "/out"));
}

TEST(BatchCli, StaleTemporariesOfKilledRunsAreRemovedByTheNextRun) {
  const std::string d = tmpDir("stalecli");
  const std::string in = makeInputs(d, 2);
  writeText(d + "/crop.yaml", kCropPipeline);
  EXPECT_EQ(std::system(("mkdir -p '" + d + "/out'").c_str()), 0);
  pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);
  const std::string stale = d + "/out/.c000_crop.pcd.tmp." + std::to_string(child) + ".5.pcd";
  const std::string other = d + "/out/c000_crop.pcd.tmp.notes";
  writeText(stale, "partial");
  writeText(other, "someone else's");
  const CliRun r = cli("run " + d + "/crop.yaml " + in + "/c001.pcd --out " + d + "/out");  // not batch, no --resume
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_FALSE(exists(stale));
  EXPECT_TRUE(exists(other));
}

}  // namespace
}  // namespace rangenav
