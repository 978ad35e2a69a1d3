/// \file stages_planes.cpp
/// filters.planes: organized clouds through normals + organized multi-plane segmentation on the
/// pixel grid (filters/OrganizedPlanes.hpp), others through seeded RANSAC + least-squares refit;
/// a plane table for writers.summary.
#include "core/Error.hpp"
#include "core/Geometry.hpp"
#include "filters/CloudFilters.hpp"
#include "filters/OrganizedPlanes.hpp"
#include "filters/PlaneExtraction.hpp"
#include "pipeline/StageUtil.hpp"

namespace rangenav::stages {
namespace {

class Planes final : public Stage {
public:
  StageInfo info() const override {
    return {"filters.planes",
            "Plane extraction: organized clouds by region growing on the pixel grid (the method and planes of "
            "pcl::OrganizedMultiPlaneSegmentation on integral-image normals), "
            "others by seeded RANSAC; every plane refit by least squares; coefficients, inliers, RMS and max "
            "residual, angles between all pairs",
            1, 1};
  }
  void declare(ParamSet& ps) override {
    ps.add("method", method_, "auto", "auto (organized when the cloud is) | organized | ransac");
    ps.add("min_points", min_points_, 1500, "points", "smallest plane reported, >= 3");
    ps.add("max_planes", max_planes_, 12, "", "report at most this many, 1..1000");
    ps.add("distance_threshold_m", ransac_.distance_threshold_m, 0.012, "m", "ransac: inlier band half-width, > 0");
    ps.add("max_iterations", ransac_.max_iterations, 500, "", "ransac: iterations per plane, 1..100000");
    ps.add("sample_stride", ransac_.sample_stride, 4, "points", "ransac: sample every n-th point, >= 1");
    ps.add("seed", seed_, 1, "", "ransac: sample order seed, >= 0 (same seed, same planes)");
    ps.add("region_distance_m", organized_.distance_threshold_m, 0.01, "m", "organized: plane-offset difference that still joins pixels, > 0");
    ps.add("angular_threshold_deg", organized_.angular_threshold_deg, 3.0, "deg", "organized: normal difference that still joins pixels, in (0, 90)");
    ps.add("max_depth_change_m", organized_.max_depth_change_m, 0.02, "m", "organized: depth step treated as an edge by the normal estimation, > 0");
    ps.add("normal_smoothing_px", organized_.normal_smoothing_px, 5.0, "px", "organized: normal estimation window, >= 1");
  }
  void configure(const ParamSet& ps) override {
    if (method_ != "auto" && method_ != "organized" && method_ != "ransac")
      throw ConfigError(ps.error("method", "expected auto, organized or ransac, got '" + method_ + "'"));
    if (min_points_ < 3) throw ConfigError(ps.error("min_points", "expected an integer >= 3"));
    if (max_planes_ < 1 || max_planes_ > 1000) throw ConfigError(ps.error("max_planes", "expected an integer in [1, 1000] (docs/limits.md)"));
    if (!(ransac_.distance_threshold_m > 0)) throw ConfigError(ps.error("distance_threshold_m", "expected a number > 0"));
    if (ransac_.max_iterations < 1 || ransac_.max_iterations > 100000)
      throw ConfigError(ps.error("max_iterations", "expected an integer in [1, 100000] (docs/limits.md)"));
    if (ransac_.sample_stride < 1) throw ConfigError(ps.error("sample_stride", "expected an integer >= 1"));
    if (seed_ < 0) throw ConfigError(ps.error("seed", "expected an integer >= 0"));
    if (!(organized_.distance_threshold_m > 0)) throw ConfigError(ps.error("region_distance_m", "expected a number > 0"));
    if (!(organized_.angular_threshold_deg > 0 && organized_.angular_threshold_deg < 90))
      throw ConfigError(ps.error("angular_threshold_deg", "expected a number in (0, 90)"));
    if (!(organized_.max_depth_change_m > 0)) throw ConfigError(ps.error("max_depth_change_m", "expected a number > 0"));
    if (!(organized_.normal_smoothing_px >= 1)) throw ConfigError(ps.error("normal_smoothing_px", "expected a number >= 1"));
    ransac_.min_points = organized_.min_points = static_cast<std::size_t>(min_points_);
    ransac_.max_planes = organized_.max_planes = max_planes_;
    ransac_.seed = static_cast<std::uint32_t>(seed_);
  }
  DataPtr process(const std::vector<DataPtr>& in, StageContext&) override {
    const OrganizedCloud& c = requireCloud(firstInput(in));
    const bool organized = isOrganized(c);
    if (method_ == "organized" && !organized)
      throw InputError("method organized needs an organized cloud, got " + std::to_string(c.rows) + " x " + std::to_string(c.cols));
    const bool use_organized = method_ == "organized" || (method_ == "auto" && organized);
    auto out = copyOf(firstInput(in));
    out->planes = use_organized ? extractPlanesOrganized(c, organized_) : extractPlanes(c, ransac_);

    nlohmann::json table = nlohmann::json::array();
    for (std::size_t i = 0; i < out->planes.size(); ++i) {
      const ExtractedPlane& p = out->planes[i];
      const Eigen::Vector3d& n = p.plane.normal;
      // n.p = d  <=>  a x + b y + c z + e = 0 with (a, b, c, e) = (n, -d)
      table.push_back({{"index", i},
                       {"coefficients", {n.x(), n.y(), n.z(), -p.plane.d}},
                       {"normal", {n.x(), n.y(), n.z()}},
                       {"d_m", p.plane.d},
                       {"inliers", p.indices.size()},
                       {"rms_m", p.stats.rms_m},
                       {"max_residual_m", p.stats.max_m}});
    }
    nlohmann::json angles = nlohmann::json::array();
    for (std::size_t i = 0; i < out->planes.size(); ++i)
      for (std::size_t j = i + 1; j < out->planes.size(); ++j)
        angles.push_back({{"a", i},
                          {"b", j},
                          {"angle_deg", rad2deg(angleBetweenNormals(out->planes[i].plane.normal, out->planes[j].plane.normal))},
                          {"segcomp_angle_deg", rad2deg(segcompAngle(out->planes[i].plane.normal, out->planes[j].plane.normal))}});
    out->results[tag()] = {{"method", use_organized ? "organized" : "ransac"}, {"planes", table}, {"angles", angles}};
    return out;
  }

private:
  std::string method_ = "auto";
  int min_points_ = 1500, max_planes_ = 12, seed_ = 1;
  PlaneExtractionOptions ransac_;
  OrganizedPlaneOptions organized_;
};

}  // namespace

std::unique_ptr<Stage> makePlanes() { return std::make_unique<Planes>(); }

}  // namespace rangenav::stages
