// Exact voxel traversal (Amanatides & Woo) against brute-force sampling and hand-made cases.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <random>
#include <set>
#include <tuple>

#include "mapping/VoxelGrid.hpp"

using namespace rangenav;

namespace {

using Key = std::tuple<int, int, int>;

struct Walk {
  bool touched = false;
  bool end_inside = false;
  std::vector<Eigen::Vector3i> voxels;
  std::vector<std::size_t> indices;
};

Walk walk(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3i& dims) {
  Walk w;
  w.touched = traverseGridSegment(
      a, b, dims,
      [&](int i, int j, int k, std::size_t idx) {
        w.voxels.emplace_back(i, j, k);
        w.indices.push_back(idx);
      },
      &w.end_inside);
  return w;
}

std::vector<Eigen::Vector3i> vox(std::initializer_list<std::array<int, 3>> l) {
  std::vector<Eigen::Vector3i> out;
  for (const auto& v : l) out.emplace_back(v[0], v[1], v[2]);
  return out;
}

Eigen::Vector3i floorOf(const Eigen::Vector3d& p) {
  return Eigen::Vector3i(static_cast<int>(std::floor(p.x())), static_cast<int>(std::floor(p.y())),
                         static_cast<int>(std::floor(p.z())));
}

// Parameter interval [t_in, t_out] where the segment a + t (b - a), t in [0,1], lies in the
// closed cube [v, v+1]; empty when t_in > t_out.
std::pair<double, double> overlap(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3i& v) {
  double t0 = 0, t1 = 1;
  const Eigen::Vector3d d = b - a;
  for (int ax = 0; ax < 3; ++ax) {
    if (d[ax] == 0) {
      if (a[ax] < v[ax] || a[ax] > v[ax] + 1) return {1, 0};
      continue;
    }
    double ta = (v[ax] - a[ax]) / d[ax], tb = (v[ax] + 1 - a[ax]) / d[ax];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return {t0, t1};
}

}  // namespace

TEST(VoxelTraversal, MatchesDenseSamplingOnRandomSegments) {
  std::mt19937 rng(20261214);
  const Eigen::Vector3i dims(9, 7, 8);
  std::uniform_real_distribution<double> ux(-2.0, 11.0), uy(-2.0, 9.0), uz(-2.0, 10.0);
  const int kSegments = 400, kSamples = 40000;
  int compared = 0, slivers = 0;
  for (int s = 0; s < kSegments; ++s) {
    const Eigen::Vector3d a(ux(rng), uy(rng), uz(rng));
    const Eigen::Vector3d b(ux(rng), uy(rng), uz(rng));
    const Walk w = walk(a, b, dims);

    // Brute force: the voxels holding densely sampled points of the segment (inside the box).
    std::set<Key> sampled;
    for (int i = 0; i <= kSamples; ++i) {
      const Eigen::Vector3i v = floorOf(a + (b - a) * (static_cast<double>(i) / kSamples));
      if ((v.array() >= 0).all() && (v.array() < dims.array()).all()) sampled.insert({v.x(), v.y(), v.z()});
    }
    ASSERT_EQ(w.touched, !sampled.empty()) << "segment " << s;
    if (!w.touched) continue;
    ++compared;

    std::set<Key> walked;
    double prev_entry = -1.0;
    for (std::size_t n = 0; n < w.voxels.size(); ++n) {
      const Eigen::Vector3i& v = w.voxels[n];
      ASSERT_TRUE((v.array() >= 0).all() && (v.array() < dims.array()).all());
      EXPECT_EQ(w.indices[n], static_cast<std::size_t>(v.x() + dims.x() * (v.y() + dims.y() * v.z())));
      ASSERT_TRUE(walked.insert({v.x(), v.y(), v.z()}).second) << "voxel visited twice, segment " << s;
      // Every walked voxel really meets the segment, in order along it.
      const auto [t_in, t_out] = overlap(a, b, v);
      ASSERT_LE(t_in, t_out + 1e-12) << "walked voxel not on the segment, segment " << s;
      EXPECT_GE(t_in, prev_entry - 1e-12) << "voxels out of order, segment " << s;
      prev_entry = t_in;
      // A voxel the samples missed can only be a sliver shorter than the sample spacing.
      if (!sampled.count({v.x(), v.y(), v.z()})) {
        ++slivers;
        EXPECT_LT(t_out - t_in, 2.0 / kSamples) << "segment " << s;
      }
      // Consecutive voxels are face neighbours (random segments cross no edges or corners).
      if (n > 0) {
        EXPECT_EQ((v - w.voxels[n - 1]).cwiseAbs().sum(), 1);
      }
    }
    for (const Key& k : sampled) EXPECT_TRUE(walked.count(k)) << "sampled voxel missing, segment " << s;

    // The end point's voxel comes last when the end lies in the box, the start's first.
    const auto in_box = [&](const Eigen::Vector3d& p) {
      return (p.array() >= 0).all() && (p.array() < dims.cast<double>().array()).all();
    };
    EXPECT_EQ(w.end_inside, in_box(b));
    if (in_box(b)) {
      EXPECT_EQ(w.voxels.back(), floorOf(b));
    }
    if (in_box(a)) {
      EXPECT_EQ(w.voxels.front(), floorOf(a));
    }
  }
  EXPECT_GT(compared, kSegments / 3);  // the random set really exercises the walk
  RecordProperty("slivers", slivers);
}

TEST(VoxelTraversal, AxisAlignedBothDirections) {
  const Eigen::Vector3i dims(8, 8, 8);
  EXPECT_EQ(walk({0.5, 0.5, 0.5}, {5.5, 0.5, 0.5}, dims).voxels,
            vox({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}, {4, 0, 0}, {5, 0, 0}}));
  EXPECT_EQ(walk({5.5, 2.5, 3.5}, {2.5, 2.5, 3.5}, dims).voxels, vox({{5, 2, 3}, {4, 2, 3}, {3, 2, 3}, {2, 2, 3}}));
  EXPECT_EQ(walk({1.2, 0.7, 6.9}, {1.7, 3.1, 6.1}, dims).voxels, vox({{1, 0, 6}, {1, 1, 6}, {1, 2, 6}, {1, 3, 6}}));
  EXPECT_EQ(walk({7.5, 7.5, 7.9}, {7.5, 7.5, 4.0}, dims).voxels, vox({{7, 7, 7}, {7, 7, 6}, {7, 7, 5}, {7, 7, 4}}));
  // Inside one voxel, and a point segment.
  EXPECT_EQ(walk({3.1, 3.2, 3.3}, {3.9, 3.8, 3.7}, dims).voxels, vox({{3, 3, 3}}));
  EXPECT_EQ(walk({3.1, 3.2, 3.3}, {3.1, 3.2, 3.3}, dims).voxels, vox({{3, 3, 3}}));
}

