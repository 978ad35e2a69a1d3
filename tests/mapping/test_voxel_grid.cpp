// Scan insertion: carving, hits, fusion, options, overloads and bad configurations.
#include <gtest/gtest.h>

#include <random>
#include <set>
#include <tuple>

#include "camera/ConversionTable.hpp"
#include "camera/ModelConfig.hpp"
#include "camera/ScannerModel.hpp"
#include "core/Error.hpp"
#include "core/RangeImage.hpp"
#include "mapping/VoxelGrid.hpp"

using namespace rangenav;

namespace {

using Key = std::tuple<int, int, int>;

VoxelGridConfig wallGridConfig() {
  VoxelGridConfig c;
  c.origin_m = Eigen::Vector3d(0.0, -2.0, -1.0);
  c.size_m = Eigen::Vector3d(4.0, 4.0, 2.0);
  c.resolution_m = 0.1;
  return c;
}

const Eigen::Vector3d kOrigin(0.05, 0.03, 0.02);

/// An n x n fan of rays from kOrigin to the plane x = wall_x, directions within +-half [rad].
OrganizedCloud wallScan(double wall_x, int n = 41, double half = 0.5) {
  OrganizedCloud c;
  c.rows = c.cols = n;
  for (int r = 0; r < n; ++r)
    for (int q = 0; q < n; ++q) {
      const double a = -half + 2 * half * q / (n - 1), e = -half + 2 * half * r / (n - 1);
      const Eigen::Vector3d d(1.0, std::tan(a), std::tan(e));
      const Eigen::Vector3d p = kOrigin + d * ((wall_x - kOrigin.x()) / d.x());
      c.points.push_back(CloudPoint{float(p.x()), float(p.y()), float(p.z()), 0.0f});
    }
  return c;
}

std::set<Key> hitVoxels(const VoxelGrid& g, const OrganizedCloud& c) {
  std::set<Key> s;
  for (const CloudPoint& p : c.points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    const Eigen::Vector3i v = g.voxelOf(Eigen::Vector3d(p.x, p.y, p.z));
    if (g.inside(v)) s.insert({v.x(), v.y(), v.z()});
  }
  return s;
}

Eigen::Vector3i vec(const Key& k) { return Eigen::Vector3i(std::get<0>(k), std::get<1>(k), std::get<2>(k)); }

/// Independent replay of the documented fusion rule: a sequence of per-scan hits (true) and
/// misses (false), clamped after every update, in float like the grid.
float replay(const VoxelGridConfig& c, std::initializer_list<bool> updates) {
  float l = 0.0f;
  for (bool h : updates)
    l = std::clamp(l + (h ? c.hit_log_odds : c.miss_log_odds), c.clamp_min_log_odds, c.clamp_max_log_odds);
  return l;
}

}  // namespace

TEST(VoxelGrid, DimensionsAndVoxelGeometry) {
  VoxelGridConfig c = wallGridConfig();
  c.size_m = Eigen::Vector3d(4.0, 4.05, 1.99);  // partial voxels round up
  const VoxelGrid g(c);
  EXPECT_EQ(g.dims(), Eigen::Vector3i(40, 41, 20));
  EXPECT_EQ(g.voxelCount(), 40u * 41u * 20u);
  EXPECT_EQ(g.voxelOf(Eigen::Vector3d(0.05, -1.95, -0.95)), Eigen::Vector3i(0, 0, 0));
  EXPECT_EQ(g.voxelOf(Eigen::Vector3d(-0.01, 0.0, 0.0)).x(), -1);
  EXPECT_TRUE(g.voxelCentre(Eigen::Vector3i(3, 4, 5)).isApprox(Eigen::Vector3d(0.35, -1.55, -0.45)));
  const VoxelStateCounts n = g.countStates();
  EXPECT_EQ(n.unknown, g.voxelCount());
  EXPECT_EQ(n.empty + n.occupied, 0u);
  EXPECT_EQ(g.stateAt(Eigen::Vector3d(100, 0, 0)), VoxelState::Unknown);
}

