#pragma once
/// \file PlaneExtraction.hpp
/// Plane extraction from a calibrated cloud: seeded RANSAC (PCL sample consensus) on a subsample,
/// a total-least-squares refit on every point within the threshold, repeated on what is left.
/// PCL stays inside the .cpp; the interface is plain rangenav types.
#include <cstdint>
#include <vector>

#include "core/Cloud.hpp"
#include "core/Geometry.hpp"

namespace rangenav {

struct PlaneExtractionOptions {
  double distance_threshold_m = 0.012;  ///< [m] inlier band half-width around a plane
  std::size_t min_points = 1500;        ///< smallest plane reported [points]
  int max_planes = 12;                  ///< stop after this many planes
  int max_iterations = 500;             ///< RANSAC iterations per plane
  int sample_stride = 4;                ///< RANSAC runs on every n-th remaining point; the refit uses all
  int refit_rounds = 3;                 ///< least-squares refit / re-select rounds per plane
  std::uint32_t seed = 1;               ///< RANSAC sample order; same seed, same planes
  bool largest_component = true;        ///< keep only the largest 8-connected pixel region of an organized cloud's inliers
};

struct ExtractedPlane {
  Plane plane;                     ///< least-squares plane, normal pointing away from the sensor
  std::vector<std::size_t> indices;  ///< point indices (row-major pixel indices for organized clouds)
  PlaneFitStats stats;             ///< residuals of the inliers against `plane`
};

/// Extracts planes, largest first. Throws InputError naming `what` if the cloud has too few points.
std::vector<ExtractedPlane> extractPlanes(const OrganizedCloud& cloud, const PlaneExtractionOptions& opt = {});

/// Least-squares plane and residuals of the given points of a cloud (e.g. the same pixels under
/// another camera model). Indices of non-finite points are skipped.
ExtractedPlane refitPlane(const OrganizedCloud& cloud, const std::vector<std::size_t>& indices);

}  // namespace rangenav