TEST(VoxelTraversal, DiagonalsThroughEdgesAndCorners) {
  const Eigen::Vector3i dims(8, 8, 8);
  // Up-up through voxel edges: only the voxels the segment's interior crosses.
  EXPECT_EQ(walk({0.5, 0.5, 0.5}, {3.5, 3.5, 0.5}, dims).voxels, vox({{0, 0, 0}, {1, 1, 0}, {2, 2, 0}, {3, 3, 0}}));
  // Down-down the same way back.
  EXPECT_EQ(walk({3.5, 3.5, 0.5}, {0.5, 0.5, 0.5}, dims).voxels, vox({{3, 3, 0}, {2, 2, 0}, {1, 1, 0}, {0, 0, 0}}));
  // Up-down: the edge point (1,3) belongs to voxel (1,3) (half-open cells), so it is visited.
  EXPECT_EQ(walk({0.5, 3.5, 0.5}, {3.5, 0.5, 0.5}, dims).voxels,
            vox({{0, 3, 0}, {1, 3, 0}, {1, 2, 0}, {2, 2, 0}, {2, 1, 0}, {3, 1, 0}, {3, 0, 0}}));
  // Space diagonal through voxel corners.
  EXPECT_EQ(walk({0.5, 0.5, 0.5}, {3.5, 3.5, 3.5}, dims).voxels, vox({{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}}));
  EXPECT_EQ(walk({4.5, 4.5, 4.5}, {1.5, 1.5, 1.5}, dims).voxels, vox({{4, 4, 4}, {3, 3, 3}, {2, 2, 2}, {1, 1, 1}}));
  // Slope 1/2: crosses x = 1 at y = 0.75, y = 1 at x = 1.5, x = 2 at y = 1.25.
  EXPECT_EQ(walk({0.5, 0.5, 0.5}, {2.5, 1.5, 0.5}, dims).voxels, vox({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {2, 1, 0}}));
}

