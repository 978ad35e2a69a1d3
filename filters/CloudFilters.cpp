/// \file CloudFilters.cpp
/// pcl::VoxelGrid (with overflow tiling), pcl::StatisticalOutlierRemoval and pcl::CropBox.
#include "filters/CloudFilters.hpp"

#include <pcl/console/print.h>
#include <pcl/filters/crop_box.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <string>

#include "core/Error.hpp"
#include "io/PclConsole.hpp"

namespace rangenav {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();


/// Dense PCL copy of the finite points; `index[i]` is the source index of PCL point i.
/// The points c.points[index[k]], k = 0.., as an unorganized dense PCL cloud.
pcl::PointCloud<pcl::PointXYZI>::Ptr gather(const OrganizedCloud& c, const std::vector<std::size_t>& index) {
  pcl::PointCloud<pcl::PointXYZI>::Ptr out(new pcl::PointCloud<pcl::PointXYZI>);
  out->resize(index.size());
  for (std::size_t k = 0; k < index.size(); ++k) {
    const CloudPoint& p = c.points[index[k]];
    pcl::PointXYZI& q = (*out)[k];
    q.x = p.x;
    q.y = p.y;
    q.z = p.z;
    q.intensity = p.intensity;
  }
  out->width = static_cast<std::uint32_t>(index.size());
  out->height = 1;
  out->is_dense = true;
  return out;
}

pcl::PointCloud<pcl::PointXYZI>::Ptr denseCopy(const OrganizedCloud& c, std::vector<std::size_t>& index) {
  index.clear();
  for (std::size_t i = 0; i < c.points.size(); ++i)
    if (isFinite(c.points[i])) index.push_back(i);
  return gather(c, index);
}

/// Keeps the points whose dense indices are in `kept` (organized: others NaN; else compacted).
FilterResult keepPoints(const OrganizedCloud& c, const std::vector<std::size_t>& index, const pcl::Indices& kept) {
  FilterResult r;
  r.kept = kept.size();
  r.removed = index.size() - kept.size();
  if (isOrganized(c)) {
    r.cloud.rows = c.rows;
    r.cloud.cols = c.cols;
    r.cloud.points.assign(c.points.size(), CloudPoint{kNaN, kNaN, kNaN, kNaN});
    for (const auto k : kept) r.cloud.points[index[static_cast<std::size_t>(k)]] = c.points[index[static_cast<std::size_t>(k)]];
  } else {
    r.cloud.rows = 1;
    r.cloud.points.reserve(kept.size());
    std::vector<std::size_t> src;
    src.reserve(kept.size());
    for (const auto k : kept) src.push_back(index[static_cast<std::size_t>(k)]);
    std::sort(src.begin(), src.end());  // keep the input order
    for (const auto i : src) r.cloud.points.push_back(c.points[i]);
    r.cloud.cols = static_cast<int>(r.cloud.points.size());
  }
  return r;
}

}  // namespace

bool isOrganized(const OrganizedCloud& c) {
  return c.rows > 1 && c.cols > 0 && c.points.size() == static_cast<std::size_t>(c.rows) * static_cast<std::size_t>(c.cols);
}

bool VoxelGridExtent::overflows() const {
  // 128-bit product: three 32-bit-range counts can overflow 64 bits.
  return static_cast<__int128>(dx) * dy * dz > static_cast<__int128>(std::numeric_limits<std::int32_t>::max());
}

namespace {

/// PCL's arithmetic (float bounding box, float inverse leaf) over the points of `idx`.
VoxelGridExtent extentOf(const OrganizedCloud& c, const std::vector<std::size_t>& idx, float inv) {
  VoxelGridExtent e;
  Eigen::Array3f lo = Eigen::Array3f::Constant(std::numeric_limits<float>::max());
  Eigen::Array3f hi = Eigen::Array3f::Constant(std::numeric_limits<float>::lowest());
  for (const auto i : idx) {
    const Eigen::Array3f p(c.points[i].x, c.points[i].y, c.points[i].z);
    lo = lo.min(p);
    hi = hi.max(p);
  }
  e.points = idx.size();
  if (idx.empty()) return e;
  // As PCL: int64((max - min) * inv) + 1, in float; clamped so that absurd extents stay defined.
  const auto count = [](float span) {
    return span < 4e18f ? static_cast<std::int64_t>(span) + 1 : std::int64_t{4000000000000000000};
  };
  e.dx = count((hi[0] - lo[0]) * inv);
  e.dy = count((hi[1] - lo[1]) * inv);
  e.dz = count((hi[2] - lo[2]) * inv);
  return e;
}

struct VoxelJob {
  const OrganizedCloud& cloud;
  float inv;
  unsigned min_points;
  VoxelResult& out;
  std::size_t tiles = 0;

  /// Absolute voxel index of point i on `axis`, as PCL computes it (floor(p * inv)).
  std::int64_t voxelIndex(std::size_t i, int axis) const {
    const float v = axis == 0 ? cloud.points[i].x : axis == 1 ? cloud.points[i].y : cloud.points[i].z;
    return static_cast<std::int64_t>(std::floor(static_cast<double>(v * inv)));
  }