TEST(VoxelGrid, WallCarvesFrontOccupiesWallLeavesBehindUnknown) {
  VoxelGrid g(wallGridConfig());
  const double wall_x = 3.03;  // inside voxel layer i = 30
  const OrganizedCloud scan = wallScan(wall_x, 41, 0.3);  // +-0.93 m on the wall: inside the box
  const ScanInsertResult r = g.insertScan(scan, kOrigin);
  EXPECT_EQ(r.beams, scan.size());
  EXPECT_EQ(r.hits, scan.size());
  EXPECT_EQ(r.skipped_invalid, 0u);
  EXPECT_EQ(r.outside_box, 0u);

  // Occupied voxels: exactly the voxels holding a hit.
  const std::set<Key> hits = hitVoxels(g, scan);
  for (const Key& k : hits) {
    EXPECT_EQ(std::get<0>(k), 30);
    EXPECT_EQ(g.state(vec(k)), VoxelState::Occupied);
    EXPECT_FLOAT_EQ(g.logOdds(vec(k)), g.config().hit_log_odds);
  }
  const VoxelStateCounts n = g.countStates();
  EXPECT_EQ(n.occupied, hits.size());
  EXPECT_EQ(r.voxels_hit, hits.size());
  EXPECT_EQ(r.voxels_missed, n.empty);

  // In front of the wall: every voxel a ray passes (sampled independently every mm) is Empty.
  for (const CloudPoint& cp : scan.points) {
    const Eigen::Vector3d p(cp.x, cp.y, cp.z);
    const double len = (p - kOrigin).norm();
    for (double s = 0.0; s < len; s += 0.001) {
      const Eigen::Vector3i v = g.voxelOf(kOrigin + (p - kOrigin) * (s / len));
      ASSERT_TRUE(g.inside(v));
      if (v.x() < 30) {
        ASSERT_EQ(g.state(v), VoxelState::Empty) << v.transpose();
      }
    }
  }
  // Nothing is known behind the wall, nothing in front is occupied.
  for (int k = 0; k < g.dims().z(); ++k)
    for (int j = 0; j < g.dims().y(); ++j)
      for (int i = 0; i < g.dims().x(); ++i) {
        const Eigen::Vector3i v(i, j, k);
        if (i > 30) {
          ASSERT_EQ(g.state(v), VoxelState::Unknown);
        }
        if (i < 30) {
          ASSERT_NE(g.state(v), VoxelState::Occupied);
        }
      }
  EXPECT_EQ(g.state(g.voxelOf(Eigen::Vector3d(2.95, 1.95, 0.0))), VoxelState::Unknown);  // 33 deg off axis, the fan is +-17
  EXPECT_EQ(g.state(g.voxelOf(Eigen::Vector3d(1.0, 0.03, 0.02))), VoxelState::Empty);
  // The voxel at the origin is crossed by all 1681 rays but updated once in the scan.
  EXPECT_FLOAT_EQ(g.logOdds(g.voxelOf(kOrigin)), g.config().miss_log_odds);
  EXPECT_GT(r.voxels_traversed, 30 * scan.size());
}

TEST(VoxelGrid, OccupiedWinsWithinOneScan) {
  VoxelGrid g(wallGridConfig());
  OrganizedCloud c;
  c.rows = 1;
  c.cols = 2;
  c.points = {CloudPoint{1.55f, 0.03f, 0.02f, 0}, CloudPoint{3.55f, 0.03f, 0.02f, 0}};  // same line
  g.insertScan(c, kOrigin);
  const Eigen::Vector3i near = g.voxelOf(Eigen::Vector3d(1.55, 0.03, 0.02));
  EXPECT_EQ(g.state(near), VoxelState::Occupied);
  EXPECT_FLOAT_EQ(g.logOdds(near), replay(g.config(), {true}));
  EXPECT_EQ(g.state(g.voxelOf(Eigen::Vector3d(2.55, 0.03, 0.02))), VoxelState::Empty);
  EXPECT_EQ(g.state(g.voxelOf(Eigen::Vector3d(3.55, 0.03, 0.02))), VoxelState::Occupied);
}

