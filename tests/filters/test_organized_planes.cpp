// filters.planes' organized kernel (extractPlanesOrganized, the grid implementation) against the
// reference through PCL's classes (extractPlanesOrganizedPcl) on seeded simulated
// calibration-room images and synthetic planes with holes: the same planes (count, inlier sets,
// coefficients), deterministic, and the known planes of the synthetic scene recovered.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <random>

#include "camera/ConversionTable.hpp"
#include "camera/ModelConfig.hpp"
#include "core/Error.hpp"
#include "core/Geometry.hpp"
#include "filters/OrganizedPlanes.hpp"
#include "sim/Scene.hpp"
#include "sim/Simulator.hpp"

using namespace rangenav;

namespace {

OrganizedCloud roomCloud(std::uint32_t seed, double noise_m) {
  const ScannerParams p = profile("perceptron5000-paper");
  const ScannerModel m(p);
  SimOptions o;
  o.noise_m = noise_m;
  o.seed = seed;
  return ConversionTable(m).convert(simulate(loadScene("calibration-room"), m, o).image);
}

/// Four planes meeting in a tent, a box on them, Gaussian noise along the ray and random holes.
OrganizedCloud syntheticScene(std::uint32_t seed, double sigma, std::vector<Plane>& truth) {
  truth = {{Eigen::Vector3d(0.3, 0.1, -1).normalized(), 0}, {Eigen::Vector3d(-0.4, 0.05, -1).normalized(), 0},
           {Eigen::Vector3d(0.05, 0.6, -1).normalized(), 0}, {Eigen::Vector3d(0.0, 0.0, -1), 0}};
  truth[0].d = -3.0 * std::fabs(truth[0].normal.z());
  truth[1].d = -3.2 * std::fabs(truth[1].normal.z());
  truth[2].d = -2.4 * std::fabs(truth[2].normal.z());
  truth[3].d = -2.0;
  OrganizedCloud cloud;
  cloud.rows = 240;
  cloud.cols = 320;
  cloud.points.resize(static_cast<std::size_t>(cloud.rows) * cloud.cols);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int r = 0; r < cloud.rows; ++r)
    for (int q = 0; q < cloud.cols; ++q) {
      // A pinhole ray through pixel (q, r); the nearest plane in front along it.
      const Eigen::Vector3d ray = Eigen::Vector3d((q - 160) * 0.003, (r - 120) * 0.003, 1.0).normalized();
      int which = q < 160 ? 0 : 1;
      if (r < 70) which = 2;
      if (r > 130 && r < 190 && q > 120 && q < 210) which = 3;
      const Plane& p = truth[static_cast<std::size_t>(which)];
      const double t = p.d / p.normal.dot(ray) + noise(rng);
      const Eigen::Vector3d x = t * ray;
      cloud.points[static_cast<std::size_t>(r) * cloud.cols + q] = CloudPoint{float(x.x()), float(x.y()), float(x.z()), 0.f};
    }
  for (auto& pt : cloud.points)
    if (u(rng) < 0.01) pt.x = pt.y = pt.z = std::nanf("");
  return cloud;
}

/// Pixels in exactly one of the two sorted sets.
std::size_t symmetricDifference(const std::vector<std::size_t>& a, const std::vector<std::size_t>& b) {
  std::vector<std::size_t> d;
  std::set_symmetric_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(d));
  return d.size();
}

/// The documented tolerance (docs/benchmarks.md): the same number of planes, each plane's
/// inlier set within 0.1 % of its size of the reference's (the measured difference is 0 pixels),
/// normals within 0.01 deg and offsets within 0.1 mm. Returns the pixels that differ.
std::size_t expectSamePlanes(const std::vector<ExtractedPlane>& fast, const std::vector<ExtractedPlane>& ref) {
  EXPECT_EQ(fast.size(), ref.size());
  std::size_t differ = 0;
  for (std::size_t k = 0; k < std::min(fast.size(), ref.size()); ++k) {
    SCOPED_TRACE("plane " + std::to_string(k) + " of " + std::to_string(ref[k].indices.size()) + " pixels");
    const std::size_t diff = symmetricDifference(fast[k].indices, ref[k].indices);
    differ += diff;
    EXPECT_LE(static_cast<double>(diff), 0.001 * static_cast<double>(ref[k].indices.size()));
    EXPECT_LT(rad2deg(angleBetweenNormals(fast[k].plane.normal, ref[k].plane.normal)), 0.01);
    EXPECT_NEAR(fast[k].plane.d, ref[k].plane.d, 1e-4);
    EXPECT_NEAR(fast[k].stats.rms_m, ref[k].stats.rms_m, 1e-4);
  }
  return differ;
}

}  // namespace

