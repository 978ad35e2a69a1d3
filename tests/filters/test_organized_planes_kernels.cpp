// extractPlanesOrganized's AVX2 passes (integral rows, window sums, solver with flip and offset,
// margin tests, depth-change map, join map) against its scalar passes, pixel by pixel, on seeded
// odd-sized scenes with depth steps, holes, invalid borders and non-finite points; the join map
// against the region test computed here from the normals; the planes against PCL's reference.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <limits>
#include <random>

#include "core/Geometry.hpp"
#include "filters/OrganizedPlanes.hpp"

using namespace rangenav;

namespace {

/// A floor, a back wall and a box standing on the floor (depth steps at its sides) seen by a
/// pinhole camera, Gaussian noise along the ray, blobs of holes, the first two rows and the last
/// three columns invalid; with_inf also puts +-inf into a few points.
OrganizedCloud scene(std::uint32_t seed, int rows, int cols, bool with_inf) {
  OrganizedCloud cloud;
  cloud.rows = rows;
  cloud.cols = cols;
  cloud.points.resize(static_cast<std::size_t>(rows) * cols);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.001);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const double f = 0.6 * cols;  // focal length [px]
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const Eigen::Vector3d ray = Eigen::Vector3d((c - 0.5 * cols) / f, (r - 0.45 * rows) / f, 1.0).normalized();
      // Floor y = 0.8 (below), wall z = 4, box front z = 2.5 for |x| < 0.5, y > 0.2.
      double t = 4.0 / ray.z();
      if (ray.y() > 0) t = std::min(t, 0.8 / ray.y());
      const double tb = 2.5 / ray.z();
      const Eigen::Vector3d pb = tb * ray;
      if (std::fabs(pb.x()) < 0.5 && pb.y() > 0.2 && pb.y() < 0.8) t = std::min(t, tb);
      const Eigen::Vector3d p = (t + noise(rng)) * ray;
      cloud.points[static_cast<std::size_t>(r) * cols + c] = CloudPoint{float(p.x()), float(p.y()), float(p.z()), 0.f};
    }
  // Blobs of holes (radius 0-2 px) at about 1 % of the pixels.
  const std::size_t blobs = cloud.points.size() / 300;
  for (std::size_t b = 0; b < blobs; ++b) {
    const int r0 = static_cast<int>(u(rng) * rows), c0 = static_cast<int>(u(rng) * cols), rad = static_cast<int>(u(rng) * 3);
    for (int r = std::max(0, r0 - rad); r <= std::min(rows - 1, r0 + rad); ++r)
      for (int c = std::max(0, c0 - rad); c <= std::min(cols - 1, c0 + rad); ++c) {
        CloudPoint& q = cloud.points[static_cast<std::size_t>(r) * cols + c];
        q.x = q.y = q.z = nan;
      }
  }
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      if (r < 2 || c >= cols - 3) {
        CloudPoint& q = cloud.points[static_cast<std::size_t>(r) * cols + c];
        q.x = q.y = q.z = nan;
      }
  if (with_inf)
    for (auto& q : cloud.points) {
      const double v = u(rng);
      if (v < 0.002) q.z = std::numeric_limits<float>::infinity();
      else if (v < 0.004) q.x = -std::numeric_limits<float>::infinity();
    }
  return cloud;
}

bool sameBits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// The region test of pixel i with its earlier neighbour j from the normals (pcl's
/// PlaneCoefficientComparator: |d_i - d_j| < t z_i^2 and n_i . n_j > cos(angle), in float).
bool joinsHere(const detail::OrganizedPlanesTrace& t, const OrganizedCloud& cloud, const OrganizedPlaneOptions& o,
               std::size_t i, std::size_t j) {
  const float z = cloud.points[i].z;
  const float dot = t.nx[i] * t.nx[j] + (t.ny[i] * t.ny[j] + t.nz[i] * t.nz[j]);
  return std::fabs(t.d[i] - t.d[j]) < static_cast<float>(o.distance_threshold_m) * (z * z) &&
         dot > std::cos(static_cast<float>(deg2rad(o.angular_threshold_deg)));
}

void expectJoinMapMatchesNormals(const detail::OrganizedPlanesTrace& t, const OrganizedCloud& cloud,
                                 const OrganizedPlaneOptions& o) {
  const int W = cloud.cols, H = cloud.rows;
  std::size_t wrong = 0, joined = 0;
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * W + c;
      const int want = (c > 0 && joinsHere(t, cloud, o, i, i - 1) ? 1 : 0) | (r > 0 && joinsHere(t, cloud, o, i, i - W) ? 2 : 0);
      wrong += want != t.join[i];
      joined += want != 0;
    }
  EXPECT_EQ(wrong, 0u);
  EXPECT_GT(joined, cloud.points.size() / 4);  // the scene is mostly planes (less the borders)
}

}  // namespace

