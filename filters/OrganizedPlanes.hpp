#pragma once
/// \file OrganizedPlanes.hpp
/// Plane extraction that uses the row x column organization of a cloud: normals from
/// pcl::IntegralImageNormalEstimation, regions from pcl::OrganizedMultiPlaneSegmentation, then a
/// total-least-squares refit (filters/PlaneExtraction.hpp's refitPlane) of each region's pixels.
/// Deterministic (no random sampling).
#include <cstddef>

#include "core/Cloud.hpp"
#include "filters/PlaneExtraction.hpp"

namespace rangenav {

struct OrganizedPlaneOptions {
  double distance_threshold_m = 0.01;    ///< [m] neighbouring pixels join when their plane offsets differ less
  double angular_threshold_deg = 3.0;    ///< [deg] ... and their normals differ less than this
  double max_depth_change_m = 0.02;      ///< [m] normal estimation: depth step treated as an edge
  double normal_smoothing_px = 5.0;      ///< [px] normal estimation window
  std::size_t min_points = 1500;         ///< smallest plane reported [points]
  int max_planes = 12;                   ///< keep the largest this many
};

/// Planes, largest first. Throws InputError if the cloud is not organized, ConfigError for bad options.
std::vector<ExtractedPlane> extractPlanesOrganized(const OrganizedCloud& cloud, const OrganizedPlaneOptions& options);

}  // namespace rangenav
