// Batch mode of `run` (--inputs, -j, --resume, --shard, --shards) and the merge-manifests verb.
#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <sstream>

#include "apps/Commands.hpp"
#include "apps/Console.hpp"
#include "core/Error.hpp"
#include "core/Format.hpp"
#include "core/Interrupt.hpp"
#include "pipeline/Batch.hpp"
#include "pipeline/Pipeline.hpp"

namespace rangenav::cli {

namespace {

std::string clock(double s) {
  if (!(s >= 0) || s > 1e7) return "--:--";
  const long t = static_cast<long>(s + 0.5);
  std::ostringstream o;
  if (t >= 3600) o << t / 3600 << ":" << std::setw(2) << std::setfill('0') << (t / 60) % 60;
  else o << t / 60;
  o << ":" << std::setw(2) << std::setfill('0') << t % 60;
  return o.str();
}

std::string oneLine(std::string s) {
  for (auto& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

/// Progress on stderr: a bar redrawn in place on a terminal, one plain line per input otherwise.
class ProgressDisplay {
public:
  explicit ProgressDisplay(bool tty) : tty_(tty) {}

  void operator()(const BatchProgress& p) {
    const InputRecord& r = *p.last;
    const double rate = p.elapsed_s > 0 ? static_cast<double>(p.done) / p.elapsed_s : 0.0;
    const double eta = rate > 0 ? static_cast<double>(p.total - p.done) / rate : -1.0;
    std::ostringstream line;
    if (!tty_) {
      line << "rangenav: [" << p.done << "/" << p.total << "] " << toString(r.status) << " " << r.input;
      if (r.status == InputStatus::Ok) line << " (" << formatDuration(r.seconds) << ")";
      if (r.status == InputStatus::Skipped) line << " (outputs verified)";
      if (r.status == InputStatus::Failed) line << ": " << oneLine(r.error);
      line << "\n";
      std::cerr << line.str() << std::flush;
      return;
    }
    if (r.status == InputStatus::Failed) line << "\r\033[Kfailed " << r.input << ": " << oneLine(r.error) << "\n";
    constexpr int width = 30;
    const int filled = p.total ? static_cast<int>(width * p.done / p.total) : width;
    line << "\r\033[K[" << std::string(static_cast<std::size_t>(filled), '#') << std::string(static_cast<std::size_t>(width - filled), '-')
         << "] " << p.done << "/" << p.total << "  " << p.failed << " failed";
    if (p.skipped) line << "  " << p.skipped << " skipped";
    line << "  " << std::fixed << std::setprecision(2) << rate << " files/s  ETA " << clock(eta);
    if (p.done == p.total) line << "\n";
    std::cerr << line.str() << std::flush;
  }

private:
  bool tty_;
};

}  // namespace

std::shared_ptr<BatchCliOptions> addBatchOptions(CLI::App& run) {
  auto b = std::make_shared<BatchCliOptions>();
  run.add_option("--inputs", b->patterns,
                 "Batch mode: input files or quoted glob patterns ('DIR/*.pcd'), expanded and sorted; "
                 "exit status 0 if every input succeeded, 1 if any failed, 2 for bad usage (docs/batch.md)");
  run.add_option("-j,--jobs", b->jobs, "Batch mode: inputs run in parallel")->capture_default_str();
  run.add_flag("--resume", b->resume, "Batch mode: skip inputs whose outputs are complete and verified (size and checksum)");
  run.add_option("--shard", b->shard, "Batch mode: run only shard I of N (I/N, 0 <= I < N): inputs whose sorted position mod N is I");
  run.add_option("--shards", b->shards,
                 "Batch mode: N shards, the index taken from SLURM_ARRAY_TASK_ID (minus SLURM_ARRAY_TASK_MIN) or JOB_COMPLETION_INDEX");
  b->run = &run;
  return b;
}

bool BatchCliOptions::active() const {
  if (!patterns.empty()) return true;
  for (const char* name : {"--jobs", "--resume", "--shard", "--shards"})
    if (run && run->count(name) > 0) return true;
  return false;
}

void runBatchCommand(const BatchCliOptions& b, const std::string& pipeline_file, const std::vector<std::string>& sets,
                     const std::vector<std::string>& positional, const std::string& out, bool validate) {
  if (!b.shard.empty() && b.shards != 0) throw InputError("--shard and --shards: give one of them");
  std::vector<std::string> patterns = positional;
  patterns.insert(patterns.end(), b.patterns.begin(), b.patterns.end());
  if (patterns.empty()) throw InputError("batch mode (-j, --resume, --shard, --shards) needs --inputs");
  const Pipeline p = loadPipeline(pipeline_file, sets);

  BatchOptions o;
  o.inputs = expandInputs(patterns);
  o.out_dir = out;
  o.threads = b.jobs;
  o.resume = b.resume;
  if (!b.shard.empty()) o.shard = parseShard(b.shard);
  else if (b.shards != 0) o.shard = shardFromEnvironment(b.shards);

  if (validate) {
    RunOptions ro;
    ro.input = o.inputs.front();
    ro.out_dir = out;
    validatePipeline(p, ro);
    ResultJson j = {{"pipeline", pipeline_file}, {"valid", true}, {"stages", p.stages.size()}, {"inputs", o.inputs.size()}};
    printResult(j, [](const ResultJson& j) {
      return j["pipeline"].get<std::string>() + ": valid (" + j["stages"].dump() + " stages, " + j["inputs"].dump() +
             " inputs)\n";
    });
    return;
  }
  ProgressDisplay display(::isatty(STDERR_FILENO) == 1);
  const int test_signal = testSignalAfterFirstInput();
  const bool quiet = console().verbosity == Verbosity::Quiet;
  o.progress = [&display, test_signal, quiet](const BatchProgress& pr) {
    if (!quiet) display(pr);
    if (test_signal != 0 && pr.done == 1) ::raise(test_signal);
  };
  stopCooperatively();  // SIGINT/SIGTERM: no new inputs, running ones stop between stages
  const BatchResult r = runBatch(p, o);
  if (r.stop_signal != 0) {
    std::cout.flush();
    if (::isatty(STDERR_FILENO) == 1) std::cerr << "\n";  // below the progress bar
    std::cerr << "rangenav: batch interrupted by " << signalName(r.stop_signal) << ": " << r.ok + r.failed + r.skipped << " of "
              << r.records.size() << " inputs done (" << r.ok << " ok, " << r.failed << " failed, " << r.skipped << " skipped), "
              << r.interrupted << " not run; manifest " << r.manifest << " (run again with --resume to finish)\n";
    std::cerr.flush();
    std::exit(128 + r.stop_signal);  // 130 for SIGINT, 143 for SIGTERM
  }

  const std::size_t processed = r.ok + r.failed;
  ResultJson j;
  j["pipeline"] = pipeline_file;
  j["inputs"] = r.records.size();
  j["shard"] = o.shard.count > 1 ? ResultJson{{"index", o.shard.index}, {"count", o.shard.count}, {"of_inputs", o.inputs.size()}}
                                 : ResultJson(nullptr);
  j["ok"] = r.ok;
  j["failed"] = r.failed;
  j["skipped"] = r.skipped;
  j["seconds"] = r.seconds;
  j["files_per_second"] = r.seconds > 0 ? static_cast<double>(processed) / r.seconds : 0.0;
  j["jobs"] = o.threads;
  j["manifest"] = r.manifest;
  j["failed_inputs"] = ResultJson::array();
  for (const InputRecord& rec : r.records)
    if (rec.status == InputStatus::Failed) j["failed_inputs"].push_back({{"input", rec.input}, {"error", rec.error}});
  printResult(j, [](const ResultJson& j) {
    std::ostringstream t;
    t << "batch " << j["pipeline"].get<std::string>() << ": " << j["inputs"] << " inputs";
    if (!j["shard"].is_null())
      t << " (shard " << j["shard"]["index"] << "/" << j["shard"]["count"] << " of " << j["shard"]["of_inputs"] << ")";
    t << ": " << j["ok"] << " ok, " << j["failed"] << " failed, " << j["skipped"] << " skipped in "
      << formatDuration(num(j["seconds"])) << " (" << std::setprecision(3) << num(j["files_per_second"]) << " files/s, -j "
      << j["jobs"] << "); manifest " << j["manifest"].get<std::string>() << "\n";
    return t.str();
  });
  if (r.failed > 0) {
    std::cout.flush();
    std::cerr.flush();
    std::exit(1);  // documented: 1 = the batch ran, some inputs failed (see the manifest)
  }
}

void addBatchCommand(CLI::App& app) {
  struct Opts {
    std::string pipeline, out = ".";
    std::vector<std::string> inputs, sets;
    bool validate = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = app.add_subcommand("batch",
                                   "Run a pipeline over many inputs in parallel (--inputs 'DIR/*.pcd' -j N; --resume, --shard I/N); "
                                   "exit status 0 if every input succeeded, 1 if any failed, 2 for bad usage (docs/batch.md)");
  c->add_option("pipeline", o->pipeline, "Pipeline YAML file")->required();
  c->add_option("files", o->inputs, "More input files (beside --inputs)");
  c->add_option("-o,--out,--output", o->out, "Directory for outputs, per-input records and the manifest")->capture_default_str();
  c->add_option("--set", o->sets, "Override a parameter: TAG.PARAM=VALUE (VALUE in YAML: 7, true, [0, 0, 1])");
  c->add_flag("--validate", o->validate, "Check the pipeline with the first input without running it");
  auto b = addBatchOptions(*c);
  c->callback([o, b]() { runBatchCommand(*b, o->pipeline, o->sets, o->inputs, o->out, o->validate); });
}

void addMergeManifestsCommand(CLI::App& app) {
  struct Opts {
    std::vector<std::string> files;
    std::string out;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* c = app.add_subcommand("merge-manifests",
                                   "Merge the batch manifests of several shards into one (other JSON files among FILES are ignored); "
                                   "exit 1 when the merged batch has failed inputs or missing shards");
  c->add_option("files", o->files, "Manifests (e.g. OUT/*.json)")->required();
  c->add_option("-o,--out,--output", o->out, "Merged manifest to write")->required();
  c->callback([o]() {
    const MergeResult m = mergeManifests(o->files, o->out);
    ResultJson j;
    j["manifests"] = m.manifests;
    j["inputs"] = m.inputs;
    j["ok"] = m.ok;
    j["failed"] = m.failed;
    j["skipped"] = m.skipped;
    j["interrupted"] = m.interrupted;
    j["output"] = o->out;
    j["ignored"] = m.ignored;
    j["missing_shards"] = m.missing_shards;
    printResult(j, [](const ResultJson& j) {
      const std::size_t interrupted = j["interrupted"].get<std::size_t>();
      std::string t = "merged " + j["manifests"].dump() + " manifests (" + j["inputs"].dump() + " inputs: " +
                      j["ok"].dump() + " ok, " + j["failed"].dump() + " failed, " + j["skipped"].dump() + " skipped" +
                      (interrupted ? ", " + std::to_string(interrupted) + " interrupted" : std::string()) + ") into " +
                      j["output"].get<std::string>();
      if (!j["ignored"].empty()) t += "; ignored " + std::to_string(j["ignored"].size()) + " other JSON files";
      return t + "\n";
    });
    if (!m.missing_shards.empty()) {
      std::cerr << "rangenav: merge-manifests: no manifest for shard";
      for (const int s : m.missing_shards) std::cerr << " " << s;
      std::cerr << "\n";
    }
    if (m.failed > 0 || m.interrupted > 0 || !m.missing_shards.empty()) {
      std::cout.flush();
      std::cerr.flush();
      std::exit(1);
    }
  });
}

}  // namespace rangenav::cli
