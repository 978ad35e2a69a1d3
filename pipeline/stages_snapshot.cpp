/// \file stages_snapshot.cpp
/// writers.snapshot: a headless PNG of what the stage receives, through rangenav::viz. A cloud is
/// drawn coloured by height, intensity, plane label or plane residual; a 2-D grid (mapping.occupancy)
/// is drawn top-down with the planned path (planning.plan) when there is one.
#include <cmath>
#include <limits>

#include "core/Error.hpp"
#include "pipeline/StageUtil.hpp"
#include "viz/Render.hpp"

namespace rangenav::stages {
namespace {

class SnapshotWriter final : public Stage {
public:
  StageInfo info() const override {
    return {"writers.snapshot",
            "Writes a PNG snapshot (VTK offscreen; starts its own Xvfb when DISPLAY is unset): the 2-D grid and "
            "path when the input has a grid, else the cloud coloured by height, intensity, label (planes) or "
            "residual (distance to its plane)",
            1, 1};
  }
  void declare(ParamSet& ps) override {
    ps.add("filename", filename_, "{stem}.png", "output PNG, relative to --out; {stem} = the input's stem");
    ps.add("color", color_, "height", "height | intensity | label | residual (label and residual need filters.planes)");
    ps.add("view", view_, "iso", "front | top | iso | sensor");
    ps.add("width", width_, 1024, "px", "image width");
    ps.add("height", height_, 768, "px", "image height");
    ps.add("title", title_, "", "text drawn at the top");
  }
  void configure(const ParamSet& ps) override {
    if (filename_.empty()) throw ConfigError(ps.error("filename", "expected a file name"));
    try {
      opt_.color = viz::colorByFromString(color_, "color");
    } catch (const InputError&) {
      throw ConfigError(ps.error("color", "expected height, intensity, label or residual, got '" + color_ + "'"));
    }
    if (opt_.color == viz::ColorBy::Rgb) throw ConfigError(ps.error("color", "rgb is not carried through pipelines"));
    try {
      opt_.view = viz::viewFromString(view_, "view");
    } catch (const InputError&) {
      throw ConfigError(ps.error("view", "expected front, top, iso or sensor, got '" + view_ + "'"));
    }
    if (width_ < 16 || width_ > 8192) throw ConfigError(ps.error("width", "expected 16 to 8192 px"));
    if (height_ < 16 || height_ > 8192) throw ConfigError(ps.error("height", "expected 16 to 8192 px"));
    opt_.width = width_;
    opt_.height = height_;
    opt_.title = title_;
  }
  DataPtr process(const std::vector<DataPtr>& in, StageContext& ctx) override {
    const PipelineData& d = firstInput(in);
    const std::string out = ctx.stageOutput(ctx.resolveOutput(filename_));
    if (d.grid) {
      std::vector<std::array<double, 2>> path_m;
      for (const auto& c : d.path) {
        const Eigen::Vector2d p = d.grid->cellCentre(c.x(), c.y());
        path_m.push_back({p.x(), p.y()});
      }
      viz::MapRenderOptions mo;
      mo.width = width_;
      mo.height = height_;
      mo.title = title_;
      viz::renderGrid(*d.grid, path_m, mo, out);
      return in.front();
    }
    const OrganizedCloud& cloud = requireCloud(d);
    std::vector<std::uint32_t> labels;
    std::vector<float> residual;
    if (opt_.color == viz::ColorBy::Label || opt_.color == viz::ColorBy::Residual) {
      if (d.planes.empty())
        throw InputError("writers.snapshot: color '" + color_ + "' needs planes: put filters.planes upstream");
      labels.assign(cloud.size(), 0);
      residual.assign(cloud.size(), std::numeric_limits<float>::quiet_NaN());
      for (std::size_t k = 0; k < d.planes.size(); ++k)
        for (auto i : d.planes[k].indices) {
          if (i >= cloud.size()) continue;
          labels[i] = static_cast<std::uint32_t>(k + 1);
          const CloudPoint& p = cloud.points[i];
          residual[i] = static_cast<float>(d.planes[k].plane.distance(Eigen::Vector3d(p.x, p.y, p.z)));
        }
    }
    viz::renderCloud(cloud, opt_, out, labels.empty() ? nullptr : &labels, residual.empty() ? nullptr : &residual);
    return in.front();
  }
  std::vector<OutputSpec> outputs() const override { return {{"filename", filename_}}; }

private:
  std::string filename_, color_, view_, title_;
  int width_ = 1024, height_ = 768;
  viz::RenderOptions opt_;
};

}  // namespace

std::unique_ptr<Stage> makeSnapshotWriter() { return std::make_unique<SnapshotWriter>(); }

}  // namespace rangenav::stages
