// Our voxel grid against OctoMap (an independent implementation of the same fusion rule) on the
// same synthetic scans, at the same resolution, on the same (aligned) grid.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <iostream>

#include "mapping/VoxelGrid.hpp"
#include "tests/mapping/SyntheticRoom.hpp"

using namespace rangenav;

namespace {

struct Agreement {
  std::size_t known = 0;      ///< voxels known to either map
  std::size_t agree = 0;      ///< same state in both
  std::size_t occ_ours_free_theirs = 0;
  std::size_t free_ours_occ_theirs = 0;
  std::size_t known_only_ours = 0;
  std::size_t known_only_theirs = 0;
  std::size_t occupied_theirs = 0;
  double fraction() const { return known ? double(agree) / double(known) : 0.0; }
};

Agreement compare(const VoxelGrid& g, const octomap::OcTree& tree) {
  Agreement a;
  const double res = g.resolution();
  // OctoMap key of grid voxel (i, j, k): floor(coordinate / res) + 2^15 on each axis.
  Eigen::Vector3i offset;
  for (int ax = 0; ax < 3; ++ax) offset[ax] = static_cast<int>(std::lround(g.origin()[ax] / res)) + 32768;
  for (int k = 0; k < g.dims().z(); ++k)
    for (int j = 0; j < g.dims().y(); ++j)
      for (int i = 0; i < g.dims().x(); ++i) {
        const VoxelState ours = g.state(Eigen::Vector3i(i, j, k));
        const octomap::OcTreeKey key(static_cast<octomap::key_type>(i + offset.x()),
                                     static_cast<octomap::key_type>(j + offset.y()),
                                     static_cast<octomap::key_type>(k + offset.z()));
        const octomap::OcTreeNode* n = tree.search(key);
        const VoxelState theirs = !n ? VoxelState::Unknown
                                     : (tree.isNodeOccupied(n) ? VoxelState::Occupied : VoxelState::Empty);
        if (theirs == VoxelState::Occupied) ++a.occupied_theirs;
        if (ours == VoxelState::Unknown && theirs == VoxelState::Unknown) continue;
        ++a.known;
        if (ours == theirs) ++a.agree;
        else if (theirs == VoxelState::Unknown) ++a.known_only_ours;
        else if (ours == VoxelState::Unknown) ++a.known_only_theirs;
        else if (ours == VoxelState::Occupied) ++a.occ_ours_free_theirs;
        else ++a.free_ours_occ_theirs;
      }
  return a;
}

octomap::Pointcloud toOctomap(const OrganizedCloud& c) {
  octomap::Pointcloud pc;
  pc.reserve(c.size());
  for (const CloudPoint& p : c.points) pc.push_back(p.x, p.y, p.z);
  return pc;
}

void report(const char* what, double res, const Agreement& a) {
  std::cout << "[octomap-compare] " << what << " res " << res << " m: agreement " << a.agree << "/" << a.known
            << " = " << 100.0 * a.fraction() << " %  (only ours known " << a.known_only_ours << ", only octomap "
            << a.known_only_theirs << ", occ/free " << a.occ_ours_free_theirs << ", free/occ "
            << a.free_ours_occ_theirs << ", octomap occupied " << a.occupied_theirs << ")\n";
}

VoxelGridConfig roomGrid(double res) {
  VoxelGridConfig c;
  c.origin_m = Eigen::Vector3d(-3.5, -3.0, -0.5);  // multiples of 5 cm and 10 cm: OctoMap's grid
  c.size_m = Eigen::Vector3d(8.0, 6.5, 3.5);
  c.resolution_m = res;
  return c;
}

class OctomapCompare : public ::testing::TestWithParam<double> {};

}  // namespace

TEST_P(OctomapCompare, OneScanAgrees) {
  const double res = GetParam();
  const test::Room room;
  const Eigen::Vector3d o(0.125, 0.25, 1.0);  // exact in float, as OctoMap holds it
  const OrganizedCloud scan = test::scanRoom(room, o, 240, 320);

  VoxelGrid g(roomGrid(res));
  g.insertScan(scan, o);
  octomap::OcTree tree(res);
  tree.insertPointCloud(toOctomap(scan), octomap::point3d(float(o.x()), float(o.y()), float(o.z())));

  const Agreement a = compare(g, tree);
  report("one scan", res, a);
  RecordProperty("agreement_ppm", static_cast<int>(1e6 * a.fraction()));
  EXPECT_GT(a.known, 30000u);
  EXPECT_GT(a.occupied_theirs, 4000u);
  EXPECT_GE(a.fraction(), 0.99);
}

TEST_P(OctomapCompare, FusedScansAgree) {
  const double res = GetParam();
  const test::Room room;
  const Eigen::Vector3d o1(0.125, 0.25, 1.0), o2(-1.5, 1.75, 0.75);
  const OrganizedCloud s1 = test::scanRoom(room, o1, 120, 160), s2 = test::scanRoom(room, o2, 120, 160, -0.6),
                       s3 = test::scanRoom(room, o1, 120, 160, 0.3);
  VoxelGrid g(roomGrid(res));
  octomap::OcTree tree(res);
  for (const auto& [scan, o] : {std::pair{&s1, o1}, std::pair{&s2, o2}, std::pair{&s3, o1}, std::pair{&s2, o2}}) {
    g.insertScan(*scan, o);
    tree.insertPointCloud(toOctomap(*scan), octomap::point3d(float(o.x()), float(o.y()), float(o.z())));
  }
  const Agreement a = compare(g, tree);
  report("four fused scans", res, a);
  EXPECT_GT(a.known, 50000u);
  EXPECT_GE(a.fraction(), 0.99);
}

TEST_P(OctomapCompare, DiscretizedScanMatchesOctomapDiscretize) {
  // InsertMode::Discretized against OctoMap's insertPointCloud(..., discretize = true): one ray
  // per distinct endpoint voxel, to that voxel's centre.
  const double res = GetParam();
  const test::Room room;
  const Eigen::Vector3d o(0.125, 0.25, 1.0);
  const OrganizedCloud scan = test::scanRoom(room, o, 240, 320);
  VoxelGrid g(roomGrid(res));
  ScanInsertOptions opts;
  opts.mode = InsertMode::Discretized;
  const ScanInsertResult r = g.insertScan(scan, o, opts);
  octomap::OcTree tree(res);
  tree.insertPointCloud(toOctomap(scan), octomap::point3d(float(o.x()), float(o.y()), float(o.z())), -1.0, false, true);
  const Agreement a = compare(g, tree);
  report("one scan, discretized", res, a);
  RecordProperty("agreement_ppm", static_cast<int>(1e6 * a.fraction()));
  EXPECT_LT(r.rays, scan.size() / 3);
  EXPECT_EQ(r.hits, r.rays);  // every point lies in the box
  EXPECT_GT(a.known, 20000u);
  EXPECT_EQ(a.occupied_theirs, r.voxels_hit);
  EXPECT_EQ(a.occ_ours_free_theirs + a.free_ours_occ_theirs, 0u);
  EXPECT_GE(a.fraction(), 0.999);
}

INSTANTIATE_TEST_SUITE_P(Resolutions, OctomapCompare, ::testing::Values(0.1, 0.05));