TEST(VoxelGrid, FusionOfScansFollowsClampedLogOdds) {
  const VoxelGridConfig cfg = wallGridConfig();
  VoxelGrid g(cfg);
  const OrganizedCloud near_wall = wallScan(3.03, 21, 0.3), far_wall = wallScan(3.83, 21, 0.3);
  g.insertScan(near_wall, kOrigin);
  // Voxels hit by the near wall that rays to the far wall pass (and do not end in).
  std::set<Key> both;
  const std::set<Key> a = hitVoxels(g, near_wall);
  for (const CloudPoint& cp : far_wall.points)
    for (const Eigen::Vector3i& v : g.traverse(kOrigin, Eigen::Vector3d(cp.x, cp.y, cp.z)))
      if (a.count({v.x(), v.y(), v.z()})) both.insert({v.x(), v.y(), v.z()});
  ASSERT_GT(both.size(), a.size() / 2);

  const auto expectAll = [&](float expected, VoxelState s) {
    for (const Key& k : both) {
      ASSERT_FLOAT_EQ(g.logOdds(vec(k)), expected);
      ASSERT_EQ(g.state(vec(k)), s);
    }
  };
  expectAll(replay(cfg, {true}), VoxelState::Occupied);
  g.insertScan(far_wall, kOrigin);
  expectAll(replay(cfg, {true, false}), VoxelState::Occupied);  // 0.45
  g.insertScan(far_wall, kOrigin);
  expectAll(replay(cfg, {true, false, false}), VoxelState::Occupied);  // 0.05
  g.insertScan(far_wall, kOrigin);
  expectAll(replay(cfg, {true, false, false, false}), VoxelState::Empty);  // -0.35: the obstacle moved away
  EXPECT_EQ(g.scansInserted(), 4u);
  // The far wall, hit three times.
  for (const Key& k : hitVoxels(g, far_wall)) EXPECT_FLOAT_EQ(g.logOdds(vec(k)), replay(cfg, {true, true, true}));

  // Clamping: many hits saturate at clamp_max, then as many misses as it takes to go below 0.
  g.clear();
  EXPECT_EQ(g.countStates().unknown, g.voxelCount());
  for (int s = 0; s < 7; ++s) g.insertScan(near_wall, kOrigin);
  expectAll(cfg.clamp_max_log_odds, VoxelState::Occupied);
  int misses = 0;
  while (g.state(vec(*both.begin())) == VoxelState::Occupied && misses < 100) {
    g.insertScan(far_wall, kOrigin);
    ++misses;
  }
  EXPECT_EQ(misses, static_cast<int>(std::floor(cfg.clamp_max_log_odds / -cfg.miss_log_odds)) + 1);  // 3.5/0.4 -> 9
  // And the free voxel at the origin saturates at clamp_min.
  EXPECT_FLOAT_EQ(g.logOdds(g.voxelOf(kOrigin)), cfg.clamp_min_log_odds);
}

TEST(VoxelGrid, MaxRangeTruncatesBeamsWithoutHits) {
  VoxelGrid g(wallGridConfig());
  const OrganizedCloud scan = wallScan(3.03, 11, 0.2);
  ScanInsertOptions o;
  o.max_range_m = 2.0;
  const ScanInsertResult r = g.insertScan(scan, kOrigin, o);
  EXPECT_EQ(r.truncated, scan.size());
  EXPECT_EQ(r.hits, 0u);
  EXPECT_EQ(g.countStates().occupied, 0u);
  EXPECT_EQ(g.state(g.voxelOf(kOrigin + Eigen::Vector3d(1.95, 0, 0))), VoxelState::Empty);
  EXPECT_EQ(g.state(g.voxelOf(kOrigin + Eigen::Vector3d(2.15, 0, 0))), VoxelState::Unknown);
  EXPECT_EQ(g.state(g.voxelOf(Eigen::Vector3d(3.03, 0.03, 0.02))), VoxelState::Unknown);
  o.max_range_m = 0.0;
  EXPECT_THROW(g.insertScan(scan, kOrigin, o), ConfigError);
}

