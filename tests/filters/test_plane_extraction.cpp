#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/Error.hpp"
#include "filters/PlaneExtraction.hpp"

using namespace rangenav;

namespace {

// An organized 200 x 300 "image" of three planes: left half on plane A, right half on plane B,
// a block in the middle on plane C; Gaussian noise along z.
OrganizedCloud threePlanes(double sigma, std::uint32_t seed, Plane& a, Plane& b, Plane& c) {
  a.normal = Eigen::Vector3d(0.3, 0.1, -1).normalized();
  a.d = -3.0 * std::fabs(a.normal.z());
  b.normal = Eigen::Vector3d(-0.4, 0.0, -1).normalized();
  b.d = -3.5 * std::fabs(b.normal.z());
  c.normal = Eigen::Vector3d(0.0, 0.5, -1).normalized();
  c.d = -2.0 * std::fabs(c.normal.z());
  OrganizedCloud cloud;
  cloud.rows = 200;
  cloud.cols = 300;
  cloud.points.resize(60000);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  for (int r = 0; r < cloud.rows; ++r)
    for (int q = 0; q < cloud.cols; ++q) {
      const double x = (q - 150) * 0.01, y = (r - 100) * 0.01;
      const bool mid = r > 60 && r < 140 && q > 120 && q < 180;
      const Plane& p = mid ? c : (q < 150 ? a : b);
      // z on the plane: n.x*x + n.y*y + n.z*z = d
      const double z = (p.d - p.normal.x() * x - p.normal.y() * y) / p.normal.z() + noise(rng);
      cloud.points[static_cast<std::size_t>(r) * cloud.cols + q] = CloudPoint{float(x), float(y), float(z), 0.f};
    }
  // a few invalid pixels
  for (std::size_t i = 0; i < cloud.points.size(); i += 97) cloud.points[i].x = std::nanf("");
  return cloud;
}

double normalError(const Plane& truth, const Plane& fit) {
  return rad2deg(std::acos(std::min(1.0, std::fabs(truth.normal.dot(fit.normal)))));
}

}  // namespace

TEST(PlaneExtraction, FindsThreeKnownPlanes) {
  Plane a, b, c;
  const OrganizedCloud cloud = threePlanes(0.001, 1, a, b, c);
  PlaneExtractionOptions opt;
  opt.distance_threshold_m = 0.005;
  opt.min_points = 1000;
  const auto planes = extractPlanes(cloud, opt);
  ASSERT_EQ(planes.size(), 3u);
  // Largest first: A and B have ~26 000 points each, C ~4 700.
  EXPECT_GT(planes[0].indices.size(), 20000u);
  EXPECT_LT(planes[2].indices.size(), 6000u);
  for (const auto& p : planes) {
    const double e = std::min({normalError(a, p.plane), normalError(b, p.plane), normalError(c, p.plane)});
    EXPECT_LT(e, 0.05);
    EXPECT_NEAR(p.stats.rms_m, 0.001 * std::fabs(p.plane.normal.z()), 0.0002);  // noise along z, projected
  }
}

TEST(PlaneExtraction, DeterministicForASeed) {
  Plane a, b, c;
  const OrganizedCloud cloud = threePlanes(0.002, 2, a, b, c);
  PlaneExtractionOptions opt;
  opt.seed = 7;
  const auto p1 = extractPlanes(cloud, opt);
  const auto p2 = extractPlanes(cloud, opt);
  ASSERT_EQ(p1.size(), p2.size());
  for (std::size_t i = 0; i < p1.size(); ++i) {
    EXPECT_EQ(p1[i].indices, p2[i].indices);
    EXPECT_EQ(p1[i].plane.d, p2[i].plane.d);
  }
}

TEST(PlaneExtraction, BadOptionsAndTooFewPoints) {
  Plane a, b, c;
  const OrganizedCloud cloud = threePlanes(0.001, 1, a, b, c);
  PlaneExtractionOptions opt;
  opt.distance_threshold_m = 0;
  EXPECT_THROW(extractPlanes(cloud, opt), ConfigError);
  opt = {};
  opt.sample_stride = 0;
  EXPECT_THROW(extractPlanes(cloud, opt), ConfigError);
  OrganizedCloud tiny;
  tiny.rows = 1;
  tiny.cols = 10;
  tiny.points.assign(10, CloudPoint{0, 0, 1, 0});
  EXPECT_THROW(extractPlanes(tiny, {}), InputError);
}

TEST(PlaneExtraction, RefitMatchesLeastSquares) {
  Plane a, b, c;
  const OrganizedCloud cloud = threePlanes(0.0, 1, a, b, c);
  std::vector<std::size_t> left;
  for (int r = 0; r < 50; ++r)
    for (int q = 0; q < 100; ++q) left.push_back(static_cast<std::size_t>(r) * cloud.cols + q);
  const ExtractedPlane p = refitPlane(cloud, left);
  EXPECT_LT(normalError(a, p.plane), 1e-3);
  EXPECT_LT(p.stats.rms_m, 1e-5);  // float storage only
  EXPECT_LT(p.indices.size(), left.size());  // the NaN pixels were skipped
}
