#include "pipeline/Batch.hpp"

#include <glob.h>
#include <sys/stat.h>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <set>

#include <xxhash.h>

#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Interrupt.hpp"
#include "core/Paths.hpp"
#include "core/Json.hpp"
#include "pipeline/Registry.hpp"

namespace rangenav {

namespace {

constexpr const char* kManifestKind = "rangenav.batch-manifest";
constexpr const char* kRecordKind = "rangenav.batch-input";

constexpr std::uint64_t kFnvOffset = 14695981039346656037ull;
constexpr std::uint64_t kFnvPrime = 1099511628211ull;

std::uint64_t fnvUpdate(std::uint64_t h, const char* data, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= kFnvPrime;
  }
  return h;
}

std::string hex64(std::uint64_t h) {
  static const char* digits = "0123456789abcdef";
  std::string s(16, '0');
  for (int i = 15; i >= 0; --i, h >>= 4) s[static_cast<std::size_t>(i)] = digits[h & 0xf];
  return s;
}

bool parseNonNegative(const std::string& s, int& out) {
  if (s.empty() || s.size() > 9) return false;
  for (const char c : s)
    if (c < '0' || c > '9') return false;
  out = std::stoi(s);
  return true;
}

std::string canonicalKey(const std::string& path) {
  std::error_code ec;
  const auto p = std::filesystem::weakly_canonical(std::filesystem::path(path), ec);
  return ec ? path : p.string();
}

/// OUT/S.batch.json for an input with stem S.
std::string recordPath(const Pipeline& p, const std::string& input, const std::string& out_dir) {
  StagedOutputs unused;
  return StageContext(out_dir, stemOf(input), p.file, unused).resolveOutput("{stem}.batch.json");
}

/// Files the batch writes for `input`: the writers' outputs and the record (last).
std::vector<std::string> expectedFiles(const Pipeline& p, const PipelineInstance& inst, const std::string& input,
                                       const std::string& out_dir) {
  std::vector<std::string> files;
  for (const auto& o : plannedOutputs(inst, p, out_dir, stemOf(input))) files.push_back(o.path);
  files.push_back(recordPath(p, input, out_dir));
  return files;
}

nlohmann::json timingsJson(const std::vector<StageTiming>& ts) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& t : ts)
    a.push_back({{"tag", t.tag}, {"type", t.type}, {"seconds", t.seconds}, {"points_in", t.points_in}, {"points_out", t.points_out}});
  return a;
}

nlohmann::json recordJson(const InputRecord& r) {
  nlohmann::json outs = nlohmann::json::array();
  for (const auto& o : r.outputs) outs.push_back({{"path", o.path}, {"bytes", o.bytes}, {"xxh3_64", o.xxh3_64}});
  nlohmann::json j = {{"input", r.input},   {"status", toString(r.status)}, {"outputs", outs},
                      {"seconds", r.seconds}, {"stages", timingsJson(r.stages)}};
  if (r.status == InputStatus::Failed) j["error"] = r.error;
  return j;
}

OutputRecord outputRecord(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw IoError(path + ": output missing after the run");
  return {path, static_cast<std::uint64_t>(st.st_size), checksumFile(path)};
}

/// True when the record at `record_path` shows a complete, verified run of `input` by this
/// pipeline; fills `r` (outputs and timings) from it.
bool verifiedRecord(const std::string& record_path, const std::string& input, const std::string& fingerprint, InputRecord& r) {
  try {
    struct stat st {};
    if (::stat(record_path.c_str(), &st) != 0) return false;
    const nlohmann::json j = nlohmann::json::parse(readFile(record_path), nullptr, false);
    if (j.is_discarded() || !j.is_object()) return false;
    // The same input however it is spelled (absolute or relative glob): its canonical path.
    const std::string recorded = j.contains("input_canonical") ? j.at("input_canonical").get<std::string>()
                                                               : canonicalKey(j.value("input", ""));
    if (j.value("kind", "") != kRecordKind || j.value("status", "") != "ok" || recorded != canonicalKey(input) ||
        j.value("pipeline_fingerprint", "") != fingerprint)
      return false;
    if (::stat(input.c_str(), &st) != 0 || j.at("input_bytes").get<std::uint64_t>() != static_cast<std::uint64_t>(st.st_size) ||
        j.at("input_xxh3_64").get<std::string>() != checksumFile(input))
      return false;
    std::vector<OutputRecord> outs;
    for (const auto& o : j.at("outputs")) {
      OutputRecord rec{o.at("path").get<std::string>(), o.at("bytes").get<std::uint64_t>(), o.at("xxh3_64").get<std::string>()};
      if (::stat(rec.path.c_str(), &st) != 0 || static_cast<std::uint64_t>(st.st_size) != rec.bytes ||
          checksumFile(rec.path) != rec.xxh3_64)
        return false;
      outs.push_back(std::move(rec));
    }
    std::vector<StageTiming> stages;
    for (const auto& t : j.at("stages"))
      stages.push_back({t.at("tag").get<std::string>(), t.at("type").get<std::string>(), t.at("seconds").get<double>(),
                        t.at("points_in").get<std::size_t>(), t.at("points_out").get<std::size_t>()});
    r.outputs = std::move(outs);
    r.stages = std::move(stages);
    return true;
  } catch (const std::exception&) {
    return false;  // unreadable or malformed record: run the input again
  }
}