TEST(VoxelGrid, InvalidPointsAreSkippedAndBeamsClipToTheBox) {
  VoxelGridConfig c = wallGridConfig();
  c.origin_m.x() = 1.0;  // box starts at x = 1: the sensor is outside it
  c.size_m.x() = 3.0;
  VoxelGrid g(c);
  OrganizedCloud scan = wallScan(3.03, 11, 0.2);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  scan.points[0].x = nan;
  scan.points[5].z = nan;
  OrganizedCloud with_miss = scan;
  with_miss.points.push_back(CloudPoint{-3.0f, 0.03f, 0.02f, 0});  // behind the sensor, away from the box
  with_miss.rows = 1;
  with_miss.cols = static_cast<int>(with_miss.points.size());
  const ScanInsertResult r = g.insertScan(with_miss, kOrigin);
  EXPECT_EQ(r.skipped_invalid, 2u);
  EXPECT_EQ(r.outside_box, 1u);
  EXPECT_EQ(r.hits, scan.size() - 2);
  EXPECT_EQ(g.state(g.voxelOf(Eigen::Vector3d(1.02, 0.03, 0.02))), VoxelState::Empty);  // first layer inside
  EXPECT_EQ(g.state(g.voxelOf(Eigen::Vector3d(3.03, 0.03, 0.02))), VoxelState::Occupied);
  EXPECT_EQ(g.countStates().occupied, hitVoxels(g, scan).size());
  // A hit outside the box is dropped, the part inside still carved.
  VoxelGrid g2(c);
  g2.insertScan(wallScan(5.5, 3, 0.01), kOrigin);
  EXPECT_EQ(g2.countStates().occupied, 0u);
  EXPECT_EQ(g2.state(g2.voxelOf(Eigen::Vector3d(3.95, 0.03, 0.02))), VoxelState::Empty);
}