  void run(const std::vector<std::size_t>& idx) {
    if (idx.empty()) return;
    const VoxelGridExtent e = extentOf(cloud, idx, inv);
    if (!e.overflows()) {
      filterTile(idx);
      return;
    }
    // Split at a voxel boundary along the axis with the most voxels.
    const std::int64_t d[3] = {e.dx, e.dy, e.dz};
    const int axis = static_cast<int>(std::max_element(d, d + 3) - d);
    std::int64_t lo = std::numeric_limits<std::int64_t>::max(), hi = std::numeric_limits<std::int64_t>::min();
    for (const auto i : idx) {
      const std::int64_t v = voxelIndex(i, axis);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    if (lo == hi)  // cannot happen while d >= 2 on the largest axis; guards against float surprises
      throw InputError("filters.voxel: cannot split the cloud into tiles whose voxel index fits 32 bits");
    const std::int64_t mid = lo + (hi - lo) / 2;
    std::vector<std::size_t> left, right;
    for (const auto i : idx) (voxelIndex(i, axis) <= mid ? left : right).push_back(i);
    run(left);
    run(right);
  }

  void filterTile(const std::vector<std::size_t>& idx) {
    const pcl::PointCloud<pcl::PointXYZI>::Ptr tile = gather(cloud, idx);
    pcl::VoxelGrid<pcl::PointXYZI> grid;
    grid.setInputCloud(tile);
    grid.setLeafSize(1.0f / inv, 1.0f / inv, 1.0f / inv);
    grid.setMinimumPointsNumberPerVoxel(min_points);
    pcl::PointCloud<pcl::PointXYZI> filtered;
    grid.filter(filtered);
    ++tiles;
    for (const auto& q : filtered) out.cloud.points.push_back(CloudPoint{q.x, q.y, q.z, q.intensity});
  }
};

}  // namespace

VoxelGridExtent voxelGridExtent(const OrganizedCloud& cloud, double leaf_m) {
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < cloud.points.size(); ++i)
    if (isFinite(cloud.points[i])) idx.push_back(i);
  return extentOf(cloud, idx, 1.0f / static_cast<float>(leaf_m));
}

VoxelResult voxelDownsample(const OrganizedCloud& cloud, const VoxelOptions& o) {
  if (!(o.leaf_m > 0) || !std::isfinite(o.leaf_m)) throw ConfigError("filters.voxel: leaf_m must be > 0");
  if (o.min_points_per_voxel < 1) throw ConfigError("filters.voxel: min_points_per_voxel must be >= 1");
  silencePclConsole();
  // PCL stores the inverse leaf as a float and uses 1/that back as the leaf: do the same.
  const float inv = 1.0f / static_cast<float>(o.leaf_m);
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    if (!isFinite(cloud.points[i])) continue;
    for (const float v : {cloud.points[i].x, cloud.points[i].y, cloud.points[i].z})
      if (std::fabs(static_cast<double>(v) * inv) > static_cast<double>(std::numeric_limits<std::int32_t>::max()))
        throw InputError("filters.voxel: point " + std::to_string(i) + " lies " + std::to_string(v) +
                         " m from the origin, beyond the 32-bit voxel index range for leaf_m = " +
                         std::to_string(o.leaf_m) + " (use a larger leaf or move the cloud nearer the origin)");
    idx.push_back(i);
  }
  VoxelResult out;
  VoxelJob job{cloud, inv, o.min_points_per_voxel, out};
  job.run(idx);
  out.tiles = std::max<std::size_t>(job.tiles, 1);
  out.cloud.rows = 1;
  out.cloud.cols = static_cast<int>(out.cloud.points.size());
  return out;
}

FilterResult removeStatisticalOutliers(const OrganizedCloud& cloud, const OutlierOptions& o) {
  if (o.mean_k < 1) throw ConfigError("filters.outliers: mean_k must be >= 1");
  if (!(o.stddev_mult >= 0) || !std::isfinite(o.stddev_mult)) throw ConfigError("filters.outliers: stddev_mult must be >= 0");
  silencePclConsole();
  std::vector<std::size_t> index;
  const auto dense = denseCopy(cloud, index);
  if (index.size() < static_cast<std::size_t>(o.mean_k) + 2)
    throw InputError("filters.outliers: the cloud has " + std::to_string(index.size()) +
                     " finite points, need at least mean_k + 2 = " + std::to_string(o.mean_k + 2));
  pcl::StatisticalOutlierRemoval<pcl::PointXYZI> sor;
  sor.setInputCloud(dense);
  sor.setMeanK(o.mean_k);
  sor.setStddevMulThresh(o.stddev_mult);
  pcl::Indices kept;
  sor.filter(kept);
  return keepPoints(cloud, index, kept);
}

FilterResult cropBox(const OrganizedCloud& cloud, const CropOptions& o) {
  for (int a = 0; a < 3; ++a)
    if (!(o.min_m[a] <= o.max_m[a]))
      throw ConfigError("filters.crop: min_m must not exceed max_m (axis " + std::string(1, "xyz"[a]) + ")");
  silencePclConsole();
  std::vector<std::size_t> index;
  const auto dense = denseCopy(cloud, index);
  pcl::Indices kept;
  if (!index.empty()) {
    pcl::CropBox<pcl::PointXYZI> box;
    box.setInputCloud(dense);
    box.setMin(Eigen::Vector4f(static_cast<float>(o.min_m.x()), static_cast<float>(o.min_m.y()), static_cast<float>(o.min_m.z()), 1.0f));
    box.setMax(Eigen::Vector4f(static_cast<float>(o.max_m.x()), static_cast<float>(o.max_m.y()), static_cast<float>(o.max_m.z()), 1.0f));
    box.setNegative(o.negative);
    box.filter(kept);
  }
  return keepPoints(cloud, index, kept);
}

}  // namespace rangenav
