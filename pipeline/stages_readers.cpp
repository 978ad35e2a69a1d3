/// \file stages_readers.cpp
/// readers.range (any range-image format, detected by content) and readers.pcd (PCD in every
/// encoding and point type PCL writes, PLY and XYZ text).
#include <cmath>
#include <cstdlib>
#include <fstream>

#include "camera/ModelConfig.hpp"
#include "core/Error.hpp"
#include "filters/CloudFilters.hpp"
#include "io/CloudIO.hpp"
#include "io/RangeIO.hpp"
#include "pipeline/StageUtil.hpp"

namespace rangenav::stages {

// ---- shared helpers ---------------------------------------------------------------------------

const RangeImage& requireImage(const PipelineData& in) {
  if (!in.image) throw InputError("needs a range image, but its input carries " + std::string(in.cloud ? "a cloud only" : "no data"));
  return *in.image;
}

const OrganizedCloud& requireCloud(const PipelineData& in) {
  if (!in.cloud)
    throw InputError("needs a cloud, but its input carries " +
                     std::string(in.image ? "a range image only (add filters.project before it)" : "no data"));
  return *in.cloud;
}

std::optional<ScannerParams> configureModel(const ParamSet& ps, const std::string& model, const std::string& as) {
  std::optional<ModelKind> kind;
  if (!as.empty()) {
    try {
      kind = modelKindFromString(as, "as");
    } catch (const InputError&) {
      throw ConfigError(ps.error("as", "expected mirror, orthogonal or azimuth-elevation, got '" + as + "'"));
    }
  }
  if (model.empty()) return std::nullopt;
  ScannerParams p;
  try {
    p = loadModel(model);
  } catch (const InputError& e) {
    throw ConfigError(ps.error("model", std::string("expected a model file or profile (") + e.what() + ")"));
  }
  if (kind) p.model = *kind;
  return p;
}

ScannerParams resolveModel(const std::optional<ScannerParams>& configured, const std::string& as, const PipelineData& in) {
  if (configured) return *configured;
  if (!in.model) throw InputError("needs a scanner model: set its 'model' parameter or readers.range's 'model'");
  ScannerParams p = *in.model;
  if (!as.empty()) p.model = modelKindFromString(as, "as");
  return p;
}

namespace {

// ---- readers.range ----------------------------------------------------------------------------

class RangeReader final : public Stage {
public:
  StageInfo info() const override {
    return {"readers.range", "Reads a raw range image (USF .range/.usf, PCD with a range field, PGM), detected by content", 0, 0};
  }
  void declare(ParamSet& ps) override {
    ps.add("filename", filename_, "", "range image to read (INPUT on the command line replaces it)");
    ps.add("invalid_value", invalid_, "0", "raw value meaning 'no return' in integer formats [range units], or 'none'");
    ps.add("model", model_, "", "scanner model attached to the image (model YAML file or built-in profile); '' = none");
    ps.add("as", as_, "", "override the model kind: mirror | orthogonal | azimuth-elevation");
  }
  void configure(const ParamSet& ps) override {
    if (invalid_ == "none") {
      options_.invalid_value.reset();
    } else {
      char* end = nullptr;
      const double v = std::strtod(invalid_.c_str(), &end);
      if (invalid_.empty() || end != invalid_.c_str() + invalid_.size() || !std::isfinite(v))
        throw ConfigError(ps.error("invalid_value", "expected a number or 'none', got '" + invalid_ + "'"));
      options_.invalid_value = v;
    }
    model_params_ = configureModel(ps, model_, as_);
    if (!as_.empty() && model_.empty()) throw ConfigError(ps.error("as", "needs 'model'"));
  }
  DataPtr process(const std::vector<DataPtr>&, StageContext&) override {
    auto out = std::make_shared<PipelineData>();
    out->source = filename_;
    out->image = readRangeImage(filename_, options_);
    out->model = model_params_;
    out->results[tag()] = {{"file", filename_}, {"rows", out->image->rows}, {"cols", out->image->cols},
                           {"valid_pixels", out->image->validCount()}};
    return out;
  }
  std::string* inputFilename() override { return &filename_; }

private:
  std::string filename_, invalid_, model_, as_;
  std::optional<ScannerParams> model_params_;  ///< parsed once, at configure
  RangeReadOptions options_;
};

// ---- readers.pcd ------------------------------------------------------------------------------

class PcdReader final : public Stage {
public:
  StageInfo info() const override {
    return {"readers.pcd",
            "Reads a point cloud: PCD (ascii, binary, binary_compressed; organized or not; XYZ, XYZI, XYZRGB(A), "
            "normals: keeps x, y, z and intensity or NaN), PLY (ascii, binary) or XYZ/ASC text, detected by content",
            0, 0};
  }
  void declare(ParamSet& ps) override { ps.add("filename", filename_, "", "cloud to read (INPUT on the command line replaces it)"); }
  DataPtr process(const std::vector<DataPtr>&, StageContext&) override {
    auto out = std::make_shared<PipelineData>();
    out->source = filename_;
    out->cloud = readCloud(filename_);
    out->results[tag()] = {{"file", filename_}, {"points", out->cloud->size()}, {"finite_points", out->cloud->validCount()},
                           {"organized", isOrganized(*out->cloud)}, {"rows", out->cloud->rows}, {"cols", out->cloud->cols}};
    return out;
  }
  std::string* inputFilename() override { return &filename_; }

private:
  std::string filename_;
};

}  // namespace

std::unique_ptr<Stage> makeRangeReader() { return std::make_unique<RangeReader>(); }
std::unique_ptr<Stage> makePcdReader() { return std::make_unique<PcdReader>(); }

}  // namespace rangenav::stages
