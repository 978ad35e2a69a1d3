#pragma once
/// \file Stage.hpp
/// A pipeline stage (PDAL's model): it declares its parameters once (declare), validates every one
/// of them (configure: throw ConfigError naming the key), turns its inputs into one output
/// (process) and writes what needs the whole run (finish: summaries with every stage's timing).
/// Writers declare every file they write (outputs()).
/// The data flowing between stages is PipelineData: a range image (+ scanner model) and/or a
/// cloud, plus named results (plane tables, gate counts) for writers.summary.
#include <nlohmann/json.hpp>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "camera/ConversionTable.hpp"
#include "camera/ScannerModel.hpp"
#include "core/AtomicFile.hpp"
#include "core/Cloud.hpp"
#include "core/RangeImage.hpp"
#include "core/Shared.hpp"
#include "filters/PlaneExtraction.hpp"
#include "mapping/Grid2D.hpp"
#include "pipeline/Params.hpp"

namespace rangenav {

struct CSpace;  // planning/CSpace.hpp

/// What one stage hands to the next. Clouds from range images stay organized (rows x cols, NaN
/// holes) through every stage that can keep that; voxel output is unorganized (rows = 1).
/// The image, cloud, grid and planes are shared, immutable buffers (core/Shared.hpp): a stage
/// copies the PipelineData it passes on (copyOf: a few pointers and the results table) and
/// replaces only what it changes, so nothing it leaves alone is copied.
struct PipelineData {
  std::string source;                      ///< the file the data was read from
  Shared<RangeImage> image;                ///< raw range image [range units]
  std::optional<ScannerParams> model;      ///< the scanner model the image belongs to, if known
  std::shared_ptr<const ConversionTable> table;  ///< `model`'s lookup table (filters.project), shared per process
  Shared<OrganizedCloud> cloud;            ///< [m], in `frame`
  std::string frame = "sensor";            ///< "sensor", or "world" after filters.transform
  SharedList<ExtractedPlane> planes;       ///< planes of `cloud` (filters.planes), largest first
  Shared<Grid2D> grid;                     ///< 2-D occupancy grid, world frame (mapping.occupancy)
  std::shared_ptr<const CSpace> cspace;    ///< classified configuration space of `grid` (planning.plan)
  std::vector<Eigen::Vector2i> path;       ///< planned path, cells (col, row) of `grid`, start to goal (planning.plan)
  nlohmann::json results = nlohmann::json::object();  ///< named results by stage tag (for writers.summary)

  std::size_t pointCount() const;          ///< finite cloud points, else valid image pixels
};
using DataPtr = std::shared_ptr<const PipelineData>;

/// One stage's measurements, collected by runPipeline.
struct StageTiming {
  std::string tag, type;
  double seconds = 0.0;          ///< [s] wall time of process()
  std::size_t points_in = 0;     ///< finite points (or valid pixels) of the first input
  std::size_t points_out = 0;    ///< same for the output
};

/// One file a stage writes (Stage::outputs): the parameter that names it and its file name pattern.
struct OutputSpec {
  std::string key;      ///< the parameter it comes from ("filename", "safe_map"), for errors
  std::string pattern;  ///< "{stem}" = the input's stem; relative names go under the output directory
};

/// What a stage sees of the run: where outputs go, the input's stem, the outputs staged so far.
class StageContext {
public:
  StageContext(std::string out_dir, std::string stem, std::string pipeline_file, StagedOutputs& outputs);

  /// Output path for a writer's filename pattern: "{stem}" replaced by the input's stem, relative
  /// paths taken under the output directory.
  std::string resolveOutput(const std::string& pattern) const;
  /// A temporary path for `target` that becomes `target` when the whole run succeeds (StagedOutputs).
  /// `target` must be one of the declared outputs once declareOutputs was called: a stage
  /// writing a file it did not list in Stage::outputs() is an Error.
  std::string stageOutput(const std::string& target);
  /// The files the run's stages declared (resolved); runPipeline sets them before running.
  void declareOutputs(std::vector<std::string> targets);

  const std::string& stem() const { return stem_; }
  const std::string& pipelineFile() const { return pipeline_file_; }
  const std::vector<std::string>& outputs() const { return targets_; }
  /// Timings of every stage processed so far (all of them by the time finish() runs).
  std::vector<StageTiming> timings;
  std::string input;  ///< the run's input file ("" when the readers name their own)

private:
  std::string out_dir_, stem_, pipeline_file_;
  StagedOutputs& outputs_;
  std::vector<std::string> targets_;
  std::vector<std::string> declared_;
  bool check_declared_ = false;
};

/// Static description of a stage type.
struct StageInfo {
  std::string type;          ///< "filters.median"
  std::string description;
  int min_inputs = 1, max_inputs = 1;  ///< readers 0, 0
};

class Stage {
public:
  virtual ~Stage() = default;
  virtual StageInfo info() const = 0;
  /// Binds every parameter to a config field (ps.add(...)): one line each.
  virtual void declare(ParamSet& ps) = 0;
  /// Validates every parameter (after ps.parse); throw ConfigError(ps.error(key, what)).
  virtual void configure(const ParamSet& ps) { (void)ps; }
  /// Turns the inputs into this stage's output (writers pass their input on).
  virtual DataPtr process(const std::vector<DataPtr>& inputs, StageContext& ctx) = 0;
  /// Called once after every stage has processed (in the same order).
  virtual void finish(StageContext& ctx) { (void)ctx; }

  /// Readers: the file they read (so `rangenav run PIPE INPUT` can replace it).
  virtual std::string* inputFilename() { return nullptr; }
  /// Writers: every file they may write, as patterns (known after configure). The pipeline checks
  /// them for clashes before running, stages and removes them together, and batch --resume
  /// verifies them; writing a file not listed here is an error.
  virtual std::vector<OutputSpec> outputs() const { return {}; }

  const std::string& tag() const { return tag_; }
  void setTag(std::string tag) { tag_ = std::move(tag); }

private:
  std::string tag_;
};

}  // namespace rangenav