std::string canonicalPipelineText(const Pipeline& p) {
  std::string s;
  auto field = [&s](const std::string& v) {
    s += std::to_string(v.size());
    s += ':';
    s += v;
  };
  for (const auto& st : p.stages) {
    field("stage");
    field(st.type);
    field(st.tag);
    for (const auto& in : st.inputs) field("<" + in);
    std::vector<const RawParam*> params;
    for (const auto& r : st.params) params.push_back(&r);
    std::sort(params.begin(), params.end(), [](const RawParam* a, const RawParam* b) { return a->key < b->key; });
    for (const auto* r : params) {
      field("=" + r->key);
      if (r->is_list) {
        field("[");
        for (const auto& it : r->items) field(it);
        field("]");
      } else {
        field(r->scalar);
      }
    }
  }
  return s;
}

}  // namespace

std::string toString(InputStatus s) {
  switch (s) {
    case InputStatus::Ok: return "ok";
    case InputStatus::Failed: return "failed";
    case InputStatus::Skipped: return "skipped";
    case InputStatus::Interrupted: return "interrupted";
  }
  return "failed";
}

Shard parseShard(const std::string& text, const std::string& what) {
  const auto slash = text.find('/');
  Shard s;
  if (slash == std::string::npos || !parseNonNegative(text.substr(0, slash), s.index) ||
      !parseNonNegative(text.substr(slash + 1), s.count) || s.count < 1 || s.index >= s.count)
    throw InputError(what + " '" + text + "': expected I/N with 0 <= I < N (e.g. 0/4)");
  return s;
}

Shard shardFromEnvironment(int count, const std::function<const char*(const char*)>& getenv_fn) {
  const auto get = [&](const char* name) -> std::string {
    const char* v = getenv_fn ? getenv_fn(name) : std::getenv(name);
    return v ? std::string(v) : std::string();
  };
  if (count < 1) throw InputError("--shards " + std::to_string(count) + ": expected a number of shards >= 1");
  Shard s;
  s.count = count;
  const std::string slurm_id = get("SLURM_ARRAY_TASK_ID"), k8s = get("JOB_COMPLETION_INDEX");
  if (!slurm_id.empty()) {
    int id = 0, min = 0, n = 0;
    const std::string min_text = get("SLURM_ARRAY_TASK_MIN"), count_text = get("SLURM_ARRAY_TASK_COUNT");
    if (!parseNonNegative(slurm_id, id)) throw InputError("SLURM_ARRAY_TASK_ID '" + slurm_id + "': expected a task index");
    if (!min_text.empty() && !parseNonNegative(min_text, min))
      throw InputError("SLURM_ARRAY_TASK_MIN '" + min_text + "': expected a task index");
    if (!count_text.empty()) {
      if (!parseNonNegative(count_text, n)) throw InputError("SLURM_ARRAY_TASK_COUNT '" + count_text + "': expected a number");
      if (n != count)
        throw InputError("--shards " + std::to_string(count) + ": the Slurm job array has SLURM_ARRAY_TASK_COUNT=" + count_text +
                         " tasks (use --array=0-" + std::to_string(count - 1) + ")");
    }
    s.index = id - min;
    if (id < min || s.index >= count)
      throw InputError("--shards " + std::to_string(count) + ": SLURM_ARRAY_TASK_ID=" + slurm_id + " (minus SLURM_ARRAY_TASK_MIN=" +
                       std::to_string(min) + ") is not a shard index in 0.." + std::to_string(count - 1));
    return s;
  }
  if (!k8s.empty()) {
    if (!parseNonNegative(k8s, s.index) || s.index >= count)
      throw InputError("--shards " + std::to_string(count) + ": JOB_COMPLETION_INDEX=" + k8s + " is not a shard index in 0.." +
                       std::to_string(count - 1));
    return s;
  }
  throw InputError("--shards " + std::to_string(count) +
                   ": no shard index in the environment (SLURM_ARRAY_TASK_ID or JOB_COMPLETION_INDEX); use --shard I/N");
}

