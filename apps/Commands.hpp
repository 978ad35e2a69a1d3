#pragma once
/// \file Commands.hpp
/// The verbs of the `rangenav` command line. Each add*Command() declares its options on a CLI11
/// subcommand and sets the callback; callbacks throw rangenav errors, which main() turns into one
/// line on stderr and exit status 2 (bad input) or 1 (anything else).
#include <CLI/CLI.hpp>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace rangenav::cli {

void addSimulateCommand(CLI::App& app);
void addConvertCommand(CLI::App& app);
void addInfoCommand(CLI::App& app);
void addDemoCommand(CLI::App& app);
void addNavigateCommand(CLI::App& app);
void addNavigateSuiteCommand(CLI::App& app);
void addCalibrateCommand(CLI::App& app);
/// Adds `targets` (sub-pixel target centres) under the given `calibrate` subcommand.
void addCalibrateTargetsCommand(CLI::App& calibrate);
void addSimulateCalibrationCommand(CLI::App& app);
void addReportCommand(CLI::App& app);
void addRenderCommand(CLI::App& app);
void addStagesCommand(CLI::App& app);
void addRunCommand(CLI::App& app);
/// `batch` (the same as `run` with --inputs) and `merge-manifests` (apps/cmd_batch.cpp).
void addBatchCommand(CLI::App& app);
void addMergeManifestsCommand(CLI::App& app);

/// Batch options of `run` (--inputs, -j, --resume, --shard, --shards), added by addBatchOptions.
struct BatchCliOptions {
  std::vector<std::string> patterns;  ///< --inputs: files or glob patterns
  int jobs = 1;                       ///< -j: inputs run in parallel
  bool resume = false;
  std::string shard;                  ///< --shard I/N
  int shards = 0;                     ///< --shards N (index from the environment)
  CLI::App* run = nullptr;
  bool active() const;                ///< batch mode: --inputs or another batch option given
};
std::shared_ptr<BatchCliOptions> addBatchOptions(CLI::App& run);
/// Batch mode of `run` (apps/cmd_batch.cpp): exits with status 1 when an input failed.
void runBatchCommand(const BatchCliOptions& batch, const std::string& pipeline, const std::vector<std::string>& sets,
                     const std::vector<std::string>& positional, const std::string& out, bool validate);

/// "rangenav 0.3.0 (git 1a2b3c4d5e6f)": the project version and, when built from a checkout, the
/// commit ("-dirty" when the tree had changes at configure time).
std::string versionText();
/// SIGINT and SIGTERM (apps/Signals.cpp): a verb that does not poll for them ends at once with
/// status 128 + signal after its unfinished temporaries are removed; one that called
/// stopCooperatively() (run, batch) stops at its next safe point and exits 130 / 143 itself
/// (main() maps Interrupted); a second signal ends any verb at once.
void installSignalHandlers();
void stopCooperatively();
/// For tests only (docs/batch.md): the signal named by RANGENAV_TEST_SIGNAL_AFTER_FIRST_INPUT
/// (TERM, INT, KILL), which `run` and `batch` send themselves right after their first input has
/// finished (a point every run reaches, so tests need no sleep); 0 when unset. InputError for
/// another value.
int testSignalAfterFirstInput();

/// Parses "none" or a number for --invalid-value; "" keeps the default (0).
std::optional<double> parseInvalidValue(const std::string& text);

/// The command line of this run (for provenance), set by main() before parsing; arguments with
/// spaces or shell characters in single quotes.
void setCommandLine(int argc, char** argv);
const std::string& commandLine();


}  // namespace rangenav::cli