TEST(OrganizedPlanes, CalibrationRoomGivesPclsPlanes) {
  OrganizedPlaneOptions o;
  for (std::uint32_t seed : {1u, 5u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const OrganizedCloud cloud = roomCloud(seed, 0.002);
    const auto ref = extractPlanesOrganizedPcl(cloud, o);
    const auto fast = extractPlanesOrganized(cloud, o);
    ASSERT_GE(ref.size(), 4u);
    EXPECT_EQ(expectSamePlanes(fast, ref), 0u);
  }
}

TEST(OrganizedPlanes, SyntheticPlanesWithHolesGivePclsPlanesAndTheTruth) {
  for (std::uint32_t seed : {2u, 3u, 4u}) {
    for (double sigma : {0.0005, 0.002}) {
      SCOPED_TRACE("seed " + std::to_string(seed) + ", sigma " + std::to_string(sigma));
      std::vector<Plane> truth;
      const OrganizedCloud cloud = syntheticScene(seed, sigma, truth);
      OrganizedPlaneOptions o;
      o.min_points = 500;
      const auto ref = extractPlanesOrganizedPcl(cloud, o);
      const auto fast = extractPlanesOrganized(cloud, o);
      EXPECT_EQ(expectSamePlanes(fast, ref), 0u);
      // Every surface of the scene is found with its normal (at 2 mm the 3 deg normal test
      // breaks the far planes into pieces smaller than min_points).
      if (sigma > 0.001) continue;
      for (const Plane& t : truth) {
        double best = 180;
        for (const auto& p : fast) best = std::min(best, rad2deg(segcompAngle(p.plane.normal, t.normal)));
        EXPECT_LT(best, 0.5);
      }
    }
  }
}

TEST(OrganizedPlanes, EveryKernelGivesTheSamePlanes) {
  const OrganizedCloud cloud = roomCloud(3, 0.002);
  OrganizedPlaneOptions o;
  o.kernel = FilterKernel::Scalar;
  const auto scalar = extractPlanesOrganized(cloud, o);
  ASSERT_GE(scalar.size(), 4u);
  for (FilterKernel k : {FilterKernel::Sse2, FilterKernel::Avx2, FilterKernel::Auto}) {
    if (!filterKernelSupported(k)) continue;
    SCOPED_TRACE(toString(k));
    o.kernel = k;
    const auto other = extractPlanesOrganized(cloud, o);
    ASSERT_EQ(other.size(), scalar.size());
    for (std::size_t i = 0; i < scalar.size(); ++i) {
      EXPECT_EQ(other[i].indices, scalar[i].indices);
      EXPECT_EQ(other[i].plane.normal, scalar[i].plane.normal);
    }
  }
}

TEST(OrganizedPlanes, OptionsChangeTheResultAsPclsDo) {
  // Other windows, thresholds and depth-edge factors: still PCL's planes.
  const OrganizedCloud cloud = roomCloud(7, 0.002);
  OrganizedPlaneOptions o;
  o.normal_smoothing_px = 9;
  o.angular_threshold_deg = 2;
  o.distance_threshold_m = 0.02;
  o.max_depth_change_m = 0.01;
  o.min_points = 800;
  EXPECT_EQ(expectSamePlanes(extractPlanesOrganized(cloud, o), extractPlanesOrganizedPcl(cloud, o)), 0u);
  o.max_planes = 2;
  const auto two = extractPlanesOrganized(cloud, o);
  ASSERT_EQ(two.size(), 2u);
  EXPECT_GE(two[0].indices.size(), two[1].indices.size());
}

TEST(OrganizedPlanes, DeterministicAndReusesScratch) {
  const OrganizedCloud a = roomCloud(1, 0.002);
  std::vector<Plane> truth;
  const OrganizedCloud b = syntheticScene(2, 0.001, truth);
  const auto first = extractPlanesOrganized(a, {});
  (void)extractPlanesOrganized(b, {});  // a different size in between
  const auto again = extractPlanesOrganized(a, {});
  ASSERT_EQ(first.size(), again.size());
  for (std::size_t k = 0; k < first.size(); ++k) {
    EXPECT_EQ(first[k].indices, again[k].indices);
    EXPECT_EQ(first[k].plane.normal, again[k].plane.normal);
    EXPECT_EQ(first[k].plane.d, again[k].plane.d);
  }
}

TEST(OrganizedPlanes, BadOptionsAndUnorganizedCloudsAreRejected) {
  const OrganizedCloud cloud = roomCloud(1, 0.002);
  auto bad = [&](auto change) {
    OrganizedPlaneOptions o;
    change(o);
    EXPECT_THROW(extractPlanesOrganized(cloud, o), ConfigError);
  };
  bad([](OrganizedPlaneOptions& o) { o.distance_threshold_m = 0; });
  bad([](OrganizedPlaneOptions& o) { o.angular_threshold_deg = 90; });
  bad([](OrganizedPlaneOptions& o) { o.max_depth_change_m = -1; });
  bad([](OrganizedPlaneOptions& o) { o.normal_smoothing_px = 0.5; });
  bad([](OrganizedPlaneOptions& o) { o.min_points = 2; });
  bad([](OrganizedPlaneOptions& o) { o.max_planes = 0; });
  OrganizedCloud flat = cloud;
  flat.rows = 1;
  flat.cols = static_cast<int>(flat.points.size());
  EXPECT_THROW(extractPlanesOrganized(flat, {}), InputError);
  // Smaller than two smoothing windows: no normals, no planes (and no crash).
  OrganizedCloud tiny;
  tiny.rows = 8;
  tiny.cols = 8;
  tiny.points.assign(64, CloudPoint{0.1f, 0.2f, 2.0f, 0.f});
  EXPECT_TRUE(extractPlanesOrganized(tiny, {}).empty());
}