std::vector<std::string> expandInputs(const std::vector<std::string>& patterns) {
  std::set<std::string> all;
  for (const auto& pattern : patterns) {
    if (pattern.find_first_of("*?[") == std::string::npos) {
      requireRegularFile(pattern);
      all.insert(pattern);
      continue;
    }
    glob_t g{};
    const int rc = ::glob(pattern.c_str(), GLOB_ERR, nullptr, &g);
    std::vector<std::string> found;
    if (rc == 0)
      for (std::size_t i = 0; i < g.gl_pathc; ++i) {
        struct stat st {};
        if (::stat(g.gl_pathv[i], &st) == 0 && S_ISREG(st.st_mode)) found.emplace_back(g.gl_pathv[i]);
      }
    ::globfree(&g);
    if (rc == GLOB_NOSPACE) throw Error("--inputs '" + pattern + "': out of memory expanding the pattern");
    if (rc == GLOB_ABORTED) throw InputError("--inputs '" + pattern + "': cannot read a directory of the pattern");
    if (found.empty()) throw InputError("--inputs '" + pattern + "': no file matches");
    all.insert(found.begin(), found.end());
  }
  return {all.begin(), all.end()};  // std::set<std::string>: byte order
}

std::vector<std::string> selectShard(const std::vector<std::string>& sorted_inputs, const Shard& shard) {
  if (shard.count < 1 || shard.index < 0 || shard.index >= shard.count)
    throw InputError("shard " + std::to_string(shard.index) + "/" + std::to_string(shard.count) + ": expected 0 <= I < N");
  std::vector<std::string> out;
  for (std::size_t i = static_cast<std::size_t>(shard.index); i < sorted_inputs.size(); i += static_cast<std::size_t>(shard.count))
    out.push_back(sorted_inputs[i]);
  return out;
}

std::string manifestFileName(const Shard& shard) {
  if (shard.count <= 1) return "batch-manifest.json";
  return "batch-manifest.shard-" + std::to_string(shard.index) + "-of-" + std::to_string(shard.count) + ".json";
}

std::string fnv1a64(const std::string& bytes) { return hex64(fnvUpdate(kFnvOffset, bytes.data(), bytes.size())); }

std::string checksum(const std::string& bytes) { return hex64(XXH3_64bits(bytes.data(), bytes.size())); }

std::string checksumFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open for reading (checksum)");
  std::unique_ptr<XXH3_state_t, decltype(&XXH3_freeState)> state(XXH3_createState(), &XXH3_freeState);
  if (!state || XXH3_64bits_reset(state.get()) != XXH_OK) throw Error(path + ": checksum: out of memory");
  std::vector<char> buf(1 << 18);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    XXH3_64bits_update(state.get(), buf.data(), static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) throw IoError(path + ": read failed (checksum)");
  return hex64(XXH3_64bits_digest(state.get()));
}

std::string pipelineFingerprint(const Pipeline& p) { return fnv1a64(canonicalPipelineText(p)); }

