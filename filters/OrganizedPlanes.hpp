#pragma once
/// \file OrganizedPlanes.hpp
/// Plane extraction that uses the row x column organization of a cloud, the method of
/// pcl::IntegralImageNormalEstimation (covariance of a window around each pixel, shrunk near depth
/// edges) and pcl::OrganizedMultiPlaneSegmentation (4-connected regions of pixels whose normals
/// and plane offsets agree, kept when larger than min_points and flat), then a total-least-squares
/// refit (filters/PlaneExtraction.hpp's refitPlane) of each region's pixels. Deterministic (no
/// random sampling).
///
/// extractPlanesOrganized runs it on the pixel grid in one pass (rolling integral rows, a
/// trigonometry-free smallest-eigenvector solve per pixel, union-find regions); the window sums,
/// covariances, depth-edge map and region tests are PCL's arithmetic, operation for operation.
/// Only the per-pixel eigenvector comes from another (more accurate) solver, so a normal may differ
/// from PCL's in its last float bits; ill-conditioned windows use pcl::eigen33 itself. The regions
/// therefore equal PCL's except where a neighbour test lies within that rounding of its threshold
/// (docs/benchmarks.md gives the measured agreement). extractPlanesOrganizedPcl runs PCL's classes,
/// the reference that tests and benchmarks compare with.
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/Cloud.hpp"
#include "filters/PlaneExtraction.hpp"
#include "filters/RangeFilters.hpp"

namespace rangenav {

struct OrganizedPlaneOptions {
  double distance_threshold_m = 0.01;    ///< [m] neighbouring pixels join when their plane offsets differ less
  double angular_threshold_deg = 3.0;    ///< [deg] ... and their normals differ less than this
  double max_depth_change_m = 0.02;      ///< [m] normal estimation: depth step treated as an edge
  double normal_smoothing_px = 5.0;      ///< [px] normal estimation window
  std::size_t min_points = 1500;         ///< smallest plane reported [points]
  int max_planes = 12;                   ///< keep the largest this many
  /// Kernel of extractPlanesOrganized: Avx2 (depth-change map, integral rows, window sums,
  /// eigenvector solve of eight windows at once, flip and offsets, margin tests, region tests and
  /// the region fits' sums in AVX2 lanes, the scalar code's float operations per pixel) or Scalar (Sse2 runs the scalar
  /// code); Auto = Avx2 where the CPU has it. The planes are the same for every kernel.
  FilterKernel kernel = FilterKernel::Auto;
};

/// Planes, largest first (ties: lowest first pixel first). Throws InputError if the cloud is not
/// organized, ConfigError for bad options. Scratch memory (about 30 bytes per pixel) is kept per
/// thread for the next call.
std::vector<ExtractedPlane> extractPlanesOrganized(const OrganizedCloud& cloud, const OrganizedPlaneOptions& options);

/// The same through pcl::IntegralImageNormalEstimation and pcl::OrganizedMultiPlaneSegmentation
/// (the reference; about 4x slower).
std::vector<ExtractedPlane> extractPlanesOrganizedPcl(const OrganizedCloud& cloud, const OrganizedPlaneOptions& options);

/// Throws ConfigError naming the first bad option.
void validateOrganizedPlaneOptions(const OrganizedPlaneOptions& options);

namespace detail {

/// extractPlanesOrganized's per-pixel intermediate results (steps 1-4), for the tests that
/// compare its kernels with each other and with an independent computation.
struct OrganizedPlanesTrace {
  FilterKernel kernel = FilterKernel::Scalar;  ///< the kernel that ran (Avx2 or Scalar)
  std::vector<float> distance;                 ///< chamfer distance to the nearest depth edge [px]
  std::vector<std::array<float, 6>> cov;       ///< window covariance {a00 a01 a02 a11 a12 a22} [m^2], NaN where no normal
  std::vector<float> nx, ny, nz, d;            ///< normal and plane offset [m], NaN where none
  std::vector<std::uint8_t> exact;             ///< 1 where the normal is pcl::eigen33's
  std::vector<std::uint8_t> join;              ///< bit 0: joins the left neighbour, bit 1: the upper one
};

OrganizedPlanesTrace traceOrganizedPlanes(const OrganizedCloud& cloud, const OrganizedPlaneOptions& options);

}  // namespace detail

}  // namespace rangenav