TEST(VoxelTraversal, EndsAndStartsExactlyOnVoxelBoundaries) {
  const Eigen::Vector3i dims(8, 8, 8);
  // End on a face, stepping up: the end point belongs to the next voxel, which is the end voxel.
  Walk w = walk({0.5, 0.5, 0.5}, {3.0, 0.5, 0.5}, dims);
  EXPECT_EQ(w.voxels, vox({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}}));
  EXPECT_TRUE(w.end_inside);
  // End on a face stepping down: the point 1.0 belongs to voxel 1.
  EXPECT_EQ(walk({3.5, 0.5, 0.5}, {1.0, 0.5, 0.5}, dims).voxels, vox({{3, 0, 0}, {2, 0, 0}, {1, 0, 0}}));
  // Start on a face stepping down: 3.0 belongs to voxel 3.
  EXPECT_EQ(walk({3.0, 0.5, 0.5}, {0.5, 0.5, 0.5}, dims).voxels, vox({{3, 0, 0}, {2, 0, 0}, {1, 0, 0}, {0, 0, 0}}));
  // End on a voxel corner stepping up-up.
  EXPECT_EQ(walk({0.5, 0.5, 0.5}, {2.0, 2.0, 0.5}, dims).voxels, vox({{0, 0, 0}, {1, 1, 0}, {2, 2, 0}}));
  // End exactly on the upper face of the box: that point is outside (half-open box).
  w = walk({0.5, 0.5, 0.5}, {8.0, 0.5, 0.5}, dims);
  EXPECT_EQ(w.voxels.size(), 8u);
  EXPECT_EQ(w.voxels.back(), Eigen::Vector3i(7, 0, 0));
  EXPECT_FALSE(w.end_inside);
}

TEST(VoxelTraversal, ClipsToTheBox) {
  const Eigen::Vector3i dims(8, 8, 8);
  Walk w = walk({-2.5, 0.5, 0.5}, {2.5, 0.5, 0.5}, dims);
  EXPECT_TRUE(w.touched);
  EXPECT_EQ(w.voxels, vox({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}));
  w = walk({-1.0, 4.5, 4.5}, {9.0, 4.5, 4.5}, dims);
  EXPECT_EQ(w.voxels.size(), 8u);
  EXPECT_EQ(w.voxels.front(), Eigen::Vector3i(0, 4, 4));
  EXPECT_FALSE(w.end_inside);
  w = walk({9.0, 9.0, 9.0}, {12.0, 9.5, 9.0}, dims);
  EXPECT_FALSE(w.touched);
  EXPECT_TRUE(w.voxels.empty());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(walk({nan, 0.5, 0.5}, {2.5, 0.5, 0.5}, dims).touched);
}

TEST(VoxelTraversal, WorldCoordinatesWithOffsetOriginMatchSampling) {
  VoxelGridConfig cfg;
  cfg.origin_m = Eigen::Vector3d(-1.0, -0.5, -0.25);
  cfg.size_m = Eigen::Vector3d(2.0, 1.5, 1.0);
  cfg.resolution_m = 0.05;
  const VoxelGrid g(cfg);
  EXPECT_EQ(g.dims(), Eigen::Vector3i(40, 30, 20));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int s = 0; s < 50; ++s) {
    const Eigen::Vector3d a = cfg.origin_m + cfg.size_m.cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
    const Eigen::Vector3d b = cfg.origin_m + cfg.size_m.cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
    const std::vector<Eigen::Vector3i> path = g.traverse(a, b);
    std::set<Key> walked;
    for (const auto& v : path) walked.insert({v.x(), v.y(), v.z()});
    ASSERT_EQ(walked.size(), path.size());
    EXPECT_EQ(path.front(), g.voxelOf(a));
    EXPECT_EQ(path.back(), g.voxelOf(b));
    const int n = 20000;
    for (int i = 0; i <= n; ++i) {
      const Eigen::Vector3i v = g.voxelOf(a + (b - a) * (double(i) / n));
      ASSERT_TRUE(walked.count({v.x(), v.y(), v.z()}));
    }
    // A face-connected walk takes exactly the Manhattan distance of its end voxels in steps.
    EXPECT_EQ(static_cast<int>(path.size()) - 1, (g.voxelOf(b) - g.voxelOf(a)).cwiseAbs().sum());
  }
}