nlohmann::json manifestJson(const Pipeline& p, const BatchOptions& o, const BatchResult& r) {
  nlohmann::json inputs = nlohmann::json::array();
  std::vector<std::string> order;
  std::map<std::string, std::pair<double, std::size_t>> totals;  // tag -> (seconds, runs)
  std::map<std::string, std::string> types;
  for (const auto& rec : r.records) {
    inputs.push_back(recordJson(rec));
    if (rec.status != InputStatus::Ok) continue;
    for (const auto& t : rec.stages) {
      if (!totals.count(t.tag)) order.push_back(t.tag);
      totals[t.tag].first += t.seconds;
      totals[t.tag].second += 1;
      types[t.tag] = t.type;
    }
  }
  nlohmann::json stage_totals = nlohmann::json::array();
  for (const auto& tag : order)
    stage_totals.push_back({{"tag", tag},
                            {"type", types[tag]},
                            {"seconds_total", totals[tag].first},
                            {"seconds_mean", totals[tag].first / static_cast<double>(totals[tag].second)},
                            {"runs", totals[tag].second}});
  const std::size_t processed = r.ok + r.failed;
  nlohmann::json j = {{"kind", kManifestKind},
                      {"version", 1},
                      {"pipeline", p.file},
                      {"pipeline_fingerprint", pipelineFingerprint(p)},
                      {"out_dir", o.out_dir},
                      {"shard", {{"index", o.shard.index}, {"count", o.shard.count}}},
                      {"threads", o.threads},
                      {"inputs_in_batch", o.inputs.size()},
                      {"counts", {{"ok", r.ok}, {"failed", r.failed}, {"skipped", r.skipped}, {"interrupted", r.interrupted}}},
                      {"seconds", r.seconds},
                      {"files_per_second", r.seconds > 0 ? static_cast<double>(processed) / r.seconds : 0.0},
                      {"stage_totals", stage_totals},
                      {"inputs", inputs}};
  if (r.stop_signal != 0) j["interrupted_by"] = signalName(r.stop_signal);
  return j;
}

