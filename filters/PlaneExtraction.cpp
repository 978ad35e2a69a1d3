#include "filters/PlaneExtraction.hpp"

#include <pcl/ModelCoefficients.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "core/Error.hpp"

namespace rangenav {

namespace {

Eigen::Vector3d pointOf(const OrganizedCloud& c, std::size_t i) {
  const CloudPoint& p = c.points[i];
  return Eigen::Vector3d(p.x, p.y, p.z);
}

/// Largest 8-connected region of `mask` on an organized grid; returns its pixel indices.
std::vector<std::size_t> largestComponent(const std::vector<std::size_t>& idx, int rows, int cols) {
  std::vector<std::uint8_t> in(static_cast<std::size_t>(rows) * cols, 0);
  for (auto i : idx) in[i] = 1;
  std::vector<int> comp(in.size(), -1);
  std::vector<std::size_t> best, current, stack;
  int label = 0;
  for (auto seed : idx) {
    if (comp[seed] >= 0) continue;
    current.clear();
    stack.assign(1, seed);
    comp[seed] = label;
    while (!stack.empty()) {
      const std::size_t i = stack.back();
      stack.pop_back();
      current.push_back(i);
      const int r = static_cast<int>(i / cols), c = static_cast<int>(i % cols);
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc) {
          const int rr = r + dr, cc = c + dc;
          if (rr < 0 || cc < 0 || rr >= rows || cc >= cols) continue;
          const std::size_t j = static_cast<std::size_t>(rr) * cols + cc;
          if (in[j] && comp[j] < 0) {
            comp[j] = label;
            stack.push_back(j);
          }
        }
    }
    ++label;
    if (current.size() > best.size()) best.swap(current);
  }
  std::sort(best.begin(), best.end());
  return best;
}

}  // namespace

ExtractedPlane refitPlane(const OrganizedCloud& cloud, const std::vector<std::size_t>& indices) {
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(indices.size());
  ExtractedPlane out;
  for (auto i : indices) {
    if (i >= cloud.points.size()) throw InputError("plane refit: point index out of range");
    if (!std::isfinite(cloud.points[i].x)) continue;
    pts.push_back(pointOf(cloud, i));
    out.indices.push_back(i);
  }
  out.plane = fitPlaneLeastSquares(pts);
  out.stats = planeResiduals(out.plane, pts);
  return out;
}

std::vector<ExtractedPlane> extractPlanes(const OrganizedCloud& cloud, const PlaneExtractionOptions& opt) {
  if (!(opt.distance_threshold_m > 0)) throw ConfigError("plane extraction: distance_threshold_m must be > 0");
  if (opt.sample_stride < 1) throw ConfigError("plane extraction: sample_stride must be >= 1");
  if (opt.min_points < 3) throw ConfigError("plane extraction: min_points must be >= 3");
  const bool organized = cloud.rows > 1 && cloud.cols > 1 &&
                         cloud.points.size() == static_cast<std::size_t>(cloud.rows) * cloud.cols;

  std::vector<std::size_t> remaining;
  for (std::size_t i = 0; i < cloud.points.size(); ++i)
    if (std::isfinite(cloud.points[i].x) && std::isfinite(cloud.points[i].y) && std::isfinite(cloud.points[i].z))
      remaining.push_back(i);
  if (remaining.size() < opt.min_points)
    throw InputError("plane extraction: cloud has " + std::to_string(remaining.size()) +
                     " valid points, fewer than min_points = " + std::to_string(opt.min_points));

  // Dense copy for PCL; the seeded shuffle of sample order makes the result a function of `seed`.
  pcl::PointCloud<pcl::PointXYZ>::Ptr pcl_cloud(new pcl::PointCloud<pcl::PointXYZ>);
  pcl_cloud->resize(cloud.points.size());
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    const CloudPoint& p = cloud.points[i];
    (*pcl_cloud)[i] = pcl::PointXYZ(p.x, p.y, p.z);
  }
  std::mt19937 rng(opt.seed);

  pcl::SACSegmentation<pcl::PointXYZ> seg;
  seg.setOptimizeCoefficients(false);
  seg.setModelType(pcl::SACMODEL_PLANE);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(opt.distance_threshold_m);
  seg.setMaxIterations(opt.max_iterations);
  seg.setInputCloud(pcl_cloud);

  std::vector<ExtractedPlane> planes;
  std::vector<std::uint8_t> taken(cloud.points.size(), 0);
  while (static_cast<int>(planes.size()) < opt.max_planes && remaining.size() >= opt.min_points) {
    pcl::IndicesPtr sample(new pcl::Indices);
    for (std::size_t k = 0; k < remaining.size(); k += static_cast<std::size_t>(opt.sample_stride))
      sample->push_back(static_cast<int>(remaining[k]));
    std::shuffle(sample->begin(), sample->end(), rng);
    if (sample->size() < 3) break;
    seg.setIndices(sample);
    pcl::PointIndices inl;
    pcl::ModelCoefficients coeff;
    seg.segment(inl, coeff);
    if (coeff.values.size() != 4 || inl.indices.size() < 3) break;  // RANSAC found no model

    Plane pl;
    pl.normal = Eigen::Vector3d(coeff.values[0], coeff.values[1], coeff.values[2]);
    const double nn = pl.normal.norm();
    if (!(nn > 0)) break;
    pl.normal /= nn;
    pl.d = -coeff.values[3] / nn;

    // Refit on every remaining point within the band, a few rounds.
    std::vector<std::size_t> members;
    ExtractedPlane ep;
    bool ok = false;
    for (int round = 0; round < std::max(1, opt.refit_rounds); ++round) {
      members.clear();
      for (auto i : remaining)
        if (std::fabs(pl.distance(pointOf(cloud, i))) <= opt.distance_threshold_m) members.push_back(i);
      if (organized && opt.largest_component) members = largestComponent(members, cloud.rows, cloud.cols);
      if (members.size() < opt.min_points) break;
      try {
        ep = refitPlane(cloud, members);
      } catch (const DegenerateError&) {
        break;
      }
      pl = ep.plane;
      ok = true;
    }
    if (!ok) break;  // the best plane left is smaller than min_points
    for (auto i : ep.indices) taken[i] = 1;
    std::vector<std::size_t> rest;
    rest.reserve(remaining.size());
    for (auto i : remaining)
      if (!taken[i]) rest.push_back(i);
    remaining.swap(rest);
    planes.push_back(std::move(ep));
  }
  std::stable_sort(planes.begin(), planes.end(),
                   [](const ExtractedPlane& a, const ExtractedPlane& b) { return a.indices.size() > b.indices.size(); });
  return planes;
}

}  // namespace rangenav
