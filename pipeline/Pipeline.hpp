#pragma once
/// \file Pipeline.hpp
/// Pipeline files and running them.
///
/// A pipeline file is a YAML list of stages, each a map {type, tag?, inputs?, params?}:
///
///     - type: readers.range
///       params: {filename: scan.range, model: perceptron5000-paper}
///     - {type: filters.median, params: {k: 7}}
///     - {type: filters.project}
///     - {type: filters.planes, tag: planes}
///     - {type: writers.summary, inputs: [planes], params: {filename: "{stem}.summary.json"}}
///
/// Stages chain in file order unless `inputs` names tags (a string or a list), so one stage can
/// feed several others (a DAG); it runs in topological order (ties in file order), each stage
/// once. The default tag is the type (type_2, type_3, ... when a type repeats). Unknown stage
/// types, unknown or mistyped parameters, duplicate tags, cycles and dangling inputs are
/// ConfigErrors "file:line: stage 'tag' (type): key 'k': ...".
#include <memory>
#include <string>
#include <vector>

#include "pipeline/Params.hpp"
#include "pipeline/Stage.hpp"

namespace rangenav {

struct StageSpec {
  std::string type, tag;
  std::vector<std::string> inputs;   ///< tags, as written (empty: the previous stage)
  std::vector<RawParam> params;
  std::string place;                 ///< "file:line" of the stage
  std::string inputs_place;          ///< "file:line" of its inputs key
};

struct Pipeline {
  std::string file;                           ///< where it came from (for errors)
  std::vector<StageSpec> stages;              ///< file order
  std::vector<std::vector<std::size_t>> inputs;  ///< per stage: indices of its input stages
  std::vector<std::size_t> order;             ///< topological run order
};

/// Parses pipeline YAML text (`file` names it in errors); `sets` are "TAG.PARAM=VALUE" overrides
/// (the last dot separates the tag; VALUE is YAML: 7, true, [0, 0, 1]). Checks the structure
/// (types, tags, inputs, cycles) but not the parameters (validatePipeline does).
Pipeline parsePipeline(const std::string& text, const std::string& file, const std::vector<std::string>& sets = {});
Pipeline loadPipeline(const std::string& path, const std::vector<std::string>& sets = {});

struct RunOptions {
  std::string input;          ///< replaces the first reader's filename when not empty
  std::string out_dir = ".";  ///< relative writer filenames go here (created if missing; removed again if the run fails)
};

struct RunResult {
  std::string input;                      ///< the first reader's file
  std::vector<std::string> outputs;       ///< files written (all or none: staged, then renamed)
  std::vector<StageTiming> stages;        ///< per stage in run order
  double seconds = 0.0;                   ///< [s] the whole run
};

/// One stage of an instantiated pipeline: the stage and the parameter set bound to its fields
/// (whose error() names the stage's place in the pipeline file).
struct StageInstance {
  std::unique_ptr<Stage> stage;
  std::unique_ptr<ParamSet> params;
};

/// A pipeline's stages created, their parameters parsed and every stage configured.
struct PipelineInstance {
  std::vector<StageInstance> stages;  ///< as Pipeline::stages (file order)
  std::string input;                  ///< the first reader's file ("" if it may come later and did not)
};

/// One file an instantiated pipeline writes for one input.
struct PlannedOutput {
  std::string path;        ///< resolved: {stem} replaced, relative names under the output directory
  std::size_t stage = 0;   ///< index into Pipeline::stages
  std::string key;         ///< the parameter naming it ("filename", "safe_map", ...)
  bool per_input = false;  ///< its pattern has {stem} (else every input writes the same file)
};

/// The one routine that instantiates a pipeline (for run, batch, --validate and the tests):
/// creates every stage, parses and configures its parameters, and puts RunOptions::input into the
/// first reader. A reader without a filename is an error, except the first one's when
/// `input_may_come_later` (validation before the inputs are known). Throws ConfigError; runs nothing.
PipelineInstance instantiatePipeline(const Pipeline& pipeline, const RunOptions& options = {}, bool input_may_come_later = false);

/// Every file `instance` writes (Stage::outputs of each stage, file order) for an input with stem
/// `stem` and outputs under `out_dir`. ConfigError when two outputs are one file ("file:line:
/// stage 'b' (writers.pcd): key 'filename': writes 'x.pcd', as stage 'a' (writers.pcd) does").
std::vector<PlannedOutput> plannedOutputs(const PipelineInstance& instance, const Pipeline& pipeline, const std::string& out_dir,
                                          const std::string& stem);

/// Instantiates the pipeline as runPipeline would and checks its reader and writer file names
/// (instantiatePipeline with input_may_come_later, then plannedOutputs). Throws ConfigError;
/// runs nothing.
void validatePipeline(const Pipeline& pipeline, const RunOptions& options = {});

/// Runs the pipeline once. Re-entrant (no globals; stages are created per call), so several
/// threads may run pipelines at once. Outputs are staged and renamed together at the end: a
/// failed run leaves none behind, nor the output directory if it created it (and it is empty).
/// Throws only rangenav errors (others are wrapped into Error), prefixed "file: stage 'tag'
/// (type): ". Between stages it checks for a stop request (core/Interrupt.hpp) and throws
/// Interrupted, leaving nothing behind either.
RunResult runPipeline(const Pipeline& pipeline, const RunOptions& options = {});

/// "stage 'tag' (type)".
std::string stageLabel(const StageSpec& s);

}  // namespace rangenav