BatchResult runBatch(const Pipeline& p, const BatchOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  if (o.threads < 1) throw InputError("-j " + std::to_string(o.threads) + ": expected at least 1 thread");
  if (o.inputs.empty()) throw InputError("batch: no inputs");
  (void)selectShard({}, o.shard);  // checks the shard
  const std::string fingerprint = pipelineFingerprint(p);

  // Check everything before running anything: the pipeline with the first input, then every
  // file every input would write (all outputs of every writer, and the records).
  RunOptions first;
  first.input = o.inputs.front();
  first.out_dir = o.out_dir;
  const PipelineInstance inst = instantiatePipeline(p, first, true);  // as validatePipeline; plannedOutputs below checks each run
  std::map<std::string, std::string> writer_of;  // canonical output -> input
  std::set<std::string> input_keys;
  for (const auto& in : o.inputs) input_keys.insert(canonicalKey(in));
  for (const auto& in : o.inputs) {
    const std::vector<PlannedOutput> outs = plannedOutputs(inst, p, o.out_dir, stemOf(in));
    for (std::size_t k = 0; k <= outs.size(); ++k) {
      const std::string f = k < outs.size() ? outs[k].path : recordPath(p, in, o.out_dir);
      const std::string key = canonicalKey(f);
      if (input_keys.count(key)) throw InputError("batch: output '" + f + "' of input '" + in + "' would overwrite an input");
      const auto [it, fresh] = writer_of.emplace(key, in);
      if (fresh) continue;
      if (k < outs.size() && !outs[k].per_input)
        throw InputError("batch: " + inst.stages[outs[k].stage].params->error(
                                         outs[k].key, "names no {stem}, so every input would write '" + f +
                                                          "' (put {stem} in the name: it becomes each input's file name stem)"));
      throw InputError("batch: inputs '" + it->second + "' and '" + in + "' both write '" + f +
                       "' (outputs are named by the input's stem: give each input its own stem, and every writer {stem})");
    }
  }

  const std::vector<std::string> mine = selectShard(o.inputs, o.shard);
  CreatedDirectories dirs(o.out_dir.empty() ? "." : o.out_dir);  // removed again if the batch ends before its manifest
  // Temporaries of killed runs (whose process is gone) in every directory this shard writes to.
  {
    std::set<std::string> out_dirs = {o.out_dir.empty() ? std::string(".") : o.out_dir};
    for (const auto& in : mine)
      for (const auto& f : expectedFiles(p, inst, in, o.out_dir)) out_dirs.insert(directoryOf(f));
    for (const auto& d : out_dirs) removeStaleTemporaries(d);
  }
  BatchResult result;
  result.records.resize(mine.size());
  for (std::size_t i = 0; i < mine.size(); ++i) {
    result.records[i].input = mine[i];
    result.records[i].status = InputStatus::Interrupted;  // until it runs (a stop request may come first)
  }

  std::mutex mutex;
  BatchProgress progress;
  progress.total = mine.size();
  auto runOne = [&](std::size_t i) {
    InputRecord& r = result.records[i];
    const auto s0 = std::chrono::steady_clock::now();
    const std::string record_path = recordPath(p, r.input, o.out_dir);
    if (o.resume && verifiedRecord(record_path, r.input, fingerprint, r)) {
      r.status = InputStatus::Skipped;
    } else {
      r.outputs.clear();
      r.stages.clear();
      std::uint64_t input_bytes = 0;
      std::string input_sum;
      try {
        struct stat st {};
        if (::stat(r.input.c_str(), &st) != 0) throw InputError(r.input + ": no such file");
        input_bytes = static_cast<std::uint64_t>(st.st_size);
        input_sum = checksumFile(r.input);
        RunOptions ro;
        ro.input = r.input;
        ro.out_dir = o.out_dir;
        const RunResult run = runPipeline(p, ro);
        for (const auto& f : run.outputs) r.outputs.push_back(outputRecord(f));
        r.stages = run.stages;
        r.status = InputStatus::Ok;
      } catch (const Interrupted& e) {
        // Stopped between two stages: nothing of this input was written; it runs again next time.
        r.status = InputStatus::Interrupted;
        r.error = e.what();
        r.outputs.clear();
        r.stages.clear();
        return;
      } catch (const std::exception& e) {
        r.status = InputStatus::Failed;
        r.error = e.what();
        r.outputs.clear();
      } catch (...) {
        r.status = InputStatus::Failed;
        r.error = "unexpected error (not a std::exception)";
        r.outputs.clear();
      }
      r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - s0).count();
      try {
        nlohmann::json j = recordJson(r);
        j["kind"] = kRecordKind;
        j["input_canonical"] = canonicalKey(r.input);
        j["pipeline"] = p.file;
        j["pipeline_fingerprint"] = fingerprint;
        j["input_bytes"] = input_bytes;
        j["input_xxh3_64"] = input_sum;
        writeFileAtomically(record_path, dumpJson(j) + "\n");
      } catch (const std::exception& e) {
        if (r.status == InputStatus::Ok) {
          r.status = InputStatus::Failed;
          r.error = record_path + ": cannot write the input's record: " + e.what();
        }
      }
    }
    std::lock_guard<std::mutex> lock(mutex);
    ++progress.done;
    if (r.status == InputStatus::Failed) ++progress.failed;
    if (r.status == InputStatus::Skipped) ++progress.skipped;
    progress.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    progress.last = &r;
    if (o.progress) {
      try {
        o.progress(progress);
      } catch (...) {
        // A progress display must not stop the batch.
      }
    }
  };

  // Inputs are handed out in sorted order, one at a time, to `threads` workers; after a stop
  // request no worker takes another one.
  {
    const int threads = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(o.threads), std::max<std::size_t>(mine.size(), 1)));
    tbb::global_control allow(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    tbb::task_arena arena(threads);
    std::atomic<std::size_t> next{0};
    arena.execute([&] {
      tbb::task_group group;
      for (int t = 0; t < threads; ++t)
        group.run([&] {
          while (stopRequested() == 0) {
            const std::size_t i = next++;
            if (i >= mine.size()) break;
            runOne(i);
          }
        });
      group.wait();
    });
  }

  for (const auto& r : result.records) {
    if (r.status == InputStatus::Ok) ++result.ok;
    else if (r.status == InputStatus::Failed) ++result.failed;
    else if (r.status == InputStatus::Skipped) ++result.skipped;
    else ++result.interrupted;
  }
  if (result.interrupted > 0) result.stop_signal = stopRequested();
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  result.manifest = (o.out_dir.empty() ? std::string(".") : o.out_dir) + "/" + manifestFileName(o.shard);
  writeFileAtomically(result.manifest, dumpJson(manifestJson(p, o, result)) + "\n");
  dirs.keep();
  return result;
}