TEST(VoxelGrid, PerPixelOriginsAndSensorFrameOverloadsAgree) {
  // Sensor-frame points and per-pixel exit points on a 1/1024 m lattice, and a transform that
  // permutes axes and shifts by lattice values, so that every world coordinate is exact in float
  // and the overloads must give bit-identical grids.
  std::mt19937 rng(99);
  std::uniform_int_distribution<int> ux(1 * 1024, 3 * 1024), uyz(-1024, 1024), uo(-60, 60);
  OrganizedCloud sensor;
  sensor.rows = 30;
  sensor.cols = 40;
  std::vector<Eigen::Vector3d> origins_s;
  for (int i = 0; i < sensor.rows * sensor.cols; ++i) {
    const float x = uyz(rng) / 1024.0f, y = uyz(rng) / 1024.0f, z = ux(rng) / 1024.0f;  // z out of the scanner
    sensor.points.push_back(CloudPoint{x, y, z, 0});
    const double ox = uo(rng) / 1024.0, oy = uo(rng) / 1024.0, oz = uo(rng) / 1024.0;
    origins_s.emplace_back(ox, oy, oz);
  }
  Eigen::Isometry3d T_world_sensor = Eigen::Isometry3d::Identity();
  T_world_sensor.linear() << 0, 0, 1,  // world x = sensor z (forward)
      -1, 0, 0,                        // world y = -sensor x
      0, -1, 0;                        // world z = -sensor y
  T_world_sensor.translation() = Eigen::Vector3d(0.25, -0.125, 0.0);

  OrganizedCloud world = sensor;
  std::vector<Eigen::Vector3d> origins_w;
  for (std::size_t i = 0; i < sensor.size(); ++i) {
    const CloudPoint& p = sensor.points[i];
    const Eigen::Vector3d w = T_world_sensor * Eigen::Vector3d(p.x, p.y, p.z);
    world.points[i] = CloudPoint{float(w.x()), float(w.y()), float(w.z()), 0};
    origins_w.push_back(T_world_sensor * origins_s[i]);
  }
  VoxelGrid a(wallGridConfig()), b(wallGridConfig());
  const ScanInsertResult ra = a.insertScan(sensor, origins_s, T_world_sensor);
  const ScanInsertResult rb = b.insertScan(world, origins_w);
  EXPECT_EQ(ra.voxels_traversed, rb.voxels_traversed);
  EXPECT_EQ(ra.hits, rb.hits);
  EXPECT_GT(ra.hits, sensor.size() * 9 / 10);
  for (int k = 0; k < a.dims().z(); ++k)
    for (int j = 0; j < a.dims().y(); ++j)
      for (int i = 0; i < a.dims().x(); ++i) {
        const Eigen::Vector3i v(i, j, k);
        ASSERT_EQ(a.state(v), b.state(v));
        ASSERT_EQ(a.logOdds(v), b.logOdds(v));
      }
  EXPECT_GT(a.countStates().occupied, 500u);

  // One origin for all = per-pixel origins all equal.
  VoxelGrid c(wallGridConfig()), d(wallGridConfig());
  c.insertScan(world, kOrigin);
  d.insertScan(world, std::vector<Eigen::Vector3d>(world.size(), kOrigin));
  const VoxelStateCounts nc = c.countStates(), nd = d.countStates();
  EXPECT_EQ(nc.empty, nd.empty);
  EXPECT_EQ(nc.occupied, nd.occupied);
  EXPECT_EQ(c.occupiedCentres(), d.occupiedCentres());
  EXPECT_EQ(c.occupiedCentres().size(), nc.occupied);

  EXPECT_THROW(a.insertScan(sensor, std::vector<Eigen::Vector3d>(3), T_world_sensor), InputError);
  EXPECT_THROW(a.insertScan(world, std::vector<Eigen::Vector3d>(3)), InputError);
}

TEST(VoxelGrid, SetStateByHand) {
  VoxelGrid g(wallGridConfig());
  const Eigen::Vector3i v(3, 4, 5);
  g.setState(v, VoxelState::Occupied);
  EXPECT_EQ(g.state(v), VoxelState::Occupied);
  g.setState(v, VoxelState::Empty);
  EXPECT_EQ(g.state(v), VoxelState::Empty);
  g.setLogOdds(v, 100.0f);
  EXPECT_FLOAT_EQ(g.logOdds(v), g.config().clamp_max_log_odds);
  g.setState(v, VoxelState::Unknown);
  EXPECT_EQ(g.state(v), VoxelState::Unknown);
}

TEST(VoxelGrid, BadConfigurationsAreRejected) {
  const auto bad = [](auto&& edit) {
    VoxelGridConfig c = wallGridConfig();
    edit(c);
    EXPECT_THROW(VoxelGrid{c}, ConfigError);
  };
  bad([](VoxelGridConfig& c) { c.resolution_m = 0.0; });
  bad([](VoxelGridConfig& c) { c.resolution_m = -0.1; });
  bad([](VoxelGridConfig& c) { c.resolution_m = std::numeric_limits<double>::quiet_NaN(); });
  bad([](VoxelGridConfig& c) { c.size_m.y() = 0.0; });
  bad([](VoxelGridConfig& c) { c.origin_m.z() = std::numeric_limits<double>::infinity(); });
  bad([](VoxelGridConfig& c) { c.hit_log_odds = -0.1f; });
  bad([](VoxelGridConfig& c) { c.miss_log_odds = 0.1f; });
  bad([](VoxelGridConfig& c) { c.clamp_max_log_odds = 0.0f; });
  bad([](VoxelGridConfig& c) { c.occupied_threshold_log_odds = 10.0f; });
  bad([](VoxelGridConfig& c) { c.size_m = Eigen::Vector3d(1000, 1000, 100); });  // 1e10 voxels
  try {
    VoxelGridConfig c = wallGridConfig();
    c.resolution_m = 0.0;
    VoxelGrid g(c);
    FAIL() << "no exception";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("resolution_m"), std::string::npos);
  }
}

