/// \file stages_writers.cpp
/// writers.pcd and writers.summary. Writers pass their input on, so stages may follow them.
#include <nlohmann/json.hpp>

#include "core/AtomicFile.hpp"
#include "core/Error.hpp"
#include "core/Json.hpp"
#include "filters/CloudFilters.hpp"
#include "io/CloudIO.hpp"
#include "io/PcdEncoding.hpp"
#include "pipeline/StageUtil.hpp"

namespace rangenav::stages {
namespace {

// ---- writers.pcd ------------------------------------------------------------------------------

class PcdWriter final : public Stage {
public:
  StageInfo info() const override {
    return {"writers.pcd",
            "Writes the cloud in the format of its extension: .pcd (x y z intensity, F4; organized clouds keep "
            "width x height and NaN), .ply (binary or ascii) or .xyz/.asc text (PLY and XYZ leave invalid points "
            "out unless invalid = nan)",
            1, 1};
  }
  void declare(ParamSet& ps) override {
    ps.add("filename", filename_, "{stem}.pcd", "output file, relative to --out; {stem} = the input's stem; .pcd, .ply, .xyz or .asc");
    ps.add("format", format_, "", "pcd | ply | xyz; empty: from the filename's extension");
    ps.add("encoding", encoding_, "binary_compressed", "PCD: ascii | binary | binary_compressed; PLY: ascii, else binary");
    ps.add("invalid", invalid_, "", "drop | nan: leave invalid (NaN) points out or keep them; empty: nan for PCD, drop for PLY and XYZ");
  }
  void configure(const ParamSet& ps) override {
    if (filename_.empty()) throw ConfigError(ps.error("filename", "expected a file name"));
    try {
      options_.encoding = pcdEncodingFromString(encoding_);
    } catch (const InputError&) {
      throw ConfigError(ps.error("encoding", "expected ascii, binary or binary_compressed, got '" + encoding_ + "'"));
    }
    try {
      if (!format_.empty()) options_.format = cloudFormatFromString(format_, "format");
    } catch (const InputError&) {
      throw ConfigError(ps.error("format", "expected pcd, ply or xyz, got '" + format_ + "'"));
    }
    try {
      const auto ext = cloudFormatFromExtension(filename_);
      if (!options_.format && !ext)
        throw ConfigError(ps.error("filename", "'" + filename_ + "' has no extension; expected .pcd, .ply, .xyz or .asc, or set format"));
      if (options_.format && ext && *ext != *options_.format)
        throw ConfigError(ps.error("format", "'" + format_ + "' contradicts the extension of '" + filename_ + "'"));
      if (!options_.format) options_.format = ext;  // fixed now: the staged temporary's name does not decide
    } catch (const ConfigError&) {
      throw;
    } catch (const InputError&) {
      throw ConfigError(ps.error("filename", "'" + filename_ + "': unknown extension (expected .pcd, .ply, .xyz or .asc)"));
    }
    try {
      if (!invalid_.empty()) options_.invalid = invalidPointsFromString(invalid_, "invalid");
    } catch (const InputError&) {
      throw ConfigError(ps.error("invalid", "expected drop or nan, got '" + invalid_ + "'"));
    }
  }
  DataPtr process(const std::vector<DataPtr>& in, StageContext& ctx) override {
    const OrganizedCloud& c = requireCloud(firstInput(in));
    writeCloud(ctx.stageOutput(ctx.resolveOutput(filename_)), c, options_);
    return in.front();
  }
  std::vector<OutputSpec> outputs() const override { return {{"filename", filename_}}; }

private:
  std::string filename_, format_, encoding_, invalid_;
  CloudWriteOptions options_;
};

// ---- writers.summary --------------------------------------------------------------------------

class SummaryWriter final : public Stage {
public:
  StageInfo info() const override {
    return {"writers.summary",
            "Writes a JSON summary when the run ends: input, per-stage timings and point counts, and every "
            "stage's results upstream of it (plane table with angles, gate counts, ...)",
            1, 1};
  }
  void declare(ParamSet& ps) override {
    ps.add("filename", filename_, "{stem}.summary.json", "output file, relative to --out; {stem} = the input's stem");
  }
  void configure(const ParamSet& ps) override {
    if (filename_.empty()) throw ConfigError(ps.error("filename", "expected a file name"));
  }
  DataPtr process(const std::vector<DataPtr>& in, StageContext& ctx) override {
    input_ = in.front();
    target_ = ctx.resolveOutput(filename_);
    path_ = ctx.stageOutput(target_);  // reserved now, written in finish()
    return in.front();
  }
  void finish(StageContext& ctx) override {
    const PipelineData& d = *input_;
    nlohmann::json stages = nlohmann::json::array();
    double total = 0;
    for (const auto& t : ctx.timings) {
      stages.push_back({{"tag", t.tag}, {"type", t.type}, {"seconds", t.seconds}, {"points_in", t.points_in}, {"points_out", t.points_out}});
      total += t.seconds;
    }
    nlohmann::json j = {{"pipeline", ctx.pipelineFile()},
                        {"input", ctx.input},
                        {"source", d.source},
                        {"stages", stages},
                        {"stage_seconds_total", total},
                        {"results", d.results}};
    if (d.image) j["image"] = {{"rows", d.image->rows}, {"cols", d.image->cols}, {"valid_pixels", d.image->validCount()}};
    if (d.cloud)
      j["cloud"] = {{"rows", d.cloud->rows}, {"cols", d.cloud->cols}, {"points", d.cloud->size()},
                    {"finite_points", d.cloud->validCount()}, {"organized", isOrganized(*d.cloud)}, {"frame", d.frame}};
    writeFileAtomically(path_, dumpJson(j) + "\n");
  }
  std::vector<OutputSpec> outputs() const override { return {{"filename", filename_}}; }

private:
  std::string filename_, target_, path_;
  DataPtr input_;
};

}  // namespace

std::unique_ptr<Stage> makePcdWriter() { return std::make_unique<PcdWriter>(); }
std::unique_ptr<Stage> makeSummaryWriter() { return std::make_unique<SummaryWriter>(); }

}  // namespace rangenav::stages