MergeResult mergeManifests(const std::vector<std::string>& files, const std::string& out) {
  MergeResult m;
  const std::string out_key = canonicalKey(out);
  std::map<std::string, std::string> source_of;  // input -> manifest file
  std::map<int, std::string> shard_file;
  std::vector<nlohmann::json> inputs;
  nlohmann::json first;
  std::string first_file;
  nlohmann::json merged_from = nlohmann::json::array();
  std::size_t batch_inputs = 0;
  double seconds = 0;
  for (const auto& f : files) {
    if (canonicalKey(f) == out_key) continue;
    const nlohmann::json j = nlohmann::json::parse(readFile(f), nullptr, false);
    if (j.is_discarded()) throw FormatError(f + ": not JSON (expected a batch manifest)");
    if (!j.is_object() || j.value("kind", "") != kManifestKind) {
      m.ignored.push_back(f);
      continue;
    }
    try {
      const int index = j.at("shard").at("index").get<int>(), count = j.at("shard").at("count").get<int>();
      if (first.is_null()) {
        first = j;
        first_file = f;
        batch_inputs = j.at("inputs_in_batch").get<std::size_t>();
      } else {
        if (j.at("pipeline_fingerprint") != first.at("pipeline_fingerprint"))
          throw InputError(f + ": made by another pipeline (" + j.at("pipeline").get<std::string>() + ") than " + first_file + " (" +
                           first.at("pipeline").get<std::string>() + ")");
        if (count != first.at("shard").at("count").get<int>())
          throw InputError(f + ": shard " + std::to_string(index) + " of " + std::to_string(count) + ", but " + first_file +
                           " is one of " + std::to_string(first.at("shard").at("count").get<int>()) + " shards");
        if (j.at("inputs_in_batch").get<std::size_t>() != batch_inputs)
          throw InputError(f + ": its batch had " + std::to_string(j.at("inputs_in_batch").get<std::size_t>()) + " inputs, " +
                           first_file + "'s had " + std::to_string(batch_inputs) + " (different --inputs?)");
      }
      const auto [it, fresh] = shard_file.emplace(index, f);
      if (!fresh) throw InputError(f + ": shard " + std::to_string(index) + "/" + std::to_string(count) + " is also in " + it->second);
      for (const auto& rec : j.at("inputs")) {
        const std::string in = rec.at("input").get<std::string>();
        const auto [src, new_input] = source_of.emplace(in, f);
        if (!new_input) throw InputError(f + ": input '" + in + "' is also in " + src->second);
        const std::string status = rec.at("status").get<std::string>();
        if (status == "ok") ++m.ok;
        else if (status == "failed") ++m.failed;
        else if (status == "skipped") ++m.skipped;
        else if (status == "interrupted") ++m.interrupted;
        else throw FormatError(f + ": input '" + in + "': unknown status '" + status + "'");
        inputs.push_back(rec);
      }
      seconds = std::max(seconds, j.at("seconds").get<double>());
      merged_from.push_back({{"file", f}, {"shard", j.at("shard")}, {"seconds", j.at("seconds")}});
      ++m.manifests;
    } catch (const nlohmann::json::exception& e) {
      throw FormatError(f + ": malformed batch manifest (" + e.what() + ")");
    }
  }
  if (m.manifests == 0) throw InputError("merge-manifests: no batch manifest among the " + std::to_string(files.size()) + " files given");
  const int count = first.at("shard").at("count").get<int>();
  for (int i = 0; i < count; ++i)
    if (!shard_file.count(i)) m.missing_shards.push_back(i);
  if (m.missing_shards.empty() && source_of.size() != batch_inputs)
    throw InputError("merge-manifests: the shards list " + std::to_string(source_of.size()) + " inputs, but the batch had " +
                     std::to_string(batch_inputs));
  std::sort(inputs.begin(), inputs.end(),
            [](const nlohmann::json& a, const nlohmann::json& b) { return a.at("input").get<std::string>() < b.at("input").get<std::string>(); });
  m.inputs = inputs.size();
  nlohmann::json missing = m.missing_shards;
  const nlohmann::json merged = {{"kind", kManifestKind},
                                 {"version", 1},
                                 {"pipeline", first.at("pipeline")},
                                 {"pipeline_fingerprint", first.at("pipeline_fingerprint")},
                                 {"out_dir", first.value("out_dir", "")},
                                 {"shard", {{"index", 0}, {"count", 1}}},
                                 {"merged_from", merged_from},
                                 {"missing_shards", missing},
                                 {"inputs_in_batch", batch_inputs},
                                 {"counts", {{"ok", m.ok}, {"failed", m.failed}, {"skipped", m.skipped}, {"interrupted", m.interrupted}}},
                                 {"seconds", seconds},
                                 {"inputs", inputs}};
  writeFileAtomically(out, dumpJson(merged) + "\n");
  return m;
}

}  // namespace rangenav
