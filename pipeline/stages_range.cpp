/// \file stages_range.cpp
/// Range-image stages: filters.median, filters.range_gate, filters.project.
#include <cmath>

#include "camera/ConversionTable.hpp"
#include "core/Error.hpp"
#include "filters/RangeFilters.hpp"
#include "pipeline/StageUtil.hpp"

namespace rangenav::stages {
namespace {

// ---- filters.median ---------------------------------------------------------------------------

class Median final : public Stage {
public:
  StageInfo info() const override {
    return {"filters.median", "k x k median of the raw ranges (pcl::MedianFilter's values, by SIMD kernels); invalid pixels are ignored and stay invalid", 1, 1};
  }
  void declare(ParamSet& ps) override { ps.add("k", k_, 7, "px", "window side, odd (1 = no change)"); }
  void configure(const ParamSet& ps) override {
    if (k_ < 1 || k_ % 2 == 0 || k_ > 101) throw ConfigError(ps.error("k", "expected an odd integer in [1, 101], got " + std::to_string(k_)));
  }
  DataPtr process(const std::vector<DataPtr>& in, StageContext&) override {
    auto out = copyOf(firstInput(in));
    out->image = medianFilter(requireImage(firstInput(in)), k_);
    out->cloud.reset();  // a cloud from before the median would no longer match the image
    out->planes.clear();
    return out;
  }

private:
  int k_ = 7;
};

// ---- filters.range_gate -------------------------------------------------------------------------

class RangeGate final : public Stage {
public:
  StageInfo info() const override {
    return {"filters.range_gate",
            "Invalidates raw pixels outside [min_range_m, max_range_m] (beam length R = (r + r0)*delta) and "
            "wrap-around suspects: pixels whose range differs from the median of their wrap_window x wrap_window "
            "valid neighbours by more than wrap_fraction of the ambiguity interval delta*2^bits",
            1, 1};
  }
  void declare(ParamSet& ps) override {
    ps.add("model", model_, "", "scanner model (file or profile); '' = the one readers.range attached");
    ps.add("min_range_m", min_m_, 0.0, "m", "drop R below this; 0 = the standoff r0*delta");
    ps.add("max_range_m", max_m_, 0.0, "m", "drop R above this; 0 = the maximum (r0 + 2^bits - 1)*delta");
    ps.add("wrap_window", wrap_window_, 7, "px", "median window of the wrap-around check, odd >= 3; 0 = no check");
    ps.add("wrap_fraction", wrap_fraction_, 0.5, "", "jump from the local median, as a fraction of the ambiguity interval, that marks a suspect");
  }
  void configure(const ParamSet& ps) override {
    model_params_ = configureModel(ps, model_, "");
    if (min_m_ < 0) throw ConfigError(ps.error("min_range_m", "expected >= 0"));
    if (max_m_ < 0) throw ConfigError(ps.error("max_range_m", "expected >= 0"));
    if (max_m_ > 0 && min_m_ > max_m_) throw ConfigError(ps.error("max_range_m", "expected >= min_range_m"));
    if (wrap_window_ != 0 && (wrap_window_ < 3 || wrap_window_ % 2 == 0 || wrap_window_ > 101))
      throw ConfigError(ps.error("wrap_window", "expected 0 or an odd integer in [3, 101], got " + std::to_string(wrap_window_)));
    if (!(wrap_fraction_ > 0 && wrap_fraction_ <= 1)) throw ConfigError(ps.error("wrap_fraction", "expected a number in (0, 1]"));
  }
  DataPtr process(const std::vector<DataPtr>& in, StageContext&) override {
    const PipelineData& d = firstInput(in);
    const ScannerParams p = resolveModel(model_params_, "", d);
    const ScannerModel m(p);
    RangeGateOptions o;
    o.min_units = min_m_ > 0 ? m.rangeUnits(min_m_) : 0.0;
    o.max_units = max_m_ > 0 ? m.rangeUnits(max_m_) : p.maxRangeUnits();
    o.wrap_window = wrap_window_;
    o.wrap_jump_units = wrap_fraction_ * p.ambiguityUnits();
    RangeGateResult g = rangeGate(requireImage(d), o);
    auto out = copyOf(d);
    out->image = std::move(g.image);
    out->cloud.reset();
    out->planes.clear();
    out->results[tag()] = {{"below_min_pixels", g.below_min}, {"above_max_pixels", g.above_max},
                           {"wrap_suspect_pixels", g.wrap_suspects}, {"min_units", o.min_units}, {"max_units", o.max_units},
                           {"wrap_jump_units", o.wrap_jump_units}};
    return out;
  }

private:
  std::string model_;
  std::optional<ScannerParams> model_params_;  ///< parsed once, at configure
  double min_m_ = 0, max_m_ = 0, wrap_fraction_ = 0.5;
  int wrap_window_ = 7;
};

// ---- filters.project --------------------------------------------------------------------------

class Project final : public Stage {
public:
  StageInfo info() const override {
    return {"filters.project", "Range image -> organized calibrated cloud (rows x cols, NaN holes) through a scanner model (lookup tables)", 1, 1};
  }
  void declare(ParamSet& ps) override {
    ps.add("model", model_, "", "scanner model (model YAML file or built-in profile); '' = the one readers.range attached");
    ps.add("as", as_, "", "override the model kind: mirror | orthogonal | azimuth-elevation");
  }
  void configure(const ParamSet& ps) override { model_params_ = configureModel(ps, model_, as_); }
  DataPtr process(const std::vector<DataPtr>& in, StageContext&) override {
    const PipelineData& d = firstInput(in);
    const RangeImage& img = requireImage(d);
    const ScannerParams p = resolveModel(model_params_, as_, d);
    // One table per distinct model per process (built on first use, then shared by every image,
    // pipeline instance and batch worker); convert() checks the image size against the model.
    std::shared_ptr<const ConversionTable> table = sharedConversionTable(p);
    auto out = copyOf(d);
    out->model = p;
    out->cloud = table->convert(img);
    out->table = std::move(table);
    out->frame = "sensor";
    out->planes.clear();
    out->results[tag()] = {{"model", toString(p.model)}, {"profile", p.profile}, {"valid_points", out->cloud->validCount()}};
    return out;
  }

private:
  std::string model_, as_;
  std::optional<ScannerParams> model_params_;  ///< parsed once, at configure
};

}  // namespace

std::unique_ptr<Stage> makeMedian() { return std::make_unique<Median>(); }
std::unique_ptr<Stage> makeRangeGate() { return std::make_unique<RangeGate>(); }
std::unique_ptr<Stage> makeProject() { return std::make_unique<Project>(); }

}  // namespace rangenav::stages
