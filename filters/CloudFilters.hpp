#pragma once
/// \file CloudFilters.hpp
/// Point-cloud filters wrapping PCL (pcl::VoxelGrid, pcl::StatisticalOutlierRemoval, pcl::CropBox),
/// with the checks PCL leaves out: a VoxelGrid whose 32-bit voxel index would overflow is split
/// into tiles (PCL would warn and return the input unchanged), every call validates its options and
/// throws, and organized clouds stay organized (removed points become NaN) wherever the filter can
/// keep the organization. PCL stays inside the .cpp; the interface is plain rangenav types.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>

#include "core/Cloud.hpp"

namespace rangenav {

/// True when the cloud has a row x column organization (rows > 1, rows*cols points).
bool isOrganized(const OrganizedCloud& cloud);

/// Voxel counts per axis exactly as pcl::VoxelGrid computes them before its overflow check, in
/// float: d = int64((max - min) * (1/leaf)) + 1, for the finite points' bounding box.
struct VoxelGridExtent {
  std::int64_t dx = 0, dy = 0, dz = 0;  ///< [voxels]
  std::size_t points = 0;               ///< finite points counted
  /// dx*dy*dz > INT32_MAX: pcl::VoxelGrid would warn and return its input unfiltered.
  bool overflows() const;
};
VoxelGridExtent voxelGridExtent(const OrganizedCloud& cloud, double leaf_m);

struct VoxelOptions {
  double leaf_m = 0.05;                  ///< [m] voxel edge (same on every axis), > 0
  unsigned min_points_per_voxel = 1;     ///< voxels with fewer points are dropped, >= 1
};

struct VoxelResult {
  OrganizedCloud cloud;     ///< unorganized (rows = 1): one point per occupied voxel, the centroid
                            ///< of x, y, z and the mean intensity
  std::size_t tiles = 1;    ///< pcl::VoxelGrid runs (> 1 when the whole cloud would overflow)
};

/// pcl::VoxelGrid on the finite points. When PCL's voxel index would overflow, the cloud is split
/// (recursively, along the axis with most voxels) at voxel boundaries of the absolute grid
/// floor(p / leaf), so every voxel lies in one tile and the result equals a single overflow-free
/// run. Throws ConfigError for a bad option and InputError when even a one-voxel-wide tile
/// cannot be indexed (coordinates / leaf beyond the 32-bit range).
VoxelResult voxelDownsample(const OrganizedCloud& cloud, const VoxelOptions& options);

struct OutlierOptions {
  int mean_k = 8;             ///< neighbours per point (k of the k-nearest mean distance), >= 1
  double stddev_mult = 1.0;   ///< threshold = mean + stddev_mult * stddev of the mean distances
};

struct FilterResult {
  OrganizedCloud cloud;       ///< organized input: same rows x cols, removed points NaN;
                              ///< unorganized input: only the kept points
  std::size_t kept = 0;       ///< finite points kept
  std::size_t removed = 0;    ///< finite points removed
};

/// pcl::StatisticalOutlierRemoval (k-d tree search) on the finite points: a point whose mean
/// distance to its mean_k nearest neighbours exceeds mean + stddev_mult * stddev (over all
/// points) is removed. Throws ConfigError for bad options, InputError with fewer than mean_k + 1
/// finite points.
FilterResult removeStatisticalOutliers(const OrganizedCloud& cloud, const OutlierOptions& options);

struct CropOptions {
  Eigen::Vector3d min_m = Eigen::Vector3d::Constant(-1.0);  ///< [m] box corner (inclusive)
  Eigen::Vector3d max_m = Eigen::Vector3d::Constant(1.0);   ///< [m] box corner (inclusive), >= min_m
  bool negative = false;                                    ///< keep the points outside instead
};

/// pcl::CropBox (axis-aligned, cloud frame). Throws ConfigError when min_m > max_m on an axis.
FilterResult cropBox(const OrganizedCloud& cloud, const CropOptions& options);

}  // namespace rangenav
