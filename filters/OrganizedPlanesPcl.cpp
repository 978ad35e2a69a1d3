/// \file OrganizedPlanesPcl.cpp
/// The reference organized plane extraction: pcl::IntegralImageNormalEstimation +
/// pcl::OrganizedMultiPlaneSegmentation, then a least-squares refit per region. filters.planes runs
/// the grid implementation in OrganizedPlanes.cpp; this one stays for the tests and benchmarks
/// that compare the two.
#include "filters/OrganizedPlanes.hpp"

#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/features/integral_image_normal.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/organized_multi_plane_segmentation.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "core/Error.hpp"
#include "core/Geometry.hpp"
#include "filters/CloudFilters.hpp"
#include "io/PclConsole.hpp"

namespace rangenav {

std::vector<ExtractedPlane> extractPlanesOrganizedPcl(const OrganizedCloud& cloud, const OrganizedPlaneOptions& o) {
  validateOrganizedPlaneOptions(o);
  if (!isOrganized(cloud))
    throw InputError("organized planes: the cloud is not organized (" + std::to_string(cloud.rows) + " x " +
                     std::to_string(cloud.cols) + ")");
  silencePclConsole();

  pcl::PointCloud<pcl::PointXYZ>::Ptr pc(
      new pcl::PointCloud<pcl::PointXYZ>(static_cast<std::uint32_t>(cloud.cols), static_cast<std::uint32_t>(cloud.rows)));
  for (std::size_t i = 0; i < cloud.points.size(); ++i)
    (*pc)[i] = pcl::PointXYZ(cloud.points[i].x, cloud.points[i].y, cloud.points[i].z);
  pc->is_dense = false;

  // Normals from integral images (organized neighbourhoods, depth edges respected).
  pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
  pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setNormalEstimationMethod(ne.COVARIANCE_MATRIX);
  ne.setMaxDepthChangeFactor(static_cast<float>(o.max_depth_change_m));
  ne.setNormalSmoothingSize(static_cast<float>(o.normal_smoothing_px));
  ne.setInputCloud(pc);
  ne.compute(*normals);
  if (normals->size() != pc->size()) throw Error("organized planes: normal estimation returned a wrong-sized cloud");

  // Connected regions of similar plane parameters.
  pcl::OrganizedMultiPlaneSegmentation<pcl::PointXYZ, pcl::Normal, pcl::Label> mps;
  mps.setMinInliers(static_cast<unsigned>(o.min_points));
  mps.setAngularThreshold(deg2rad(o.angular_threshold_deg));
  mps.setDistanceThreshold(o.distance_threshold_m);
  mps.setInputNormals(normals);
  mps.setInputCloud(pc);
  std::vector<pcl::ModelCoefficients> coeffs;
  std::vector<pcl::PointIndices> inliers;
  mps.segment(coeffs, inliers);

  // Least-squares refit of each region (same statistics as the RANSAC path).
  std::vector<ExtractedPlane> planes;
  for (const auto& region : inliers) {
    std::vector<std::size_t> idx(region.indices.begin(), region.indices.end());
    std::sort(idx.begin(), idx.end());
    try {
      ExtractedPlane p = refitPlane(cloud, idx);
      if (p.indices.size() >= o.min_points) planes.push_back(std::move(p));
    } catch (const DegenerateError&) {
      // a region of collinear points is no plane
    }
  }
  std::stable_sort(planes.begin(), planes.end(), [](const ExtractedPlane& a, const ExtractedPlane& b) {
    return a.indices.size() != b.indices.size() ? a.indices.size() > b.indices.size() : a.indices.front() < b.indices.front();
  });
  if (static_cast<int>(planes.size()) > o.max_planes) planes.resize(static_cast<std::size_t>(o.max_planes));
  return planes;
}

}  // namespace rangenav
