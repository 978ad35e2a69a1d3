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
  std::string out_dir = ".";  ///< relative writer filenames go here (created if missing)
};

struct RunResult {
  std::string input;                      ///< the first reader's file
  std::vector<std::string> outputs;       ///< files written (all or none: staged, then renamed)
  std::vector<StageTiming> stages;        ///< per stage in run order
  double seconds = 0.0;                   ///< [s] the whole run
};

/// Creates every stage, parses and configures its parameters and checks reader and writer file
/// names (a reader other than the first without a filename is an error; the first one's may come
/// later as RunOptions::input; two writers writing one file is an error). Throws ConfigError;
/// runs nothing.
void validatePipeline(const Pipeline& pipeline, const RunOptions& options = {});

/// Runs the pipeline once. Re-entrant (no globals; stages are created per call), so several
/// threads may run pipelines at once. Outputs are staged and renamed together at the end: a
/// failed run leaves none behind. Throws only rangenav errors (others are wrapped into Error),
/// prefixed "file: stage 'tag' (type): ".
RunResult runPipeline(const Pipeline& pipeline, const RunOptions& options = {});

/// "stage 'tag' (type)".
std::string stageLabel(const StageSpec& s);

}  // namespace rangenav