TEST(OrganizedPlanesKernels, Avx2PassesMatchTheScalarPassesPixelByPixel) {
  if (!filterKernelSupported(FilterKernel::Avx2)) GTEST_SKIP() << "no AVX2 on this CPU";
  struct Case {
    int rows, cols;
    std::uint32_t seed;
    double smoothing;
    bool inf;
  };
  for (const Case& k : {Case{61, 83, 1, 5.0, false}, Case{97, 131, 2, 5.0, true}, Case{64, 64, 3, 9.0, false},
                        Case{120, 161, 4, 3.0, true}, Case{33, 250, 5, 7.5, false}}) {
    SCOPED_TRACE(std::to_string(k.rows) + " x " + std::to_string(k.cols) + ", seed " + std::to_string(k.seed) +
                 ", smoothing " + std::to_string(k.smoothing));
    const OrganizedCloud cloud = scene(k.seed, k.rows, k.cols, k.inf);
    OrganizedPlaneOptions o;
    o.normal_smoothing_px = k.smoothing;
    o.min_points = 200;
    o.kernel = FilterKernel::Scalar;
    const auto s = detail::traceOrganizedPlanes(cloud, o);
    o.kernel = FilterKernel::Avx2;
    const auto v = detail::traceOrganizedPlanes(cloud, o);
    ASSERT_EQ(s.kernel, FilterKernel::Scalar);
    ASSERT_EQ(v.kernel, FilterKernel::Avx2);
    const std::size_t n = cloud.points.size();
    ASSERT_EQ(v.distance.size(), n);
    // Depth-change and distance maps, window covariances: the same float operations, the same bits.
    std::size_t dist_diff = 0, cov_diff = 0, normals = 0, both_ours = 0;
    for (std::size_t i = 0; i < n; ++i) {
      dist_diff += !sameBits(s.distance[i], v.distance[i]);
      for (int j = 0; j < 6; ++j) cov_diff += !sameBits(s.cov[i][j], v.cov[i][j]);
    }
    EXPECT_EQ(dist_diff, 0u);
    EXPECT_EQ(cov_diff, 0u);
    // Normals and offsets: on the same pixels; the same bits where both are pcl::eigen33's, within
    // the solvers' rounding where both are ours, within PCL's float error otherwise.
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_EQ(std::isfinite(s.d[i]), std::isfinite(v.d[i])) << "pixel " << i;
      if (!std::isfinite(s.d[i])) continue;
      ++normals;
      const double tol = s.exact[i] && v.exact[i] ? 0.0 : !s.exact[i] && !v.exact[i] ? 1e-6 : 1e-3;
      if (!s.exact[i] && !v.exact[i]) ++both_ours;
      EXPECT_LE(std::fabs(s.nx[i] - v.nx[i]), tol) << "pixel " << i;
      EXPECT_LE(std::fabs(s.ny[i] - v.ny[i]), tol) << "pixel " << i;
      EXPECT_LE(std::fabs(s.nz[i] - v.nz[i]), tol) << "pixel " << i;
      EXPECT_LE(std::fabs(s.d[i] - v.d[i]), tol * 10) << "pixel " << i;  // |p| < 10 m
    }
    EXPECT_GT(normals, n / 4);
    EXPECT_GT(both_ours, normals / 2);
    // The join maps: the region test on each kernel's own normals, and the same map.
    expectJoinMapMatchesNormals(s, cloud, o);
    expectJoinMapMatchesNormals(v, cloud, o);
    std::size_t join_diff = 0;
    for (std::size_t i = 0; i < n; ++i) join_diff += s.join[i] != v.join[i];
    EXPECT_EQ(join_diff, 0u);
    // The planes: identical between the kernels; PCL's (same count, the same inliers).
    o.kernel = FilterKernel::Scalar;
    const auto ps = extractPlanesOrganized(cloud, o);
    o.kernel = FilterKernel::Avx2;
    const auto pv = extractPlanesOrganized(cloud, o);
    ASSERT_GE(ps.size(), 2u);
    ASSERT_EQ(pv.size(), ps.size());
    for (std::size_t p = 0; p < ps.size(); ++p) {
      EXPECT_EQ(pv[p].indices, ps[p].indices);
      EXPECT_EQ(pv[p].plane.normal, ps[p].plane.normal);
      EXPECT_EQ(pv[p].plane.d, ps[p].plane.d);
    }
    if (k.inf) continue;  // PCL's classes are the reference on NaN holes only
    const auto ref = extractPlanesOrganizedPcl(cloud, o);
    ASSERT_EQ(pv.size(), ref.size());
    for (std::size_t p = 0; p < ref.size(); ++p) {
      std::vector<std::size_t> diff;
      std::set_symmetric_difference(pv[p].indices.begin(), pv[p].indices.end(), ref[p].indices.begin(), ref[p].indices.end(),
                                    std::back_inserter(diff));
      EXPECT_EQ(diff.size(), 0u) << "plane " << p;
      EXPECT_LT(rad2deg(angleBetweenNormals(pv[p].plane.normal, ref[p].plane.normal)), 0.01);
      EXPECT_NEAR(pv[p].plane.d, ref[p].plane.d, 1e-4);
    }
  }
}
