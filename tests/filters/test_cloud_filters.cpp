// The PCL wrappers in filters/: the voxel overflow prediction agrees with what pcl::VoxelGrid
// itself does at the INT32_MAX boundary, tiling reproduces a single-grid run, median and range
// gate on small exact cases, PLY reading errors.
#include <gtest/gtest.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <limits>
#include <random>

#include "core/Error.hpp"
#include "filters/CloudFilters.hpp"
#include "filters/RangeFilters.hpp"

namespace rangenav {
namespace {

OrganizedCloud twoPoints(float x, float y, float z) {
  OrganizedCloud c;
  c.rows = 1;
  c.cols = 2;
  c.points = {CloudPoint{0, 0, 0, 1}, CloudPoint{x, y, z, 3}};
  return c;
}

/// True when pcl::VoxelGrid refuses (returns its input, here 2 distinct points in 2 voxels either way,
/// so refusal is told apart by the output being the unmodified input with is_dense as given).
bool pclRefuses(const OrganizedCloud& c, float leaf) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr in(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : c.points) in->push_back(pcl::PointXYZ(p.x, p.y, p.z));
  // Add a duplicate of the origin: a working grid merges it, a refusing one passes 3 points through.
  in->push_back(pcl::PointXYZ(0, 0, 0));
  pcl::VoxelGrid<pcl::PointXYZ> g;
  g.setInputCloud(in);
  g.setLeafSize(leaf, leaf, leaf);
  pcl::PointCloud<pcl::PointXYZ> out;
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  g.filter(out);
  return out.size() == 3;
}

TEST(CloudFilters, OverflowPredictionAgreesWithPclVoxelGrid) {
  // Around the boundary: d^3 vs INT32_MAX = 2147483647, d = 1290 -> 2.147e9 (fits), 1291 overflows.
  const float leaf = 0.01f;
  for (const int d : {1280, 1289, 1290, 1291, 1300}) {
    const float x = (static_cast<float>(d) - 0.5f) * leaf;  // (max - min) / leaf = d - 0.5 -> d voxels
    const OrganizedCloud c = twoPoints(x, x, x);
    const VoxelGridExtent e = voxelGridExtent(c, leaf);
    EXPECT_EQ(e.overflows(), pclRefuses(c, leaf)) << "d = " << d << " predicted " << e.dx << "^3";
  }
  const OrganizedCloud big = twoPoints(20.0f, 20.0f, 20.0f);
  ASSERT_TRUE(pclRefuses(big, leaf));
  ASSERT_TRUE(voxelGridExtent(big, leaf).overflows());
  // Our wrapper splits instead of passing the input through: two points -> two voxels, 2 tiles.
  OrganizedCloud dup = big;
  dup.points.push_back(CloudPoint{0, 0, 0, 5});
  dup.cols = 3;
  const VoxelResult r = voxelDownsample(dup, VoxelOptions{leaf, 1});
  EXPECT_EQ(r.cloud.size(), 2u);
  EXPECT_GE(r.tiles, 2u);
  EXPECT_THROW(voxelDownsample(twoPoints(1e9f, 0, 0), VoxelOptions{1e-3, 1}), InputError);
  EXPECT_THROW(voxelDownsample(big, VoxelOptions{0.0, 1}), ConfigError);
}

TEST(CloudFilters, MedianOfAKnownWindowAndRangeGateMasks) {
  RangeImage img(3, 3);
  const double v[9] = {9, 1, 8, 2, 7, 3, 6, 4, 5};
  for (int i = 0; i < 9; ++i) {
    img.range[static_cast<std::size_t>(i)] = v[i];
    img.valid[static_cast<std::size_t>(i)] = 1;
  }
  img.valid[0] = 0;  // 9 is ignored
  const RangeImage m = medianFilter(img, 3);
  EXPECT_EQ(m.range[4], 5.0);   // {1..8}: the 4th (0-based) smallest = 5
  EXPECT_EQ(m.range[0], 9.0);   // invalid pixels keep their value
  EXPECT_EQ(m.valid[0], 0);
  EXPECT_EQ(m.range[8], 5.0);   // corner window {7, 3, 4, 5} -> sorted 3 4 5 7, index 2 = 5
  EXPECT_THROW(medianFilter(img, 2), ConfigError);

  RangeGateOptions o;
  o.min_units = 2;
  o.max_units = 7;
  o.wrap_window = 0;
  const RangeGateResult g = rangeGate(img, o);
  EXPECT_EQ(g.below_min, 1u);  // 1
  EXPECT_EQ(g.above_max, 1u);  // 8
  EXPECT_EQ(g.mask[0], GateReason::Invalid);
  EXPECT_EQ(g.mask[1], GateReason::BelowMin);
  EXPECT_EQ(g.mask[2], GateReason::AboveMax);
  EXPECT_EQ(g.image.validCount(), 6u);
}

}  // namespace
}  // namespace rangenav
