#pragma once
/// \file Batch.hpp
/// Batch runs of one pipeline over many inputs: glob expansion, deterministic sharding, parallel
/// runs (oneTBB), a per-input record beside the outputs, a manifest per batch (or shard), resume,
/// and merging the manifests of several shards.
///
/// Files in the output directory, for an input whose stem (file name without its last extension)
/// is S:
///   - whatever the pipeline's writers write ({stem} = S);
///   - S.batch.json: the input's record (kind "rangenav.batch-input"): status, outputs with their
///     size and XXH3-64 checksum, the input's size and checksum, the pipeline's fingerprint,
///     per-stage timings, error text. Written atomically after the outputs are in place, so after
///     a crash (even SIGKILL) a record always describes outputs that were complete;
///   - batch-manifest.json, or batch-manifest.shard-I-of-N.json for shard I of N (kind
///     "rangenav.batch-manifest"): every input of the batch (or shard) in sorted order.
/// The library never prints: progress goes to a callback.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline/Pipeline.hpp"

namespace rangenav {

/// Shard `index` of `count` (0 <= index < count): the inputs whose position in the sorted list,
/// modulo count, is index. {0, 1} is the whole batch.
struct Shard {
  int index = 0;
  int count = 1;
};

/// Parses "I/N" (0 <= I < N); throws InputError naming `what` (e.g. "--shard") otherwise.
Shard parseShard(const std::string& text, const std::string& what = "--shard");

/// Shard index from the environment for `count` shards: SLURM_ARRAY_TASK_ID minus
/// SLURM_ARRAY_TASK_MIN (0 when unset) for Slurm job arrays, else JOB_COMPLETION_INDEX
/// (Kubernetes Indexed Jobs). InputError when neither is set, the index is out of range, or
/// SLURM_ARRAY_TASK_COUNT is set and differs from count. `getenv` is replaceable for tests.
Shard shardFromEnvironment(int count, const std::function<const char*(const char*)>& getenv = nullptr);

/// Expands each pattern with glob(3) (a pattern without wildcards must name an existing file),
/// returns the union sorted by byte order (deterministic, independent of the locale), without
/// duplicates. InputError for a pattern that matches no file.
std::vector<std::string> expandInputs(const std::vector<std::string>& patterns);

/// The inputs of `shard`: inputs[i] for every i with i % shard.count == shard.index.
std::vector<std::string> selectShard(const std::vector<std::string>& sorted_inputs, const Shard& shard);

/// "batch-manifest.json", or "batch-manifest.shard-I-of-N.json" when shard.count > 1.
std::string manifestFileName(const Shard& shard);

/// XXH3-64 (xxHash, 64-bit XXH3 with the default secret and seed 0; libxxhash) of a whole file, as 16
/// lower-case hex digits: the checksum of the batch records. Throws IoError when it cannot be
/// read. (It replaced FNV-1a 64, which reads one byte per multiply: 5 ms for a 3 MB cloud.)
std::string checksumFile(const std::string& path);
/// XXH3-64 of a byte string, as checksumFile gives it for a file of these bytes.
std::string checksum(const std::string& bytes);
/// FNV-1a 64 of a byte string, as 16 lower-case hex digits (the pipeline fingerprint).
std::string fnv1a64(const std::string& bytes);

/// A stable fingerprint of the pipeline as parsed (stage types, tags, inputs, parameters after
/// --set): a record made by another pipeline is not taken as complete by --resume.
std::string pipelineFingerprint(const Pipeline& pipeline);

struct OutputRecord {
  std::string path;        ///< the output file as written (under the output directory)
  std::uint64_t bytes = 0; ///< [bytes] its size
  std::string xxh3_64;     ///< its XXH3-64 checksum (hex, checksumFile)
};

/// Interrupted: not run, or stopped between two stages, because of a stop request (SIGINT,
/// SIGTERM); nothing of it was written and it runs again with --resume.
enum class InputStatus { Ok, Failed, Skipped, Interrupted };
std::string toString(InputStatus s);

/// What happened to one input.
struct InputRecord {
  std::string input;
  InputStatus status = InputStatus::Failed;
  std::vector<OutputRecord> outputs;   ///< ok and skipped: every file the pipeline wrote for it
  std::vector<StageTiming> stages;     ///< ok: per stage in run order (skipped: from the earlier run)
  double seconds = 0.0;                ///< [s] this run's wall time for the input (0 when skipped)
  std::string error;                   ///< failed: the error text
};

/// Progress after each finished input (called from worker threads, one call at a time).
struct BatchProgress {
  std::size_t total = 0;    ///< inputs of this batch (shard)
  std::size_t done = 0;     ///< finished so far, whatever the status
  std::size_t failed = 0;
  std::size_t skipped = 0;
  double elapsed_s = 0.0;   ///< [s] since the batch started
  const InputRecord* last = nullptr;  ///< the input that just finished
};

struct BatchOptions {
  std::vector<std::string> inputs;  ///< every input of the whole batch (all shards), e.g. from expandInputs
  std::string out_dir = ".";        ///< outputs, records and the manifest go here (created if missing)
  int threads = 1;                  ///< inputs run at once (a tbb::task_arena of this many threads)
  bool resume = false;              ///< skip inputs whose record and outputs verify
  Shard shard;                      ///< which part of `inputs` this process runs
  /// Called after every input (serialized; exceptions it throws are ignored).
  std::function<void(const BatchProgress&)> progress;
};

struct BatchResult {
  std::vector<InputRecord> records;  ///< this shard's inputs, in sorted order
  std::size_t ok = 0, failed = 0, skipped = 0;
  std::size_t interrupted = 0;       ///< inputs not run (or stopped) because of a stop request
  int stop_signal = 0;               ///< the signal that stopped the batch (0: it ran to the end)
  double seconds = 0.0;              ///< [s] wall time of the batch
  std::string manifest;              ///< the manifest written
};

/// Checks the batch before running anything (ConfigError/InputError): threads >= 1, the pipeline
/// validates with the first input, and no two inputs (of the whole batch, not only this shard)
/// write the same file, e.g. a writer output without {stem} (every output every stage declares,
/// Stage::outputs) or two inputs with one stem. Removes stale temporaries of killed runs (ours,
/// of a process that no longer exists: core/AtomicFile.hpp) from the directories it writes to.
/// Then runs the shard's inputs in parallel; an input that fails (an exception from any stage, a
/// corrupt file) is recorded with its error and the others go on, nothing escapes a worker.
/// Writes the records and, at the end, the manifest atomically. With resume, an input is skipped
/// when its record says ok, was made by the same pipeline from the same input (its canonical path,
/// however it is spelled, and the same bytes), and every output it lists still has the recorded
/// size and checksum. After a stop request (core/Interrupt.hpp) no worker takes another input and
/// running inputs stop at their next stage, leaving nothing behind; the manifest is still
/// written, with those inputs `interrupted` and `stop_signal` set. A batch that fails before its
/// manifest removes the output directory it created (if empty).
BatchResult runBatch(const Pipeline& pipeline, const BatchOptions& options);

/// The manifest JSON of a batch (what runBatch writes).
nlohmann::json manifestJson(const Pipeline& pipeline, const BatchOptions& options, const BatchResult& result);

struct MergeResult {
  std::size_t manifests = 0;         ///< manifests merged
  std::vector<std::string> ignored;  ///< JSON files that are not batch manifests (e.g. summaries)
  std::size_t inputs = 0;            ///< inputs in the merged manifest
  std::size_t ok = 0, failed = 0, skipped = 0, interrupted = 0;
  std::vector<int> missing_shards;   ///< shards of 0..N-1 no manifest came from
};

/// Merges batch manifests (e.g. one per shard) into one at `out` (written atomically; `out`
/// itself is ignored when it is among `files`). JSON files of another kind are ignored (listed);
/// an unreadable or non-JSON file is a FormatError. Errors (InputError) for: no manifest at all,
/// one shard twice, an input in two manifests, manifests of different pipelines or shard counts.
MergeResult mergeManifests(const std::vector<std::string>& files, const std::string& out);

}  // namespace rangenav
