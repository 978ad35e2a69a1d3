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
#include "pipeline/Stages.hpp"

namespace rangenav::stages {
namespace {

// ---- writers.pcd ------------------------------------------------------------------------------

class PcdWriter final : public Stage {
public:
  StageInfo info() const override {
    return {"writers.pcd", "Writes the cloud as PCD (x y z intensity, F4; organized clouds keep width x height and NaN)", 1, 1};
  }
  void declare(ParamSet& ps) override {
    ps.add("filename", filename_, "{stem}.pcd", "output file, relative to --out; {stem} = the input's stem");
    ps.add("encoding", encoding_, "binary_compressed", "ascii | binary | binary_compressed");
  }
  void configure(const ParamSet& ps) override {
    if (filename_.empty()) throw ConfigError(ps.error("filename", "expected a file name"));
    try {
      enc_ = pcdEncodingFromString(encoding_);
    } catch (const InputError&) {
      throw ConfigError(ps.error("encoding", "expected ascii, binary or binary_compressed, got '" + encoding_ + "'"));
    }
  }
  DataPtr process(const std::vector<DataPtr>& in, StageContext& ctx) override {
    const OrganizedCloud& c = requireCloud(firstInput(in));
    writeCloudPcd(ctx.stageOutput(ctx.resolveOutput(filename_)), c, enc_);
    return in.front();
  }
  std::string outputPattern() const override { return filename_; }

private:
  std::string filename_, encoding_;
  PcdEncoding enc_ = PcdEncoding::BinaryCompressed;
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
  std::string outputPattern() const override { return filename_; }

private:
  std::string filename_, target_, path_;
  DataPtr input_;
};

}  // namespace

std::unique_ptr<Stage> makePcdWriter() { return std::make_unique<PcdWriter>(); }
std::unique_ptr<Stage> makeSummaryWriter() { return std::make_unique<SummaryWriter>(); }

}  // namespace rangenav::stages
