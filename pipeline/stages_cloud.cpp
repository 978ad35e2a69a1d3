/// \file stages_cloud.cpp
/// Cloud stages: filters.voxel, filters.outliers, filters.crop, filters.transform.
#include <Eigen/Geometry>

#include <cmath>
#include <functional>

#include "core/Error.hpp"
#include "core/Geometry.hpp"
#include "core/Yaml.hpp"
#include "filters/CloudFilters.hpp"
#include "pipeline/StageUtil.hpp"
#include "sim/Scene.hpp"

namespace rangenav::stages {
namespace {

void storeFilterResult(PipelineData& out, const std::string& tag, const FilterResult& r) {
  out.cloud = r.cloud;
  out.planes.clear();
  out.results[tag] = {{"kept_points", r.kept}, {"removed_points", r.removed}, {"organized", isOrganized(r.cloud)}};
}

// ---- filters.voxel ----------------------------------------------------------------------------

class Voxel final : public Stage {
public:
  StageInfo info() const override {
    return {"filters.voxel",
            "Voxel-grid down-sampling (pcl::VoxelGrid; centroid per voxel). Clouds whose 32-bit voxel index would "
            "overflow are split into tiles at voxel boundaries; output is unorganized",
            1, 1};
  }
  void declare(ParamSet& ps) override {
    ps.add("leaf_m", leaf_m_, 0.05, "m", "voxel edge length, > 0");
    ps.add("min_points", min_points_, 1, "points", "drop voxels with fewer points, >= 1");
  }
  void configure(const ParamSet& ps) override {
    if (!(leaf_m_ > 0)) throw ConfigError(ps.error("leaf_m", "expected a number > 0"));
    if (min_points_ < 1) throw ConfigError(ps.error("min_points", "expected an integer >= 1"));
  }
  DataPtr process(const std::vector<DataPtr>& in, StageContext&) override {
    const VoxelResult r = voxelDownsample(requireCloud(firstInput(in)), VoxelOptions{leaf_m_, static_cast<unsigned>(min_points_)});
    auto out = copyOf(firstInput(in));
    out->cloud = r.cloud;
    out->planes.clear();
    out->results[tag()] = {{"voxels", r.cloud.size()}, {"tiles", r.tiles}};
    return out;
  }

private:
  double leaf_m_ = 0.05;
  int min_points_ = 1;
};

// ---- filters.outliers -------------------------------------------------------------------------

class Outliers final : public Stage {
public:
  StageInfo info() const override {
    return {"filters.outliers",
            "Statistical outlier removal (pcl::StatisticalOutlierRemoval): drops points whose mean distance to their "
            "mean_k neighbours exceeds mean + stddev_mult * stddev; organized clouds keep their grid (NaN)",
            1, 1};
  }
  void declare(ParamSet& ps) override {
    ps.add("mean_k", mean_k_, 8, "points", "neighbours per point, 1..1000");
    ps.add("stddev_mult", stddev_mult_, 1.0, "", "threshold in standard deviations, >= 0");
  }
  void configure(const ParamSet& ps) override {
    if (mean_k_ < 1 || mean_k_ > 1000) throw ConfigError(ps.error("mean_k", "expected an integer in [1, 1000] (docs/limits.md)"));
    if (!(stddev_mult_ >= 0)) throw ConfigError(ps.error("stddev_mult", "expected a number >= 0"));
  }
  DataPtr process(const std::vector<DataPtr>& in, StageContext&) override {
    const FilterResult r = removeStatisticalOutliers(requireCloud(firstInput(in)), OutlierOptions{mean_k_, stddev_mult_});
    auto out = copyOf(firstInput(in));
    storeFilterResult(*out, tag(), r);
    return out;
  }

private:
  int mean_k_ = 8;
  double stddev_mult_ = 1.0;
};

// ---- filters.crop -----------------------------------------------------------------------------

class Crop final : public Stage {
public:
  StageInfo info() const override {
    return {"filters.crop", "Axis-aligned crop box (pcl::CropBox), bounds inclusive; organized clouds keep their grid (NaN)", 1, 1};
  }
  void declare(ParamSet& ps) override {
    ps.add("min_m", min_, {}, 3, "m", "box corner [x, y, z] (required)");
    ps.add("max_m", max_, {}, 3, "m", "box corner [x, y, z] (required), >= min_m");
    ps.add("negative", negative_, false, "keep the points outside the box instead");
  }
  void configure(const ParamSet& ps) override {
    if (min_.empty()) throw ConfigError(ps.error("min_m", "required: [x, y, z]"));
    if (max_.empty()) throw ConfigError(ps.error("max_m", "required: [x, y, z]"));
    for (int a = 0; a < 3; ++a)
      if (min_[a] > max_[a]) throw ConfigError(ps.error("max_m", "expected max_m >= min_m on every axis"));
  }
  DataPtr process(const std::vector<DataPtr>& in, StageContext&) override {
    CropOptions o;
    o.min_m = Eigen::Vector3d(min_[0], min_[1], min_[2]);
    o.max_m = Eigen::Vector3d(max_[0], max_[1], max_[2]);
    o.negative = negative_;
    const FilterResult r = cropBox(requireCloud(firstInput(in)), o);
    auto out = copyOf(firstInput(in));
    storeFilterResult(*out, tag(), r);
    return out;
  }

private:
  std::vector<double> min_, max_;
  bool negative_ = false;
};

// ---- filters.transform ------------------------------------------------------------------------

class Transform final : public Stage {
public:
  StageInfo info() const override {
    return {"filters.transform",
            "Rigid transform p_world = T_world_sensor * p_sensor, from position_m + rpy_deg, a 4x4 matrix or a pose "
            "file (YAML with position_m + rpy_deg or matrix); organization and NaN holes kept",
            1, 1};
  }
  void declare(ParamSet& ps) override {
    ps.add("position_m", position_, {0, 0, 0}, 3, "m", "translation of T_world_sensor");
    ps.add("rpy_deg", rpy_, {0, 0, 0}, 3, "deg", "roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll)");
    ps.add("matrix", matrix_, {}, 16, "m", "T_world_sensor as a row-major 4x4 matrix (instead of position_m/rpy_deg)");
    ps.add("pose_file", pose_file_, "", "YAML file with position_m + rpy_deg, or matrix (instead of the above)");
  }
  void configure(const ParamSet& ps) override {
    const bool euler = ps.given("position_m") || ps.given("rpy_deg");
    if (!matrix_.empty() && euler) throw ConfigError(ps.error("matrix", "give either matrix or position_m/rpy_deg, not both"));
    if (!pose_file_.empty() && (euler || !matrix_.empty()))
      throw ConfigError(ps.error("pose_file", "give either pose_file or the pose itself, not both"));
    if (pose_file_.empty()) {
      T_world_sensor_ = poseFrom(position_, rpy_, matrix_, [&](const std::string& k, const std::string& w) { return ps.error(k, w); });
      return;
    }
    const YAML::Node root = loadYamlFile(pose_file_);
    const YamlMap m(root, pose_file_);
    std::vector<double> pos{0, 0, 0}, rpy{0, 0, 0}, mat;
    if (m.has("matrix")) {
      const YAML::Node n = m.getNode("matrix");
      std::vector<std::string> flat;
      const std::function<void(const YAML::Node&)> walk = [&](const YAML::Node& x) {
        if (x.IsSequence()) for (const auto& e : x) walk(e);
        else if (x.IsScalar()) flat.push_back(x.Scalar());
        else throw ConfigError(m.place("matrix") + ": expected 16 numbers");
      };
      walk(n);
      if (flat.size() != 16) throw ConfigError(m.place("matrix") + ": expected 16 numbers (4x4), got " + std::to_string(flat.size()));
      for (const auto& s : flat) {
        try {
          mat.push_back(YAML::Node(s).as<double>());
        } catch (const YAML::Exception&) {
          throw ConfigError(m.place("matrix") + ": expected numbers, got '" + s + "'");
        }
      }
      if (m.has("position_m") || m.has("rpy_deg")) throw ConfigError(m.place("matrix") + ": give either matrix or position_m/rpy_deg");
    } else {
      const auto p = m.getVec3("position_m", {0, 0, 0});
      const auto r = m.getVec3("rpy_deg", {0, 0, 0});
      pos.assign(p.begin(), p.end());
      rpy.assign(r.begin(), r.end());
    }
    m.finish();
    T_world_sensor_ = poseFrom(pos, rpy, mat, [&](const std::string& k, const std::string& w) { return m.place(k) + ": " + w; });
  }
  DataPtr process(const std::vector<DataPtr>& in, StageContext&) override {
    const OrganizedCloud& c = requireCloud(firstInput(in));
    auto out = copyOf(firstInput(in));
    OrganizedCloud t = c;
    for (auto& p : t.points) {
      if (!isFinite(p)) continue;
      const Eigen::Vector3d q = T_world_sensor_ * Eigen::Vector3d(p.x, p.y, p.z);
      p.x = static_cast<float>(q.x());
      p.y = static_cast<float>(q.y());
      p.z = static_cast<float>(q.z());
    }
    out->cloud = std::move(t);
    out->frame = "world";
    out->planes.clear();
    std::vector<double> m(16);
    for (int r = 0; r < 4; ++r)
      for (int k = 0; k < 4; ++k) m[static_cast<std::size_t>(4 * r + k)] = T_world_sensor_.matrix()(r, k);
    out->results[tag()] = {{"T_world_sensor", m}};
    return out;
  }

private:
  std::vector<double> position_, rpy_, matrix_;
  std::string pose_file_;
  Eigen::Isometry3d T_world_sensor_ = Eigen::Isometry3d::Identity();
};

}  // namespace

Eigen::Isometry3d poseFrom(const std::vector<double>& position, const std::vector<double>& rpy_deg, const std::vector<double>& matrix,
                           const std::function<std::string(const std::string&, const std::string&)>& err) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (!matrix.empty()) {
    Eigen::Matrix4d M;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) M(r, c) = matrix[static_cast<std::size_t>(4 * r + c)];
    if (!M.allFinite()) throw ConfigError(err("matrix", "expected 16 finite numbers"));
    if (!(M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).isZero(1e-12)) throw ConfigError(err("matrix", "the last row must be [0, 0, 0, 1]"));
    const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
    if (!(R.transpose() * R - Eigen::Matrix3d::Identity()).isZero(1e-6) || R.determinant() < 0)
      throw ConfigError(err("matrix", "the upper-left 3x3 block must be a rotation (orthonormal, det +1, to 1e-6)"));
    T.linear() = R;
    T.translation() = M.topRightCorner<3, 1>();
    return T;
  }
  for (const double v : position)
    if (!std::isfinite(v)) throw ConfigError(err("position_m", "expected three finite numbers"));
  for (const double v : rpy_deg)
    if (!std::isfinite(v)) throw ConfigError(err("rpy_deg", "expected three finite numbers"));
  T.linear() = rotationFromRpy(deg2rad(rpy_deg[0]), deg2rad(rpy_deg[1]), deg2rad(rpy_deg[2]));
  T.translation() = Eigen::Vector3d(position[0], position[1], position[2]);
  return T;
}

std::unique_ptr<Stage> makeVoxel() { return std::make_unique<Voxel>(); }
std::unique_ptr<Stage> makeOutliers() { return std::make_unique<Outliers>(); }
std::unique_ptr<Stage> makeCrop() { return std::make_unique<Crop>(); }
std::unique_ptr<Stage> makeTransform() { return std::make_unique<Transform>(); }

}  // namespace rangenav::stages