// End to end with the camera model: a range image of a wall 4 m in front of the scanner,
// converted by the LUT, inserted with every pixel's own beam origin p_n (the exit point on the
// nodding mirror) and the scanner mounted 1 m up, looking along world +x.
TEST(VoxelGrid, ScannerImageWithPerPixelExitPoints) {
  const ScannerModel model(profile("segcomp-perceptron"));
  const int rows = model.params().rows, cols = model.params().cols;
  const double wall_z = 4.0;  // [m] sensor frame
  RangeImage img(rows, cols);
  std::vector<Eigen::Vector3d> origins(img.size());
  std::size_t invalid = 0;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const PixelRay ray = model.ray(r, c);
      const std::size_t i = img.index(r, c);
      origins[i] = ray.origin;
      const double r3 = (wall_z - ray.origin.z()) / ray.direction.z();
      img.range[i] = model.rangeUnits(ray.internal_path_m + r3);
      img.valid[i] = (r < 16 && c < 16) ? 0 : 1;  // a patch without return
      invalid += img.valid[i] ? 0 : 1;
    }
  const OrganizedCloud cloud = ConversionTable(model).convert(img);
  Eigen::Isometry3d T_world_sensor = Eigen::Isometry3d::Identity();
  T_world_sensor.linear() << 0, 0, 1,  // world x = sensor z (out of the scanner)
      -1, 0, 0,                        // world y = -sensor x
      0, 1, 0;                         // world z = sensor y (up)
  T_world_sensor.translation() = Eigen::Vector3d(0.27, 0.0, 1.0);  // wall at world x = 4.27

  VoxelGridConfig cfg;
  cfg.origin_m = Eigen::Vector3d(-1.0, -4.0, -1.0);
  cfg.size_m = Eigen::Vector3d(7.0, 8.0, 5.0);
  cfg.resolution_m = 0.1;
  VoxelGrid g(cfg);
  const ScanInsertResult res = g.insertScan(cloud, origins, T_world_sensor);
  EXPECT_EQ(res.skipped_invalid, invalid);
  EXPECT_EQ(res.hits, img.size() - invalid);

  const int wall_i = g.voxelOf(Eigen::Vector3d(4.27, 0, 0)).x();
  std::size_t occupied = 0;
  for (int k = 0; k < g.dims().z(); ++k)
    for (int j = 0; j < g.dims().y(); ++j)
      for (int i = 0; i < g.dims().x(); ++i) {
        const VoxelState s = g.state(Eigen::Vector3i(i, j, k));
        if (s == VoxelState::Occupied) {
          ++occupied;
          ASSERT_EQ(i, wall_i);
        }
        if (i > wall_i) {
          ASSERT_EQ(s, VoxelState::Unknown);
        }
      }
  EXPECT_GT(occupied, 1000u);
  // The optical axis: free from the scanner to the wall.
  for (double x = 0.35; x < 4.15; x += 0.1) EXPECT_EQ(g.stateAt(Eigen::Vector3d(x, 0.0, 1.0)), VoxelState::Empty) << x;
  EXPECT_EQ(g.stateAt(Eigen::Vector3d(4.27, 0.0, 1.0)), VoxelState::Occupied);
  EXPECT_EQ(g.stateAt(Eigen::Vector3d(4.45, 0.0, 1.0)), VoxelState::Unknown);
  EXPECT_EQ(g.stateAt(Eigen::Vector3d(-0.5, 0.0, 1.0)), VoxelState::Unknown);  // behind the scanner
}
